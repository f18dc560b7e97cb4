"""The Sensor interface: poses, durations and the conformance checker."""

from __future__ import annotations

import math

import numpy as np
import pytest

from robot.core.errors import SensorCheckError, SensorError
from robot.sensors.interface import (
    IMAGE_SHAPE,
    PoseLimits,
    Sensor,
    TactileReading,
    TouchPose,
    check_sensor,
    sample_pose,
    simulated_duration,
)


def test_sample_pose_is_deterministic_for_a_seed():
    a = [sample_pose(np.random.default_rng(11)) for _ in range(3)]
    b = [sample_pose(np.random.default_rng(11)) for _ in range(3)]
    assert a == b
    assert sample_pose(np.random.default_rng(12)) != a[0]


def test_sample_pose_stays_within_limits():
    limits = PoseLimits(max_yaw_deg=30.0, max_offset_mm=2.0, depth_mm=(0.4, 0.5))
    rng = np.random.default_rng(0)
    poses = [sample_pose(rng, limits, platform=3) for _ in range(500)]
    assert all(-30.0 <= p.yaw_deg <= 30.0 for p in poses)
    assert all(math.hypot(p.x_mm, p.y_mm) <= 2.0 + 1e-12 for p in poses)
    assert all(0.4 <= p.depth_mm <= 0.5 for p in poses)
    assert {p.platform for p in poses} == {3}
    # uniform in the disc: half the area lies within radius 2/sqrt(2)
    inner = np.mean([math.hypot(p.x_mm, p.y_mm) < 2.0 / math.sqrt(2) for p in poses])
    assert 0.4 < inner < 0.6


def test_sample_pose_draws_four_numbers():
    """The pose stream depends only on the seed and the number of touches."""
    rng = np.random.default_rng(5)
    sample_pose(rng)
    reference = np.random.default_rng(5)
    reference.random(4)
    assert rng.random() == reference.random()


def test_full_yaw_range_is_wrapped():
    rng = np.random.default_rng(1)
    yaws = [sample_pose(rng).yaw_deg for _ in range(2000)]
    assert min(yaws) >= -180.0 and max(yaws) < 180.0
    assert min(yaws) < -170 and max(yaws) > 170


@pytest.mark.parametrize("kwargs, field", [
    ({"depth_mm": 0.0}, "depth_mm"),
    ({"depth_mm": -1.0}, "depth_mm"),
    ({"yaw_deg": float("nan")}, "yaw_deg"),
    ({"x_mm": float("inf")}, "x_mm"),
    ({"platform": 5}, "platform"),
])
def test_bad_pose_is_a_sensor_error_naming_the_field(kwargs, field):
    with pytest.raises(SensorError, match=field):
        TouchPose(**kwargs)


def test_bad_limits_are_sensor_errors():
    with pytest.raises(SensorError, match="max_yaw_deg"):
        PoseLimits(max_yaw_deg=200)
    with pytest.raises(SensorError, match="depth_mm"):
        PoseLimits(depth_mm=(0.5, 0.2))


def test_simulated_duration_by_hand():
    # 1 s dwell + in and out at 2 mm/s over 0.8 mm = 1 + 0.8 = 1.8 s
    assert simulated_duration(TouchPose(depth_mm=0.8)) == pytest.approx(1.8)
    assert simulated_duration(TouchPose(depth_mm=0.5), dwell_s=0.0,
                              press_speed_mm_s=1.0) == pytest.approx(1.0)


class _GoodSensor(Sensor):
    """A minimal honest backend: an image that is a function of fabric and pose."""

    name = "good"

    @property
    def fabrics(self):
        return ("A", "B")

    def touch(self, fabric, pose):
        if fabric not in self.fabrics:
            raise SensorError(f"unknown fabric {fabric}")
        seed = [ord(fabric), int(1000 * (pose.yaw_deg + 180)), int(1000 * pose.depth_mm)]
        image = np.random.default_rng(seed).integers(0, 256, IMAGE_SHAPE, dtype=np.uint8)
        return TactileReading(image, 1.0, {"fabric": fabric, "pose": pose.as_dict(),
                                           "source": self.name})


class _BrokenSensor(_GoodSensor):
    """Breaks the contract in several ways at once."""

    def touch(self, fabric, pose):
        if fabric not in self.fabrics:
            raise KeyError(fabric)
        image = self.np_random.random((240, 320, 3))  # float, and random per call
        return TactileReading(image, -1.0, {"fabric": fabric})


def test_check_sensor_accepts_a_conforming_backend():
    check_sensor(_GoodSensor())


