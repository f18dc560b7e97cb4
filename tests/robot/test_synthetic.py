"""Synthetic GelSight Mini touches: image contract, determinism, variation, the cache."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.ndimage import gaussian_filter

pytest.importorskip("taxim")
pytest.importorskip("jax")

from robot.core.cache import touch_key
from robot.core.errors import SensorError
from robot.fabrics.catalogue import default_catalogue_path, load_catalogue
from robot.sensors.interface import TouchPose, check_sensor, sample_pose
from robot.sensors.synthetic import MAX_OFFSET_MM, SyntheticSensor

pytestmark = pytest.mark.sim


def _texture(image: np.ndarray) -> np.ndarray:
    gray = image.astype(float).mean(axis=2)
    return gray - gaussian_filter(gray, 8.0)


@pytest.fixture
def sensor(tmp_path):
    return SyntheticSensor(cache_dir=tmp_path / "cache")


def test_image_contract(sensor):
    reading = sensor.touch("F01", TouchPose(yaw_deg=20, x_mm=1.0, y_mm=-2.0, depth_mm=0.5))
    assert reading.image.shape == (240, 320, 3)
    assert reading.image.dtype == np.uint8
    assert 0 <= reading.image.min() < reading.image.max() <= 255
    # a GelSight Mini frame is lit, not black or saturated: mid-range mean, greenish-blue
    mean = reading.image.reshape(-1, 3).mean(axis=0)
    assert 40 < mean.mean() < 200
    assert mean[1] > mean[0] * 0.8 and mean[2] > mean[0] * 0.8
    assert reading.duration == pytest.approx(1.0 + 2 * 0.5 / 2.0)
    assert reading.metadata["fabric"] == "F01" and reading.metadata["source"] == "synthetic"


def test_same_seed_same_images_across_sensors(tmp_path):
    poses = [sample_pose(np.random.default_rng(7)) for _ in range(2)]
    a = SyntheticSensor(use_cache=False)
    b = SyntheticSensor(cache_dir=tmp_path / "other")
    for pose in poses:
        np.testing.assert_array_equal(a.touch("F05", pose).image, b.touch("F05", pose).image)


def test_touches_of_one_fabric_vary_with_the_pose(sensor):
    base = TouchPose(yaw_deg=0.0, x_mm=0.0, y_mm=0.0, depth_mm=0.5)
    image = sensor.touch("F14", base).image.astype(float)
    for other in (TouchPose(yaw_deg=40.0, depth_mm=0.5), TouchPose(x_mm=1.3, depth_mm=0.5)):
        moved = sensor.touch("F14", other).image.astype(float)
        assert np.abs(moved - image).mean() > 2.0


def test_a_deeper_press_shows_more_texture(sensor):
    light = sensor.touch("F01", TouchPose(depth_mm=0.1)).image
    deep = sensor.touch("F01", TouchPose(depth_mm=0.7)).image
    assert _texture(deep).std() > 1.3 * _texture(light).std()


def test_distinct_fabrics_differ(sensor):
    pose = TouchPose(yaw_deg=10.0, depth_mm=0.6)
    images = {f: sensor.touch(f, pose).image.astype(float) for f in ("F01", "F03", "F14", "F18")}
    for a in images:
        for b in images:
            if a < b:
                assert np.abs(images[a] - images[b]).mean() > 2.0, (a, b)
    # canvas (coarse plain weave) has more relief than sateen (fine, flat floats)
    assert _texture(images["F14"].astype(np.uint8)).std() > \
        _texture(images["F18"].astype(np.uint8)).std()


def test_cache_hit_returns_the_same_image(sensor, tmp_path):
    pose = TouchPose(yaw_deg=5.0, depth_mm=0.4)
    first = sensor.touch("F02", pose)
    second = sensor.touch("F02", pose)
    assert not first.metadata["cached"] and second.metadata["cached"]
    np.testing.assert_array_equal(first.image, second.image)
    assert len(list((tmp_path / "cache").rglob("*.npy"))) == 1
    assert (sensor.hits, sensor.misses) == (1, 1)


def test_cache_is_invalidated_when_a_fabric_changes(tmp_path):
    text = default_catalogue_path().read_text(encoding="utf-8")
    edited = tmp_path / "edited.yaml"
    renamed = tmp_path / "renamed.yaml"
    # F22 (chambray): change the weft thread count, or only its name
    old = "  - id: F22\n    name: chambray\n    weave: plain\n    ends_per_cm: 32\n" \
          "    picks_per_cm: 28\n"
    assert old in text
    edited.write_text(text.replace(old, old.replace("picks_per_cm: 28", "picks_per_cm: 22")),
                      encoding="utf-8")
    renamed.write_text(text.replace(old, old.replace("name: chambray", "name: shirt")),
                       encoding="utf-8")
    cache = tmp_path / "cache"
    pose = TouchPose(yaw_deg=15.0, depth_mm=0.6)
    original = SyntheticSensor(cache_dir=cache).touch("F22", pose)
    changed = SyntheticSensor(edited, cache_dir=cache).touch("F22", pose)
    same = SyntheticSensor(renamed, cache_dir=cache).touch("F22", pose)
    untouched = SyntheticSensor(edited, cache_dir=cache).touch("F01", pose)
    assert not changed.metadata["cached"]
    assert changed.metadata["fabric_hash"] != original.metadata["fabric_hash"]
    assert np.abs(changed.image.astype(float) - original.image).mean() > 1.0
    assert same.metadata["cached"]  # a new name is not a new fabric
    assert not untouched.metadata["cached"]  # F01 was never rendered at this pose
    again = SyntheticSensor(cache_dir=cache).touch("F01", pose)
    assert again.metadata["cached"]  # ...and editing F22 did not invalidate F01


def test_render_settings_are_part_of_the_key(tmp_path):
    text = default_catalogue_path().read_text(encoding="utf-8")
    noisy = tmp_path / "noisy.yaml"
    noisy.write_text(text.replace("noise_sd: 1.5", "noise_sd: 6.0"), encoding="utf-8")
    pose = TouchPose(depth_mm=0.5)
    a = SyntheticSensor(cache_dir=tmp_path / "c").touch("F11", pose)
    b = SyntheticSensor(noisy, cache_dir=tmp_path / "c").touch("F11", pose)
    assert not b.metadata["cached"]
    diff = b.image.astype(float) - a.image
    assert 3.0 < diff.std() < 9.0  # sqrt(6^2 - 1.5^2) ~ 5.8 grey levels of extra noise


def test_synthetic_sensor_passes_the_conformance_check(sensor):
    check_sensor(sensor, ["F01", "F18"], touches=1)


def test_unknown_fabric_and_offset_off_the_sample(sensor):
    with pytest.raises(SensorError, match=r"fabric 'F99' is not in the catalogue"):
        sensor.touch("F99", TouchPose())
    with pytest.raises(SensorError, match="off the"):
        sensor.touch("F01", TouchPose(x_mm=MAX_OFFSET_MM + 0.5))


def test_catalogue_object_is_accepted(tmp_path):
    cat = load_catalogue()
    sensor = SyntheticSensor(cat, use_cache=False)
    assert sensor.fabrics == tuple(cat)


def test_a_damaged_cache_entry_is_rendered_again(sensor):
    pose = TouchPose(yaw_deg=-30.0, depth_mm=0.45)
    first = sensor.touch("F07", pose)
    path = sensor.cache.path(sensor.key("F07", pose))
    path.write_bytes(b"\x93NUMPY garbage")  # what a disk fault might leave
    again = sensor.touch("F07", pose)
    assert not again.metadata["cached"]
    np.testing.assert_array_equal(again.image, first.image)
    assert sensor.touch("F07", pose).metadata["cached"]


@pytest.mark.slow
def test_batched_touches_equal_single_touches(tmp_path):
    rng = np.random.default_rng(21)
    requests = [(f, sample_pose(rng)) for f in ("F01", "F12", "F16") for _ in range(4)]
    batched = SyntheticSensor(use_cache=False).touch_many(requests)  # 12 = one full batch + 4
    single = SyntheticSensor(use_cache=False)
    for (fabric, pose), reading in zip(requests, batched, strict=True):
        np.testing.assert_array_equal(reading.image, single.touch(fabric, pose).image)
        assert reading.metadata["fabric"] == fabric
    # a batch mixing cache hits and misses keeps the order
    sensor = SyntheticSensor(cache_dir=tmp_path / "c")
    sensor.touch(*requests[5])
    mixed = sensor.touch_many(requests[4:8])
    assert [r.metadata["cached"] for r in mixed] == [False, True, False, False]
    np.testing.assert_array_equal(mixed[1].image, batched[5].image)


def _eight_touches() -> list[tuple[str, TouchPose]]:
    rng = np.random.default_rng(3)
    return [(f"F0{i}", sample_pose(rng)) for i in range(1, 9)]


@pytest.fixture(scope="module")
def eight_in_a_batch() -> list[np.ndarray]:
    return [r.image for r in SyntheticSensor(use_cache=False).touch_many(_eight_touches())]


def test_a_touch_is_the_same_image_alone_and_inside_a_batch(eight_in_a_batch):
    # issue 27: F06 at the 6th of these poses came out of taxim's vmap batch of 8 with
    # ~33,000 of its 230,400 grey levels off (by up to 13) from the same touch alone
    alone = SyntheticSensor(use_cache=False)
    for (fabric, pose), image in zip(_eight_touches(), eight_in_a_batch, strict=True):
        assert alone.touch(fabric, pose).image.tobytes() == image.tobytes(), fabric


_ONE_CPU = """
import os, sys
os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})  # before jax: XLA sees one CPU
import numpy as np
from robot.sensors.interface import sample_pose
from robot.sensors.synthetic import SyntheticSensor
rng = np.random.default_rng(3)  # _eight_touches()
requests = [(f"F0{i}", sample_pose(rng)) for i in range(1, 9)]
images = [r.image for r in SyntheticSensor(use_cache=False).touch_many(requests)]
np.save(sys.argv[1], np.stack(images))
"""


@pytest.mark.skipif(len(getattr(os, "sched_getaffinity", lambda _: ())(0)) < 2,
                    reason="needs two CPUs to compare with a process on one")
@pytest.mark.slow
def test_a_process_on_one_cpu_renders_the_same_images(eight_in_a_batch, tmp_path):
    # issue 27: with XLA's threads following the CPUs (a Ray worker, a pinned job), the
    # batch above gave F06 another image on one CPU than on two
    # and XLA's compiled programs, kept on disk between processes (an empty folder: the
    # first process compiles and writes them, the second loads them), give the same bits
    root = Path(__file__).resolve().parents[2]
    env = dict(os.environ, TART_XLA_CACHE_DIR=str(tmp_path / "xla"), PYTHONPATH=os.pathsep.join(
        p for p in (str(root), os.environ.get("PYTHONPATH")) if p))
    for run in ("compiled", "loaded"):
        subprocess.run([sys.executable, "-c", _ONE_CPU, str(tmp_path / f"{run}.npy")],
                       check=True, env=env, cwd=root, timeout=600)
        assert any((tmp_path / "xla").iterdir())
        one_cpu = np.load(tmp_path / f"{run}.npy")
        for (fabric, _), a, b in zip(_eight_touches(), one_cpu, eight_in_a_batch, strict=True):
            assert a.tobytes() == b.tobytes(), (run, fabric)


def test_the_cache_key_names_the_renderer_and_the_libraries_that_render(monkeypatch):
    from importlib.metadata import version

    from robot.sensors import synthetic

    assert synthetic.render_software() == {n: version(n) for n in ("jax", "jaxlib", "taxim")}
    sensor, pose = SyntheticSensor(use_cache=False), TouchPose(depth_mm=0.4)
    key, touch = sensor.key("F01", pose), sensor.touch_id("F01", pose)
    # the noise seed's hash is renderer 2's cache key (by hand): renderer 3 kept the noise
    assert touch == touch_key(renderer="tart-synthetic-2", fabric=load_catalogue()["F01"]
                              .param_hash, render=load_catalogue().render.model_dump(),
                              pose=[0.0, 0.0, 0.0, 0.4])
    installed = synthetic._SOFTWARE
    monkeypatch.setattr(synthetic, "_SOFTWARE", dict(installed, jaxlib="0.0.1"))
    assert sensor.key("F01", pose) != key  # another jaxlib: never served this cache's images
    assert sensor.touch_id("F01", pose) == touch  # ...but the same touch (the same noise seed)
    monkeypatch.setattr(synthetic, "_SOFTWARE", installed)
    assert sensor.key("F01", pose) == key
    monkeypatch.setattr(synthetic, "RENDERER_VERSION", "tart-synthetic-test")
    assert sensor.key("F01", pose) != key and sensor.touch_id("F01", pose) == touch


def test_the_no_contact_frame_is_cached_and_a_warm_process_builds_no_renderer(tmp_path):
    # the frame a background-subtracted trunk needs: rendered once, then read from the
    # touch cache, so a worker whose touches are all cached never sets up taxim (~7 s)
    from robot.sensors.synthetic import no_contact_image

    cache = tmp_path / "cache"
    first = SyntheticSensor(cache_dir=cache).no_contact_frame()
    assert first.tobytes() == no_contact_image(load_catalogue().render).tobytes()
    root = Path(__file__).resolve().parents[2]
    probe = ("import sys\nfrom robot.sensors import synthetic\n"
             "frame = synthetic.SyntheticSensor(cache_dir=sys.argv[1]).no_contact_frame()\n"
             "print(synthetic._TAXIM is None, frame.sum())")
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        p for p in (str(root), os.environ.get("PYTHONPATH")) if p))
    out = subprocess.run([sys.executable, "-c", probe, str(cache)], check=True, env=env,
                         cwd=root, capture_output=True, text=True, timeout=300).stdout.split()
    assert out == ["True", str(int(first.sum()))]
