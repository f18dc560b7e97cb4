"""Tactile sensors behind one interface (:class:`robot.sensors.interface.Sensor`): synthetic
(taxim), dataset replay, the live GelSight Mini, and the writer of replay data sets.
"""