def test_check_sensor_lists_every_broken_rule():
    with pytest.raises(SensorCheckError) as info:
        check_sensor(_BrokenSensor(), seed=None)  # type: ignore[arg-type]
    text = str(info.value)
    assert "dtype float64, expected uint8" in text
    assert "duration" in text
    assert "missing 'pose'" in text and "missing 'source'" in text
    assert "not deterministic" in text
    assert "raised KeyError, expected SensorError" in text


def test_np_random_is_seeded_by_reset():
    sensor = _GoodSensor()
    sensor.reset(seed=3)
    first = sensor.np_random.random()
    sensor.reset(seed=3)
    assert sensor.np_random.random() == first


@pytest.fixture
def registry():
    """The sensor registry, restored after the test."""
    from robot.sensors.interface import SENSORS, sensor_kinds

    sensor_kinds()  # the built-ins registered first, so the snapshot holds them
    saved = dict(SENSORS)
    yield SENSORS
    SENSORS.clear()
    SENSORS.update(saved)


def test_make_sensor_builds_registered_kinds(tmp_path, registry):
    from robot.sensors.interface import make_sensor, register_sensor
    from robot.sensors.replay import ReplaySensor

    (tmp_path / "F1").mkdir()
    from PIL import Image

    Image.new("RGB", (320, 240), (1, 2, 3)).save(tmp_path / "F1" / "a.png")
    assert isinstance(make_sensor("replay", root=tmp_path), ReplaySensor)
    register_sensor("good", _GoodSensor)
    assert isinstance(make_sensor("good"), _GoodSensor)
    with pytest.raises(SensorError, match="unknown sensor 'gelsight9'"):
        make_sensor("gelsight9")
    with pytest.raises(SensorError, match=r"sensor 'replay': .*unexpected keyword"):
        make_sensor("replay", root=tmp_path, colour="red")


def test_the_built_in_kinds_register_themselves_with_their_settings_models():
    import pkgutil

    import robot.sensors
    from robot.sensors.gelsight import GelSightSensor, GelSightSettings
    from robot.sensors.interface import sensor_kind, sensor_kinds
    from robot.sensors.replay import ReplaySensor, ReplaySettings
    from robot.sensors.synthetic import SyntheticSensor, SyntheticSettings

    assert {"gelsight", "replay", "synthetic"} <= set(sensor_kinds())
    assert [(sensor_kind(k).factory, sensor_kind(k).settings) for k in
            ("gelsight", "replay", "synthetic")] == [
        (GelSightSensor, GelSightSettings), (ReplaySensor, ReplaySettings),
        (SyntheticSensor, SyntheticSettings)]
    # each in its own module: the folder is the list
    modules = {m.name for m in pkgutil.iter_modules(robot.sensors.__path__)}
    assert {"gelsight", "replay", "synthetic"} <= modules


def test_a_sensor_block_is_validated_by_its_kinds_model(tmp_path):
    from pydantic import ValidationError

    from robot.sensors.interface import sensor_settings
    from robot.sensors.replay import ReplaySensor, ReplaySettings

    settings = sensor_settings({"kind": "replay", "path": "ds", "resize": True})
    assert isinstance(settings, ReplaySettings) and settings.resize is True
    (tmp_path / "ds" / "F1").mkdir(parents=True)
    from PIL import Image

    Image.new("RGB", (320, 240), (1, 2, 3)).save(tmp_path / "ds" / "F1" / "a.png")
    sensor = settings.build(tmp_path)  # "ds" is relative to the protocol's folder
    assert isinstance(sensor, ReplaySensor) and sensor.root == tmp_path / "ds"
    cases = [({"kind": "replay"}, ("path",), "missing"),
             ({"kind": "replay", "path": "ds", "crop": 0.1}, ("crop",), "extra_forbidden"),
             ({"kind": "gelsight", "crop": 0.7}, ("crop",), "less_than"),
             ({"kind": "camera9"}, ("kind",), "unknown_kind")]
    for data, loc, kind in cases:
        with pytest.raises(ValidationError) as info:
            sensor_settings(data)
        assert [(e["loc"], e["type"]) for e in info.value.errors()] == [(loc, kind)], data
    with pytest.raises(ValidationError, match=r"unknown sensor 'camera9' \(known: gelsight, "
                                              r"replay, synthetic\)"):
        sensor_settings({"kind": "camera9"})


def test_a_kind_registered_without_a_model_takes_no_fields(registry):
    from robot.sensors.interface import register_sensor, sensor_settings

    register_sensor("good", _GoodSensor)
    assert isinstance(sensor_settings({"kind": "good"}).build(None), _GoodSensor)
    with pytest.raises(ValueError, match="Extra inputs"):
        sensor_settings({"kind": "good", "colour": "red"})
