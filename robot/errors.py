"""Typed errors of the robot wing, all :class:`protocols.TartError` subclasses.

The command line prints them as one ``tart: error: ...`` line per fault and
exits with status 2.
"""

from __future__ import annotations

from protocols.errors import TartError

__all__ = ["CatalogueError", "SensorCheckError", "SensorError"]


class SensorError(TartError):
    """A sensor cannot deliver a touch: unknown fabric, missing or broken data, no device."""


class CatalogueError(TartError):
    """A fabric catalogue file is malformed (the message names the file, line and field)."""


class SensorCheckError(TartError):
    """A sensor backend breaks the :class:`robot.sensor.Sensor` contract.

    ``faults`` holds one line per broken rule.
    """

    def __init__(self, faults: list[str]):
        self.faults = list(faults)
        super().__init__("\n".join(self.faults))
