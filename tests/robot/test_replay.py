"""Dataset replay: a tiny data set written by the test, and broken ones."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from PIL import Image

from robot.core.errors import SensorError
from robot.sensors.interface import TouchPose, check_sensor
from robot.sensors.replay import ReplaySensor, pattern_regex


def _image(value: int, size=(320, 240)) -> Image.Image:
    """A recognisable image: a gradient plus a constant that identifies the sample."""
    w, h = size
    base = np.add.outer(np.arange(h) % 50, np.arange(w) % 50).astype(np.uint8)
    rgb = np.stack([base, np.full_like(base, value), base[::-1]], axis=-1)
    return Image.fromarray(rgb)


def _dataset(root: Path, fabrics=("F01", "F02", "F03"), n=3, ext="png") -> Path:
    for f, fabric in enumerate(fabrics):
        (root / fabric).mkdir(parents=True, exist_ok=True)
        for k in range(n):
            _image(10 * f + k).save(root / fabric / f"{k:04d}.{ext}")
    return root


def _sample_value(reading) -> int:
    return int(reading.image[0, 0, 1])


def test_replay_reads_the_tiny_data_set(tmp_path):
    sensor = ReplaySensor(_dataset(tmp_path / "ds"))
    assert sensor.fabrics == ("F01", "F02", "F03")
    sensor.reset(seed=0)
    reading = sensor.touch("F02", TouchPose())
    assert reading.image.shape == (240, 320, 3) and reading.image.dtype == np.uint8
    assert _sample_value(reading) in (10, 11, 12)  # one of F02's own images
    assert reading.metadata["sample"].startswith("F02/")
    assert reading.metadata["pose_applied"] is False
    assert reading.duration == pytest.approx(1.0 + 2 * 0.6 / 2.0)


def test_samples_are_drawn_without_replacement_within_a_trial(tmp_path):
    sensor = ReplaySensor(_dataset(tmp_path / "ds"))
    sensor.reset(seed=1)
    values = {_sample_value(sensor.touch("F03", TouchPose())) for _ in range(3)}
    assert values == {20, 21, 22}
    with pytest.raises(SensorError, match=r"F03 has 3 sample\(s\) but this trial touched it 4"):
        sensor.touch("F03", TouchPose())
    sensor.reset()  # a new trial may draw them again
    assert _sample_value(sensor.touch("F03", TouchPose())) in (20, 21, 22)


def test_same_seed_same_draws(tmp_path):
    sensor = ReplaySensor(_dataset(tmp_path / "ds", n=6))

    def draws(seed):
        sensor.reset(seed=seed)
        return [sensor.touch("F01", TouchPose()).metadata["sample"] for _ in range(6)]

    assert draws(4) == draws(4)
    assert sorted(draws(4)) == [f"F01/{k:04d}.png" for k in range(6)]
    assert any(draws(s) != draws(4) for s in range(5, 10))


def test_replay_passes_the_conformance_check(tmp_path):
    check_sensor(ReplaySensor(_dataset(tmp_path / "ds")), touches=2)


def test_custom_pattern_maps_another_layout(tmp_path):
    root = tmp_path / "acp"
    (root / "session1").mkdir(parents=True)
    for k in range(2):
        _image(k).save(root / "session1" / f"cotton7_{k}.jpg", quality=95)
    _image(0).save(root / "session1" / "notes.png")  # does not match: ignored
    sensor = ReplaySensor(root, pattern="**/cotton{fabric}_{sample}.{ext}")
    assert sensor.fabrics == ("7",)
    assert len(sensor.samples("7")) == 2


def test_unreadable_image_is_named(tmp_path):
    root = _dataset(tmp_path / "ds", n=1)
    bad = root / "F01" / "0000.png"
    bad.write_bytes(b"not a png at all")
    sensor = ReplaySensor(root)
    sensor.reset(seed=0)
    with pytest.raises(SensorError, match=rf"{bad}: cannot read image"):
        sensor.touch("F01", TouchPose())
    with pytest.raises(SensorError, match=r"F01/0000\.png: cannot read image"):
        sensor.verify()


def test_wrong_size_is_named_or_resized(tmp_path):
    root = _dataset(tmp_path / "ds", n=1)
    odd = root / "F02" / "0000.png"
    _image(3, size=(640, 480)).save(odd)
    sensor = ReplaySensor(root)
    sensor.reset(seed=0)
    with pytest.raises(SensorError, match=rf"{odd}: image is 640x480, expected 320x240"):
        sensor.touch("F02", TouchPose())
    resized = ReplaySensor(root, resize=True)
    resized.reset(seed=0)
    assert resized.touch("F02", TouchPose()).image.shape == (240, 320, 3)


def test_too_few_samples_and_empty_data_sets(tmp_path):
    root = _dataset(tmp_path / "ds", n=2)
    with pytest.raises(SensorError, match=r"F01: fabric F01 has 2 sample\(s\), at least 5"):
        ReplaySensor(root, min_samples=5)
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(SensorError, match="no images match the pattern"):
        ReplaySensor(empty)
    with pytest.raises(SensorError, match="folder not found"):
        ReplaySensor(tmp_path / "missing")
    with pytest.raises(SensorError, match=r"no samples of fabric 'F09'"):
        ReplaySensor(root).touch("F09", TouchPose())


def test_pattern_needs_a_fabric():
    with pytest.raises(SensorError, match="must contain"):
        pattern_regex("{sample}.png")
    assert pattern_regex("{fabric}/{sample}.{ext}").fullmatch("F1/a/b.png") is None
