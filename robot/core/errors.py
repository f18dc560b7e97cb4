"""Typed errors of the robot wing, all :class:`protocols.TartError` subclasses.

The command line prints them as one ``tart: error: ...`` line per fault and
exits with status 2.
"""

from __future__ import annotations

from protocols.errors import TartError

__all__ = ["ArmError", "ArmLimitError", "CatalogueError", "SensorCheckError", "SensorError",
           "TouchAbortedError"]


class SensorError(TartError):
    """A sensor cannot deliver a touch: unknown fabric, missing or broken data, no device."""


class CatalogueError(TartError):
    """A fabric catalogue file is malformed (the message names the file, line and field)."""


class SensorCheckError(TartError):
    """A sensor backend breaks the :class:`robot.sensors.interface.Sensor` contract.

    ``faults`` holds one line per broken rule.
    """

    def __init__(self, faults: list[str]):
        self.faults = list(faults)
        super().__init__("\n".join(self.faults))


class ArmError(TartError):
    """The arm cannot be set up or driven: franky missing, no connection, bad settings."""


class ArmLimitError(ArmError):
    """A planned motion breaks a safety limit (workspace box, force, dynamics); nothing moved."""


class TouchAbortedError(ArmError):
    """A touch failed twice (a reflex, or no contact): the arm was lifted and the trial stops.

    ``platform`` is the platform of the failed touch.
    """

    def __init__(self, message: str, platform: int | None = None):
        self.platform = platform
        super().__init__(message)
