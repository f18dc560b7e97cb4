"""A sensor, an arm and a strategy added from this file alone, named by a protocol, run a trial.

Each registers the way a built-in does (a settings or parameter model with its
kind or name, in one place): nothing else in the suite is edited, and the
registrations are removed after each test.
"""

from __future__ import annotations

import numpy as np
import pytest
from pydantic import Field

from protocols import ProtocolError, read_table, robot_path
from protocols.paths import robot_derivative
from protocols.records import TOUCHES, TRIALS
from robot.arm.interface import ARMS, Arm, ArmSettings, arm_kinds, register_arm
from robot.execution.driver import run_protocol
from robot.runs.run_protocol import load_robot_protocol
from robot.sensors.interface import (
    SENSORS,
    Sensor,
    SensorSettings,
    TactileReading,
    TouchPose,
    register_sensor,
    sensor_kinds,
)
from robot.strategies import STRATEGIES, Strategy, StrategyParams, register_strategy

TINY_SET = ["model.weights=null", "model.input_size=[48, 64]", "model.rotations=2",
            "model.reference_copies=2", "model.mc_samples=3", "model.epochs_initial=1",
            "model.epochs_per_round=1"]


# ----------------------------------------------------------------------------- a toy sensor

class StripeSensor(Sensor):
    """Stripes whose period is a fabric's position in a list file; always 0.5 s a touch."""

    name = "stripes"

    def __init__(self, fabrics: list[str], step: float = 0.03):
        self._fabrics = tuple(fabrics)
        self.step = step

    @property
    def fabrics(self) -> tuple[str, ...]:
        return self._fabrics

    def touch(self, fabric: str, pose: TouchPose) -> TactileReading:
        from robot.core.errors import SensorError

        if fabric not in self._fabrics:
            raise SensorError(f"stripes: no fabric {fabric!r}")
        cols = np.arange(320)[None, :] + 0 * np.arange(240)[:, None]
        wave = np.sin((0.05 + self.step * self._fabrics.index(fabric)) * cols)
        noise = self.np_random.normal(0, 0.2, (240, 320))
        grey = np.clip(127 + 100 * (wave + noise), 0, 255).astype(np.uint8)
        return TactileReading(np.repeat(grey[:, :, None], 3, axis=2), 0.5,
                              {"fabric": fabric, "pose": pose.as_dict(), "source": self.name})


class StripeSettings(SensorSettings):
    """``sensor: {kind: stripes, fabrics_file: ..., step: ...}``."""

    fabrics_file: str
    step: float = Field(0.03, gt=0)

    def build(self, base_dir):
        # a relative path resolves against the protocol's folder, as the built-ins' do
        path = base_dir / self.fabrics_file
        return StripeSensor(path.read_text(encoding="utf-8").split(), step=self.step)


# ----------------------------------------------------------------------------- a toy arm

class LiftingArm(Arm):
    """No hardware: the sensor's capture, plus ``lift_s`` seconds a touch."""

    def __init__(self, lift_s: float):
        self.lift_s = lift_s
        self.platforms: list[int] = []

    def touch(self, platform, pose, capture):
        self.platforms.append(platform)
        reading = capture()
        return reading, float(reading.duration) + self.lift_s


class LiftingSettings(ArmSettings):
    """``arm: {kind: lifting, lift_s: ...}`` (and the touch fields every arm has)."""

    lift_s: float = Field(0.25, ge=0)

    def build(self, base_dir, *, dry_run=False):
        return LiftingArm(self.lift_s)


# ----------------------------------------------------------------------------- a toy strategy

class CycleParams(StrategyParams):
    start: int = Field(1, ge=1, le=4)


class Cycle(Strategy):
    """Touch the comparisons in turn from ``start``, whatever the model says."""

    name = "cycle"
    Params = CycleParams

    def reset(self, *, seed=None):
        super().reset(seed=seed)
        self.next = self.params.start

    def score(self, probs):
        return np.eye(4)[self.next - 1]

    def select(self, probs):
        chosen = super().select(probs)
        self.next = chosen % 4 + 1
        return chosen


