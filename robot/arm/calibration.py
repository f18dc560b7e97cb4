"""Platform calibration of the Franka: where the five platforms are, and where the arm may go.

``tart robot calibrate`` asks the operator to guide the arm by hand until the
gel of the GelSight Mini just touches the centre of each platform's fabric
(0 = reference, leftmost, then 1-4) and to press Enter; the end-effector pose
(base frame) at that moment is the platform's *contact pose*. The file it
writes (``kind: robot-calibration``, YAML, validated on load with the file,
line and field of every fault) holds:

- ``platforms``: for each platform 0-4 the contact position ``[x, y, z]`` (m)
  and the sensor orientation ``quaternion`` ``[x, y, z, w]``;
- ``hover_height``: how far above a platform's surface the arm hovers, rotates
  and starts its descent (m);
- ``workspace``: the box (base frame, m) that no target of any motion may
  leave; by default the platforms' bounding box grown by ``margin`` sideways,
  ``below`` under the lowest surface and ``hover_height + above`` over the
  highest one.

Examples
--------
>>> poses = [((x, 0.0, 0.1), (1.0, 0.0, 0.0, 0.0)) for x in (0.4, 0.5, 0.6, 0.7, 0.8)]
>>> cal = calibrate_from_poses(poses, hover_height=0.03)
>>> cal.hover_position(2)
(0.6, 0.0, 0.13)
>>> cal.workspace.contains((0.6, 0.0, 0.13)), cal.workspace.contains((0.6, 0.0, -0.5))
(True, False)
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, Literal, cast

import yaml
from pydantic import Field, field_validator, model_validator

from protocols import load_protocol, register_protocol_kind
from protocols.atomic import atomic_write_text
from protocols.errors import TartError
from protocols.protocol import ProtocolModel
from protocols.records import OBJECTS

__all__ = ["DEFAULT_HOVER_HEIGHT_M", "DEFAULT_MARGIN_M", "Calibration", "CalibrationError",
           "PlatformPose", "Workspace", "calibrate_from_poses", "calibrate_interactive",
           "load_calibration", "write_calibration"]

DEFAULT_HOVER_HEIGHT_M = 0.03
"""How far above a platform's contact the arm hovers by default (m)."""
DEFAULT_MARGIN_M = 0.10
"""The workspace's default margin around the platforms, sideways (m)."""

Vector3 = tuple[float, float, float]
Quaternion = tuple[float, float, float, float]


class CalibrationError(TartError):
    """Calibration failed or was cancelled (nothing was written)."""


class Workspace(ProtocolModel):
    """An axis-aligned box in the robot's base frame (m)."""

    min: tuple[float, float, float]
    max: tuple[float, float, float]

    @model_validator(mode="after")
    def _ordered(self) -> Workspace:
        for axis, low, high in zip("xyz", self.min, self.max, strict=True):
            if not low < high:
                raise ValueError(f"workspace {axis}: min {low} must be below max {high}")
        return self

    def contains(self, point: Sequence[float]) -> bool:
        """Whether ``point`` (x, y, z) lies in the box (edges included)."""
        return all(low <= p <= high for p, low, high in zip(point, self.min, self.max,
                                                            strict=True))

    def violation(self, point: Sequence[float]) -> str | None:
        """A phrase naming the first axis on which ``point`` leaves the box, or ``None``."""
        for axis, p, low, high in zip("xyz", point, self.min, self.max, strict=True):
            if p < low:
                return f"{axis} = {p:.4f} m is below the workspace minimum {low:.4f} m"
            if p > high:
                return f"{axis} = {p:.4f} m is above the workspace maximum {high:.4f} m"
        return None


class PlatformPose(ProtocolModel):
    """The end-effector pose at which the gel just touches a platform's fabric."""

    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)

    @field_validator("position", "quaternion")
    @classmethod
    def _finite(cls, values: tuple[float, ...]) -> tuple[float, ...]:
        if not all(math.isfinite(v) for v in values):
            raise ValueError("must be finite numbers")
        return values

    @field_validator("quaternion")
    @classmethod
    def _unit(cls, q: tuple[float, float, float, float]) -> tuple[float, float, float, float]:
        norm = math.sqrt(sum(v * v for v in q))
        if not 0.99 < norm < 1.01:
            raise ValueError(f"quaternion must have unit length, got {norm:.4f}")
        return cast(Quaternion, tuple(v / norm for v in q))


