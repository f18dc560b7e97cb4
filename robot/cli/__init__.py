"""The `tart robot` commands: runs, sweeps, training, catalogue tools (:mod:`robot.cli.commands`)
and the hardware (:mod:`robot.cli.hardware`).
"""
