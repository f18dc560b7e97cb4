"""The ``Arm`` interface: what moves the sensor to a platform and presses it.

Kept minimal so that a Franka Panda (via franky) can be added behind it: the
trial loop asks the arm to touch a platform at a pose and hands it a
``capture`` callable that reads the sensor while the gel is pressed. The arm
returns the reading and the touch's duration (approach, press, capture, lift).

:class:`NoArm` is for the synthetic and replay sensors: it just captures,
and the duration is the sensor's own (simulated or recorded) one.
"""

from __future__ import annotations

import importlib
from abc import ABC, abstractmethod
from collections.abc import Callable
from typing import Any

from robot.sensor import TactileReading, TouchPose

__all__ = ["ARMS", "Arm", "NoArm", "make_arm", "mark_aborted", "register_arm"]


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


# --------------------------------------------------------------------------- registry

ARMS: dict[str, str | Callable[..., Arm]] = {
    "none": "robot.arm:NoArm",
    "franka": "robot.franka:FrankaArm",
}
"""Arm kinds by name: a factory, or ``"module:attribute"`` imported on first use."""


def register_arm(kind: str, factory: str | Callable[..., Arm]) -> None:
    """Make ``make_arm(kind, ...)`` build arms with ``factory``."""
    ARMS[kind] = factory


def make_arm(kind: str = "none", **options: Any) -> Arm:
    """Build an arm by kind name (``none``, ``franka``), like :func:`robot.sensor.make_sensor`.

    Examples
    --------
    >>> type(make_arm("none")).__name__
    'NoArm'
    """
    from robot.errors import ArmError

    try:
        factory = ARMS[kind]
    except KeyError:
        raise ArmError(f"unknown arm {kind!r} (known: {', '.join(sorted(ARMS))})") from None
    if isinstance(factory, str):
        module, _, attribute = factory.partition(":")
        factory = getattr(importlib.import_module(module), attribute)
    return factory(**options)


def mark_aborted(root: Any, run: str, trial: int, reason: str,
                 design_trial: int | None = None) -> Any:
    """Record that ``trial`` of ``run`` was aborted (the arm gave up), atomically.

    Appends to ``root/robot/<run>/run-<run>_task-fabric4afc_aborted.json`` (a
    list of aborts). The trial's records are not written, so a rerun of the
    protocol starts again at this trial.
    """
    import datetime
    import json
    from pathlib import Path

    from protocols.atomic import atomic_write_text
    from protocols.paths import robot_path

    path = Path(robot_path(root, run, "aborted", ext=".json"))
    aborts = json.loads(path.read_text(encoding="utf-8")) if path.exists() else []
    aborts.append({"trial": int(trial), "design_trial": design_trial, "reason": reason,
                   "time": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")})
    return atomic_write_text(path, json.dumps(aborts, indent=2) + "\n")