class Calibration(ProtocolModel):
    """Where the platforms are and where the arm may go (see the module docstring)."""

    kind: Literal["robot-calibration"] = "robot-calibration"
    robot: str = Field("", description="The robot's host name when it was calibrated")
    platforms: dict[int, PlatformPose]
    hover_height: float = Field(DEFAULT_HOVER_HEIGHT_M, gt=0.005, le=0.3)
    workspace: Workspace

    @field_validator("platforms")
    @classmethod
    def _all_five(cls, platforms: dict[int, PlatformPose]) -> dict[int, PlatformPose]:
        missing = [p for p in OBJECTS if p not in platforms]
        extra = [p for p in platforms if p not in OBJECTS]
        if missing or extra:
            raise ValueError(f"need platforms 0-4 exactly (missing: {missing or 'none'}, "
                             f"unknown: {extra or 'none'})")
        return platforms

    @model_validator(mode="after")
    def _platforms_in_workspace(self) -> Calibration:
        for platform, pose in sorted(self.platforms.items()):
            for what, point in (("contact", pose.position),
                                ("hover", self.hover_position(platform))):
                problem = self.workspace.violation(point)
                if problem:
                    raise ValueError(f"platform {platform}: {what} position {problem}")
        return self

    def surface(self, platform: int) -> Vector3:
        """The contact position of ``platform``."""
        return cast(Vector3, tuple(self.platforms[platform].position))

    def hover_position(self, platform: int) -> Vector3:
        """``hover_height`` above the platform's contact position."""
        x, y, z = self.platforms[platform].position
        return (x, y, round(z + self.hover_height, 9))

    @property
    def safe_height(self) -> float:
        """The height of the highest hover position: what a lift returns to at least."""
        return max(self.hover_position(p)[2] for p in OBJECTS)


register_protocol_kind("robot-calibration", Calibration)


def calibrate_from_poses(
    poses: Sequence[tuple[Sequence[float], Sequence[float]]],
    *,
    hover_height: float = DEFAULT_HOVER_HEIGHT_M,
    margin: float = DEFAULT_MARGIN_M,
    below: float = 0.02,
    above: float = 0.15,
    robot: str = "",
) -> Calibration:
    """A calibration from the five contact poses ``(position, quaternion)``, platforms 0-4.

    The workspace is the platforms' bounding box grown by ``margin`` in x and y,
    by ``below`` under the lowest contact and ``hover_height + above`` over the
    highest (all in metres).
    """
    if len(poses) != 5:
        raise ValueError(f"need the poses of the 5 platforms, got {len(poses)}")
    positions = [tuple(float(v) for v in p) for p, _ in poses]
    lows = [min(p[i] for p in positions) for i in range(3)]
    highs = [max(p[i] for p in positions) for i in range(3)]
    workspace = Workspace(min=(lows[0] - margin, lows[1] - margin, lows[2] - below),
                          max=(highs[0] + margin, highs[1] + margin,
                               highs[2] + hover_height + above))
    platforms = {i: PlatformPose(position=cast(Vector3, positions[i]),
                                 quaternion=cast(Quaternion, tuple(float(v) for v in q)))
                 for i, (_, q) in enumerate(poses)}
    return Calibration(robot=robot, platforms=platforms, hover_height=hover_height,
                       workspace=workspace)


def write_calibration(path: str | Path, calibration: Calibration) -> Path:
    """Write ``calibration`` as YAML, atomically."""
    data = calibration.model_dump(mode="json")
    data["platforms"] = {int(k): {"position": [round(v, 6) for v in p["position"]],
                                  "quaternion": [round(v, 8) for v in p["quaternion"]]}
                         for k, p in data["platforms"].items()}
    data["workspace"] = {k: [round(v, 6) for v in data["workspace"][k]] for k in ("min", "max")}
    header = ("# Platform calibration written by `tart robot calibrate` "
              "(positions in m, base frame; quaternions x, y, z, w).\n")
    return atomic_write_text(path, header + yaml.safe_dump(data, sort_keys=False,
                                                           default_flow_style=None))


def load_calibration(path: str | Path) -> Calibration:
    """Load a calibration file (errors name the file, line and field)."""
    return cast(Calibration, load_protocol(path, kind="robot-calibration"))


def calibrate_interactive(
    read_pose: Callable[[], tuple[Sequence[float], Sequence[float]]],
    *,
    ask: Callable[[str], str] = input,
    echo: Callable[[str], None] = print,
    **options: Any,
) -> Calibration:
    """Ask the operator to guide the arm to each platform and take its pose on Enter.

    Parameters
    ----------
    read_pose
        Returns the end effector's current ``(position, quaternion)``.
    ask
        Prompts and waits for Enter (``input``); typing ``q`` cancels.
    echo
        Prints progress.
    **options
        Passed to :func:`calibrate_from_poses` (``hover_height``, ``margin``, ...).
    """
    names = ["reference (leftmost)", "comparison 1", "comparison 2", "comparison 3",
             "comparison 4 (rightmost)"]
    poses = []
    for platform, name in enumerate(names):
        answer = ask(f"Guide the sensor onto platform {platform}, {name}: gel just touching "
                     "the fabric's centre, then press Enter (q to cancel) ")
        if answer.strip().lower() in ("q", "quit"):
            raise CalibrationError("calibration cancelled; nothing written")
        position, quaternion = read_pose()
        poses.append((tuple(float(v) for v in position), tuple(float(v) for v in quaternion)))
        x, y, z = poses[-1][0]
        echo(f"platform {platform}: x={x:+.4f} y={y:+.4f} z={z:+.4f} m")
    try:
        return calibrate_from_poses(poses, **options)
    except ValueError as exc:
        raise CalibrationError(f"calibration: {exc}") from None
