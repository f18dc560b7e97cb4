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

from pydantic import Field, model_validator

from protocols.protocol import ProtocolModel
from robot.sensors.interface import TactileReading, TouchPose

__all__ = ["ARMS", "Arm", "NoArm", "TouchSettings", "make_arm", "mark_aborted", "register_arm"]


class TouchSettings(ProtocolModel):
    """How an arm touches, and the limits it checks (the protocol's ``arm:`` fields).

    One model serves the protocol file (``arm:`` in a ``robot-run`` YAML, which
    adds ``kind``, ``calibration`` and ``host``: :class:`robot.runs.run_protocol.ArmSettings`)
    and the arm itself, so every field has one name, one default and one check.

    Parameters
    ----------
    max_yaw_deg
        θ: the sensor turns by at most ±θ about the vertical axis.
    force_range_n
        Contact force thresholds (N) the press depths are mapped onto.
    max_force_n
        Hard force limit (N): no threshold above it; the robot's collision
        reflex is set to it.
    dynamics_factor
        Relative dynamics (velocity, acceleration, jerk) of the travel motions.
    press_dynamics_factor
        Relative dynamics of the descent (slow, so the stop is gentle).
    max_dynamics_factor
        No motion faster than this; also the robot's global factor.
    dwell_s
        Seconds the gel stays pressed before the capture.
    max_press_mm
        How far below the calibrated contact the descent aims (it stops at the
        threshold well before; reaching the target is a missed contact).
    retries
        Tries after a failed touch before the trial is aborted (a force-limit
        breach is never retried).
    approach_mm
        The approach (at ``press_dynamics_factor``) ends this far above the
        calibrated contact; the slow descent starts there.
    press_speed_mm_s
        Speed of the slow descent (mm/s): slower keeps the peak force nearer
        its threshold and takes longer. ``None``: the whole descent at
        ``press_dynamics_factor`` from the hover height (the old press).

    Examples
    --------
    >>> TouchSettings(force_range_n=(2.0, 6.0)).max_force_n
    15.0
    """

    max_yaw_deg: float = Field(30.0, ge=0, le=180)
    force_range_n: tuple[float, float] = (3.0, 8.0)
    max_force_n: float = Field(15.0, gt=0)
    dynamics_factor: float = Field(0.15, gt=0, le=1)
    press_dynamics_factor: float = Field(0.05, gt=0, le=1)
    max_dynamics_factor: float = Field(0.3, gt=0, le=1)
    dwell_s: float = Field(0.5, ge=0)
    max_press_mm: float = Field(8.0, gt=0)
    retries: int = Field(1, ge=0)
    approach_mm: float = Field(2.0, ge=0)
    press_speed_mm_s: float | None = Field(2.0, gt=0)

    @model_validator(mode="after")
    def _forces_within_the_limit(self) -> TouchSettings:
        low, high = self.force_range_n
        if not 0 < low <= high:
            raise ValueError(f"force_range_n must be 0 < low <= high, got {self.force_range_n}")
        if high > self.max_force_n:
            raise ValueError(f"force_range_n {self.force_range_n} exceeds max_force_n "
                             f"{self.max_force_n}")
        return self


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
    "none": "robot.arm.interface:NoArm",
    "franka": "robot.arm.franka:FrankaArm",
}
"""Arm kinds by name: a factory, or ``"module:attribute"`` imported on first use."""


def register_arm(kind: str, factory: str | Callable[..., Arm]) -> None:
    """Make ``make_arm(kind, ...)`` build arms with ``factory``."""
    ARMS[kind] = factory


def make_arm(kind: str = "none", **options: Any) -> Arm:
    """Build an arm by kind name (``none``, ``franka``), like
    :func:`robot.sensors.interface.make_sensor`.

    Examples
    --------
    >>> type(make_arm("none")).__name__
    'NoArm'
    """
    from robot.core.errors import ArmError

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
