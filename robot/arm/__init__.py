"""Arms behind one interface (:class:`robot.arm.interface.Arm`): none (a table of sensors), the
Franka Panda via franky, and platform calibration.
"""