@pytest.fixture
def toys():
    """Register the three toys; afterwards the registries are as they were."""
    sensor_kinds(), arm_kinds()  # the built-ins found first, so the snapshot holds them
    saved = dict(SENSORS), dict(ARMS), dict(STRATEGIES)
    register_sensor("stripes", StripeSensor, settings=StripeSettings)
    register_arm("lifting", LiftingArm, settings=LiftingSettings)
    register_strategy(Cycle)
    yield
    for registry, before in zip((SENSORS, ARMS, STRATEGIES), saved, strict=True):
        registry.clear()
        registry.update(before)


PROTOCOL = """kind: robot-run
name: toys
seed: 2
layouts: {random: {trials: 1}}
strategies: [variance, {name: cycle, start: 3}]
budgets: [7]
sensor: {kind: stripes, fabrics_file: fabrics.txt, step: 0.04}
arm: {kind: lifting, lift_s: 0.25}
"""


def write(tmp_path, text=PROTOCOL):
    (tmp_path / "fabrics.txt").write_text("A1 B2 C3 D4 E5\n", encoding="utf-8")
    path = tmp_path / "toys.yaml"
    path.write_text(text, encoding="utf-8")
    return path


def test_a_protocol_runs_a_trial_with_a_toy_sensor_arm_and_strategy(toys, tmp_path):
    path = write(tmp_path)
    spec = load_robot_protocol(path)
    assert isinstance(spec.sensor, StripeSettings) and spec.sensor.step == 0.04
    assert isinstance(spec.arm, LiftingSettings) and spec.arm.lift_s == 0.25
    assert spec.strategies[1].params == {"start": 3}
    run_protocol(path, tmp_path / "out", overrides=TINY_SET, progress=False)
    runs = sorted(p.name.removeprefix("sub-")
                  for p in robot_derivative(tmp_path / "out").glob("sub-*"))
    cycle = spec.strategies[1].label  # "cycle" + "p" + 6 hex digits: start is not the default
    assert runs == sorted(["variance07s2", f"{cycle}07s2"]) and cycle.startswith("cyclep")
    trials = read_table(robot_path(tmp_path / "out", f"{cycle}07s2", "beh"), TRIALS)
    assert trials["strategy"].tolist() == ["cycle"]  # the records name the strategy
    touches = read_table(robot_path(tmp_path / "out", f"{cycle}07s2", "events"), TOUCHES)
    # the initial 0-4, then the cycle from 3: 3, 4
    assert touches["object"].tolist() == [0, 1, 2, 3, 4, 3, 4]
    # every touch: the sensor's 0.5 s plus the arm's 0.25 s lift; onsets add up
    assert touches["duration"].tolist() == [0.75] * 7
    assert touches["onset"].tolist() == pytest.approx([0.75 * i for i in range(7)])


@pytest.mark.parametrize("change,line,message", [
    ("{name: cycle, start: 3}", 5, "strategies.1.start: Input should be less than or equal "
                                   "to 4"),
    ("step: 0.04}", 7, "sensor.step: Input should be greater than 0"),
    ("lift_s: 0.25}", 8, "arm.lift_s: Input should be greater than or equal to 0"),
    ("kind: stripes,", 7, "sensor.kind: unknown sensor 'stripez' (known: gelsight, replay, "
                          "stripes, synthetic)"),
])
def test_the_toys_settings_are_validated_at_load_with_the_line(toys, tmp_path, change, line,
                                                               message):
    bad = {"{name: cycle, start: 3}": "{name: cycle, start: 9}", "step: 0.04}": "step: -1}",
           "lift_s: 0.25}": "lift_s: -1}", "kind: stripes,": "kind: stripez,"}[change]
    path = write(tmp_path, PROTOCOL.replace(change, bad))
    with pytest.raises(ProtocolError) as info:
        load_robot_protocol(path)
    assert str(info.value) == f"{path}: line {line}: {message}"


def test_the_registrations_are_gone_after_the_test(tmp_path):
    assert "stripes" not in SENSORS and "lifting" not in ARMS and "cycle" not in STRATEGIES
    with pytest.raises(ProtocolError, match="unknown strategy 'cycle'"):
        load_robot_protocol(write(tmp_path))
