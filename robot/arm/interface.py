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
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from pydantic import Field, ValidationError, model_validator
from pydantic_core import InitErrorDetails, PydanticCustomError

from protocols.protocol import ProtocolModel
from robot.core.plugins import import_package_modules
from robot.sensors.interface import TactileReading, TouchPose

__all__ = ["ARMS", "Arm", "ArmKind", "ArmSettings", "NoArm", "TouchSettings", "arm_kind",
           "arm_kinds", "arm_settings", "make_arm", "mark_aborted", "register_arm"]


class TouchSettings(ProtocolModel):
    """How an arm touches, and the limits it checks (the protocol's ``arm:`` fields).

    One model serves the protocol file (``arm:`` in a ``robot-run`` YAML, which
    adds ``kind`` and the kind's own fields: :class:`ArmSettings`)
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


class ArmSettings(TouchSettings):
    """A protocol's ``arm:`` block: its ``kind`` and the fields of that kind's model.

    The touch fields (force range, limits, dynamics, dwell, retries) are
    :class:`TouchSettings`'s, inherited by every kind: one name, default and
    check each. A kind with more fields (the Franka's calibration) subclasses
    this in its own module and registers it with :func:`register_arm`; a
    protocol's block is validated by the model of the kind it names.
    """

    kind: str = "none"

    def touch_settings(self) -> TouchSettings:
        """The touch fields alone (this block without ``kind`` and the kind's own fields)."""
        return TouchSettings(**{name: getattr(self, name) for name in TouchSettings.model_fields})

    def build(self, base_dir: Path, *, dry_run: bool = False) -> Arm:
        """The arm these settings describe; relative paths resolve against ``base_dir``
        (the protocol file's folder). ``dry_run``: plan and check, never connect.

        By default the kind's factory, with no options.
        """
        return make_arm(self.kind)


@dataclass(frozen=True)
class ArmKind:
    """One registered arm kind: the factory :func:`make_arm` calls (a callable, or
    ``"module:attribute"`` imported on first use) and the protocol's settings model."""

    factory: str | Callable[..., Arm]
    settings: type[ArmSettings] = ArmSettings


ARMS: dict[str, ArmKind] = {}
"""Arm kinds by name. ``none`` registers below; the others register themselves when
their modules are imported, and :func:`arm_kind` imports every module of :mod:`robot.arm`
(``pkgutil``) the first time a kind is missing, so no list names them."""


def register_arm(kind: str, factory: str | Callable[..., Arm], *,
                 settings: type[ArmSettings] = ArmSettings) -> None:
    """Register an arm kind: ``make_arm(kind, **options)`` calls ``factory(**options)``; a
    protocol's ``arm: {kind: <kind>, ...}`` is validated by ``settings`` and built by its
    :meth:`ArmSettings.build`.

    A test that registers a kind and restores :data:`ARMS` afterwards takes its copy after
    :func:`arm_kinds` (which registers the built-ins)."""
    if not (isinstance(settings, type) and issubclass(settings, ArmSettings)):
        raise TypeError(f"arm {kind!r}: settings must subclass ArmSettings")
    ARMS[kind] = ArmKind(factory, settings)


def _discover() -> None:
    import_package_modules(__name__.rpartition(".")[0])


def arm_kinds() -> tuple[str, ...]:
    """Every registered arm kind, sorted (the built-ins found first)."""
    _discover()
    return tuple(sorted(ARMS))


def arm_kind(kind: str) -> ArmKind:
    """The registered kind ``kind`` (:class:`~robot.core.errors.ArmError` naming the known
    kinds if none)."""
    from robot.core.errors import ArmError

    if kind not in ARMS:
        _discover()
    try:
        return ARMS[kind]
    except (KeyError, TypeError):
        raise ArmError(f"unknown arm {kind!r} (known: {', '.join(arm_kinds())})") from None


def arm_settings(data: Any) -> ArmSettings:
    """Validate a protocol's ``arm:`` block with the model of the kind it names.

    Raises ``pydantic.ValidationError`` located at the field (``kind`` for an
    unknown kind, listing the known ones), so a protocol's error names the line.

    Examples
    --------
    >>> arm_settings({"kind": "none", "dwell_s": 0.2}).touch_settings().dwell_s
    0.2
    """
    from robot.core.errors import ArmError

    if isinstance(data, ArmSettings):
        return data
    if not isinstance(data, Mapping):
        raise ValueError(f"an arm is a mapping with a 'kind' (one of {', '.join(arm_kinds())}),"
                         f" got {data!r}")
    kind = data.get("kind", "none")
    try:
        settings = arm_kind(kind).settings
    except ArmError as exc:
        raise ValidationError.from_exception_data("ArmSettings", [InitErrorDetails(
            type=PydanticCustomError("unknown_kind", str(exc).replace("{", "{{").replace(
                "}", "}}")), loc=("kind",), input=kind)]) from None
    return settings.model_validate(data)


def make_arm(kind: str = "none", **options: Any) -> Arm:
    """Build an arm by kind name (``none``, ``franka``), like
    :func:`robot.sensors.interface.make_sensor`.

    Examples
    --------
    >>> type(make_arm("none")).__name__
    'NoArm'
    """
    factory = arm_kind(kind).factory
    if isinstance(factory, str):
        module, _, attribute = factory.partition(":")
        factory = getattr(importlib.import_module(module), attribute)
    return factory(**options)


register_arm("none", NoArm)


def mark_aborted(root: Any, run: str, trial: int, reason: str,
                 design_trial: int | None = None) -> Any:
    """Record that ``trial`` of ``run`` was aborted (the arm gave up), atomically.

    Appends to the run's ``..._aborted.json`` beside its records
    (:func:`protocols.robot_path`; a list of aborts). The trial's records are not
    written, so a rerun of the protocol starts again at this trial.
    """
    import datetime
    import json

    from protocols.atomic import atomic_write_text
    from protocols.paths import robot_path

    path = Path(robot_path(root, run, "aborted", ext=".json"))
    aborts = json.loads(path.read_text(encoding="utf-8")) if path.exists() else []
    aborts.append({"trial": int(trial), "design_trial": design_trial, "reason": reason,
                   "time": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds")})
    return atomic_write_text(path, json.dumps(aborts, indent=2) + "\n")
