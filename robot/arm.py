"""The ``Arm`` interface: what moves the sensor to a platform and presses it.

Kept minimal so that a Franka Panda (via franky) can be added behind it: the
trial loop asks the arm to touch a platform at a pose and hands it a
``capture`` callable that reads the sensor while the gel is pressed. The arm
returns the reading and the touch's duration (approach, press, capture, lift).

:class:`NoArm` is for the synthetic and replay sensors: it just captures,
and the duration is the sensor's own (simulated or recorded) one.
"""

from __future__ import annotations

from abc import ABC, abstractmethod
from collections.abc import Callable

from robot.sensor import TactileReading, TouchPose

__all__ = ["Arm", "NoArm"]


class Arm(ABC):
    """Moves the sensor to a platform and presses it at a pose."""

    @abstractmethod
    def touch(self, platform: int, pose: TouchPose,
              capture: Callable[[], TactileReading]) -> tuple[TactileReading, float]:
        """Touch ``platform`` (0-4) at ``pose``; call ``capture`` while pressed.

        Returns the reading and the duration of the touch in seconds.
        """

    def close(self) -> None:  # noqa: B027 - an optional hook, not abstract
        """Park the arm and release it (nothing by default)."""


class NoArm(Arm):
    """No hardware: the touch is the sensor's capture, its duration the sensor's."""

    def touch(self, platform: int, pose: TouchPose,
              capture: Callable[[], TactileReading]) -> tuple[TactileReading, float]:
        reading = capture()
        return reading, float(reading.duration)
