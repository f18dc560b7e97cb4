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
    strategies: [variance, entropy, random, yoto, {name: toptwo, beta: 0.6}]
    budgets: [25]
    model: {name: inception-s, train_layers: all, input_size: [240, 320]}

The ``sensor:`` and ``arm:`` blocks are validated by the settings model of the
kind they name (:func:`robot.sensors.interface.sensor_settings`,
:func:`robot.arm.interface.arm_settings`), the strategies by their registry
(:class:`robot.strategies.StrategySpec`): a kind or strategy added in its own
module is accepted here without a change to this file.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal, cast

from pydantic import Field, SerializeAsAny, ValidationError, field_validator, model_validator
from pydantic_core import InitErrorDetails

from protocols import ProtocolError, register_protocol_kind
from protocols.protocol import ProtocolModel, read_protocol_data, validate_protocol
from robot.arm.interface import ArmSettings, arm_settings
from robot.core.budget import check_budgets
from robot.model.learner import LearnerSettings
from robot.sensors.interface import SensorSettings, sensor_settings
from robot.strategies import StrategySpec, default_strategies

__all__ = ["DEFAULT_ARM", "DEFAULT_SENSOR", "ArmSettings", "LayoutSource", "RandomLayouts",
           "RobotRunProtocol", "SensorSettings", "load_robot_protocol"]

DEFAULT_SENSOR = "synthetic"
"""The sensor of a protocol that names none (or a ``sensor:`` block without ``kind``)."""

DEFAULT_ARM = "none"
"""The arm of a protocol that names none: touches are the sensor's own."""


def _strategy_or_error(index: int, item: Any) -> StrategySpec:
    """Item ``index`` of ``strategies:``; an unknown name is an error of the list (its line),
    a refused parameter an error of that parameter (``strategies.1.beta``)."""
    try:
        return StrategySpec.model_validate(item)
    except ValidationError as exc:
        errors = exc.errors()
        if not any(error["loc"] for error in errors):
            raise ValueError(str(errors[0].get("ctx", {}).get("error", exc))) from None
        raise ValidationError.from_exception_data("StrategySpec", [InitErrorDetails(
            type=error["type"], loc=(index, *error["loc"]), input=error["input"],
            **({"ctx": error["ctx"]} if "ctx" in error else {}))  # type: ignore[typeddict-item]
            for error in errors]) from None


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
    strategies: list[StrategySpec] = Field(
        default_factory=lambda: [StrategySpec.model_validate(n) for n in default_strategies()],
        description="Names, or mappings of a name and parameters: "
                    "[variance, {name: toptwo, beta: 0.6}] (default: the paper's)")
    budgets: list[int] = Field(default_factory=lambda: [25])
    sensor: SerializeAsAny[SensorSettings] = Field(
        default_factory=lambda: sensor_settings({"kind": DEFAULT_SENSOR}),
        description="The tactile data source: {kind: ..., <that kind's fields>}")
    arm: SerializeAsAny[ArmSettings] = Field(
        default_factory=lambda: arm_settings({"kind": DEFAULT_ARM}),
        description="What moves the sensor: {kind: ..., <that kind's fields>}")
    model: LearnerSettings = LearnerSettings()

    @field_validator("strategies", mode="before")
    @classmethod
    def _strategies_by_registry(cls, items: Any) -> Any:
        if not isinstance(items, list):
            return items
        specs = [_strategy_or_error(i, item) for i, item in enumerate(items)]
        if not specs:
            raise ValueError("at least one strategy")
        labels = [spec.label for spec in specs]
        twice = sorted({label for label in labels if labels.count(label) > 1})
        if twice:
            raise ValueError(f"strategy {twice[0]!r} is named twice (same name and parameters)")
        return specs

    @field_validator("sensor", mode="before")
    @classmethod
    def _sensor_by_registry(cls, data: Any) -> SensorSettings:
        if isinstance(data, dict) and "kind" not in data:
            data = {**data, "kind": DEFAULT_SENSOR}
        return sensor_settings(data)

    @field_validator("arm", mode="before")
    @classmethod
    def _arm_by_registry(cls, data: Any) -> ArmSettings:
        return arm_settings(data)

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
