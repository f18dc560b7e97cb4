"""The ``robot-run`` protocol kind: what a robot run is, as a YAML file.

The model lives in the robot wing, not in ``protocols/``: its fields (model
names, dropout placement, training regime) are the robot's vocabulary, which
the ground floor should not need to know, and it registers itself with
:func:`protocols.register_protocol_kind` when ``robot`` loads it. The shipped
files are ``protocols/robot-*.yaml`` (see ``docs/robot-runs.md``).

Example file::

    kind: robot-run
    name: paper-robot
    seed: 0
    layouts: {design: design/canonical_design.tsv}
    strategies: [variance, entropy, random, yoto]
    budgets: [25]
    model: {name: inception-s, train_layers: all, input_size: [240, 320]}
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Literal, cast

from pydantic import Field, field_validator, model_validator

from protocols import ProtocolError, register_protocol_kind
from protocols.protocol import ProtocolModel, read_protocol_data, validate_protocol
from robot.arm.interface import TouchSettings
from robot.core.budget import check_budgets
from robot.model.learner import LearnerSettings
from robot.strategies import STRATEGIES

__all__ = ["ArmSettings", "LayoutSource", "RandomLayouts", "RobotRunProtocol",
           "SensorSettings", "load_robot_protocol"]


class RandomLayouts(ProtocolModel):
    """Random fabric subsets: each trial draws 4 comparisons and the match position."""

    trials: int = Field(32, ge=1)
    fabrics: list[str] | None = Field(
        None, description="Fabrics to draw from (default: every fabric of the sensor)")


class LayoutSource(ProtocolModel):
    """Where the trials' layouts come from: a design.tsv, or random subsets."""

    design: str | None = Field(None, description="Path of a design.tsv (relative to the YAML)")
    participant: str | None = Field(
        None, description="Which participant's rows of the design (default: the first)")
    random: RandomLayouts | None = None

    @model_validator(mode="after")
    def _one_source(self) -> LayoutSource:
        if (self.design is None) == (self.random is None):
            raise ValueError("give exactly one of 'design' or 'random'")
        return self


class SensorSettings(ProtocolModel):
    """The tactile data source."""

    kind: Literal["synthetic", "replay", "gelsight"] = "synthetic"
    catalogue: str | None = Field(None, description="Synthetic: catalogue YAML, or a packaged name "
                                     "(wovens, families; default: wovens)")
    path: str | None = Field(None, description="Replay: the dataset folder")
    pattern: str = Field("{fabric}/{sample}.{ext}",
                         description="Replay: relative path of an image (robot.sensors.replay)")
    resize: bool = Field(False, description="Replay: resample images of another size to "
                                            "320x240")
    cache_dir: str | None = None
    device: str | int | None = Field(
        None, description="GelSight: camera index or path (default: found by name)")
    crop: float = Field(0.15, ge=0, lt=0.5, description="GelSight: border fraction cropped")
    timeout_s: float = Field(2.0, gt=0, description="GelSight: longest wait for a frame")

    @model_validator(mode="after")
    def _replay_needs_path(self) -> SensorSettings:
        if self.kind == "replay" and not self.path:
            raise ValueError("a replay sensor needs 'path'")
        return self


class ArmSettings(TouchSettings):
    """What moves the sensor: nothing (simulated and replayed touches) or a Franka.

    The touch fields (force range, limits, dynamics, dwell, retries) are
    :class:`robot.arm.interface.TouchSettings`'s, inherited: one name, default and check each.
    """

    kind: Literal["none", "franka"] = "none"
    calibration: str | None = Field(
        None, description="Franka: the file `tart robot calibrate` wrote (relative to the YAML)")
    host: str | None = Field(None, description="Franka: robot address (default: the "
                                               "calibration's)")

    @model_validator(mode="after")
    def _franka_needs_calibration(self) -> ArmSettings:
        if self.kind == "franka" and not self.calibration:
            raise ValueError("a franka arm needs 'calibration' (run `tart robot calibrate`)")
        return self

    def touch_settings(self) -> TouchSettings:
        """The arm's own settings (this block without ``kind``, ``calibration``, ``host``)."""
        return TouchSettings(**self.model_dump(exclude={"kind", "calibration", "host"}))


class RobotRunProtocol(ProtocolModel):
    """A robot experiment: layouts, strategies, budgets, seeds, sensor and model."""

    kind: Literal["robot-run"]
    name: str
    description: str = ""
    label: str | None = Field(None, pattern=r"^[0-9a-zA-Z]*$",
                              description="Prefix of the run labels (letters and digits)")
    seed: int = Field(0, ge=0)
    seeds: int = Field(1, ge=1, description="Independent repetitions of every trial (and of "
                                            "every matched run)")
    layouts: LayoutSource
    strategies: list[str] = Field(
        default_factory=lambda: ["variance", "entropy", "random", "yoto"])
    budgets: list[int] = Field(default_factory=lambda: [25])
    sensor: SensorSettings = SensorSettings()
    arm: ArmSettings = ArmSettings()
    model: LearnerSettings = LearnerSettings()

    @field_validator("strategies")
    @classmethod
    def _known_strategies(cls, names: list[str]) -> list[str]:
        unknown = [n for n in names if n not in STRATEGIES]
        if unknown:
            raise ValueError(f"unknown strategy {unknown[0]!r} (one of {', '.join(STRATEGIES)})")
        if not names:
            raise ValueError("at least one strategy")
        return names

    @field_validator("budgets")
    @classmethod
    def _budgets_cover_the_initial_touches(cls, budgets: list[int]) -> list[int]:
        return check_budgets(budgets)


register_protocol_kind("robot-run", RobotRunProtocol)


def load_robot_protocol(path: str | Path, overrides: Sequence[str] | None = None
                        ) -> RobotRunProtocol:
    """Load a ``robot-run`` YAML file (errors name the file, line and field).

    ``overrides``: ``key=value`` items applied before validation (``--set``).
    """
    data = read_protocol_data(path)
    if data.get("kind") == "robot-sweep":
        raise ProtocolError(f"{path}: line {data['__lines__'].get('kind', 1)}: kind: a "
                            f"robot-sweep file: run it with `tart robot sweep {path}`")
    return cast(RobotRunProtocol, validate_protocol(data, path, "robot-run", overrides))
