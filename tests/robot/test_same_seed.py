"""Same seed, same records: whoever renders a touch, whatever the cache holds (issue 27).

A two-cell sweep (Random and Variance, 2 random layouts, budget 6: five initial
touches and one round, a tiny model) on the synthetic sensor, run in this
process, on a local process pool and on a local Ray, each from an empty touch
cache (``TART_CACHE_DIR`` set to a fresh folder before any worker starts), must
write the same records, timing columns aside, and fill its cache with the same
images byte for byte. Before the fix a touch rendered in another process (or
inside a ``touch_many`` batch) could differ in a few hundred pixels, which moved
a probability in its fourth digit and so a Variance choice. ``tart demo`` (robot
trials in worker processes) and ``tart robot pretrain`` (a cold against a warm
cache) are held to the same promise.
"""

from __future__ import annotations

import contextlib
import os
import uuid
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("taxim")
pytest.importorskip("jax")

from robot.execution.sweep import run_sweep
from tests.robot.sweep_helpers import (
    TAG,
    TINY_MODEL,
    end_tagged,
    record_files,
    write_sweep,
)

pytestmark = [pytest.mark.sim, pytest.mark.slow]
ROOT = str(Path(__file__).resolve().parents[2])

CELLS = """cells:
  - {name: Random, label: random, set: {strategies: [random]}}
  - {name: Variance, label: variance, set: {strategies: [variance]}}
"""


@contextlib.contextmanager
def environment(**values: str) -> Iterator[None]:
    """Set environment variables for the block (inherited by processes started in it)."""
    saved = {k: os.environ.get(k) for k in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def cache_images(root: Path) -> dict[str, bytes]:
    """Every cached image's bytes by key."""
    return {p.stem: p.read_bytes() for p in sorted(root.rglob("*.npy"))}


@pytest.fixture(scope="module")
def sweep_file(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("same-seed")
    (folder / "base.yaml").write_text(
        "kind: robot-run\nname: same-seed\nlabel: same\nseed: 4\n"
        "layouts: {random: {trials: 2}}\nstrategies: [random]\nbudgets: [6]\n"
        f"sensor: {{kind: synthetic}}\n{TINY_MODEL}\n")
    return write_sweep(folder, CELLS)


@pytest.fixture(scope="module")
def in_process(sweep_file, tmp_path_factory) -> tuple[dict, dict]:
    """The sweep run in this process (``--workers 1``) from an empty cache: records, images."""
    out = tmp_path_factory.mktemp("in-process")
    with environment(TART_CACHE_DIR=str(out / "cache")):
        run_sweep(sweep_file, out / "records", workers=1, progress=False)
    records = record_files(out / "records")
    # 2 cells x (3 tables x (tsv, json), and the dataset_description.json of the cell's data
    # folder and of its robot derivative); 2 layouts x 5 initial touches shared by the
    # cells (paired), plus one round each: 10 to 14 distinct touches
    assert len(records) == 2 * (3 * 2 + 2)
    images = cache_images(out / "cache")
    assert 10 <= len(images) <= 14
    return records, images


def test_a_sweep_on_a_local_pool_from_an_empty_cache_writes_the_same_records(
        sweep_file, in_process, tmp_path, monkeypatch):
    from robot.execution import ray_cluster
    from robot.execution.pool import LocalPoolExecutor

    records, images = in_process
    # the sweep's trials in two local worker processes (`tart robot run --workers 2`'s
    # executor), put where the sweep would put Ray's
    monkeypatch.setattr(ray_cluster, "import_ray", lambda: None)
    monkeypatch.setattr(ray_cluster, "RayExecutor",
                        lambda cells, **_: LocalPoolExecutor(cells, workers=2))
    with environment(TART_CACHE_DIR=str(tmp_path / "cache")):
        result = run_sweep(sweep_file, tmp_path / "out", workers=2, progress=False)
    assert [s.trials_run for s in result.summaries] == [2, 2]
    assert cache_images(tmp_path / "cache") == images  # rendered in the pool's workers
    assert record_files(tmp_path / "out") == records


@pytest.mark.ray
def test_a_sweep_on_local_ray_from_an_empty_cache_writes_the_same_records(
        sweep_file, in_process, tmp_path):
    ray = pytest.importorskip("ray", reason='Ray is not installed (pip install -e ".[sweep]")')
    records, images = in_process
    tag = uuid.uuid4().hex
    path = os.pathsep.join(p for p in (ROOT, os.environ.get("PYTHONPATH")) if p)
    with environment(TART_CACHE_DIR=str(tmp_path / "cache"), PYTHONPATH=path, **{TAG: tag}):
        ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False,
                 configure_logging=False)
        try:
            result = run_sweep(sweep_file, tmp_path / "out", workers=2, progress=False)
        finally:
            ray.shutdown()
            end_tagged(tag)
    assert os.getpid() not in {p.pid for _, p in result.placements}  # Ray's workers rendered
    assert cache_images(tmp_path / "cache") == images
    assert record_files(tmp_path / "out") == records


# ----------------------------------------------------------------------------- tart demo

SIMILARITY_TOUCHES = 3


def _demo(folder: Path, workers: int) -> dict:
    """``tart demo`` at its smallest into ``folder/demo`` (moved aside afterwards, so that
    both runs write the same paths into their provenance), from an empty cache."""
    import shutil

    from tart.cli import main

    with environment(TART_CACHE_DIR=str(folder / f"cache-{workers}")):
        code = main(["demo", "--out", str(folder / "demo"), "--participants", "1",
                     "--trials", "1", "--workers", str(workers), "--no-progress"])
    assert code == 0
    records = record_files(folder / "demo" / "data")
    shutil.move(folder / "demo", folder / f"demo-{workers}")
    return records


def test_tart_demo_in_worker_processes_writes_the_records_of_one_worker(tmp_path, monkeypatch):
    from robot.survey import difficulty
    from tart import pipeline

    # not under test, and the most of the demo's time: the report, and step 2's 12 touches
    # of each fabric (3 make the same similarity table in both runs all the same). Step 2
    # runs in the demo's own process whatever --workers says, so the second run takes the
    # first's result instead of rendering its touches again
    monkeypatch.setattr(pipeline, "_analyze", lambda data, report: None)
    measure, measured = difficulty.measure_difficulty, {}

    def similarity_once(sensor, fabrics, **kw):
        key = (tuple(fabrics), kw.get("seed"))
        if key not in measured:
            measured[key] = measure(sensor, fabrics, **{**kw, "touches": SIMILARITY_TOUCHES})
        return measured[key]

    monkeypatch.setattr(difficulty, "measure_difficulty", similarity_once)
    # the demo's model (the packaged trunk, frozen) with the fewest epochs and samples
    monkeypatch.setattr(pipeline, "_PROTOCOL", pipeline._PROTOCOL + (
        "  rotations: 2\n  reference_copies: 2\n  mc_samples: 3\n  epochs_initial: 1\n"
        "  epochs_per_round: 1\n"))
    alone = _demo(tmp_path, 1)
    # one robot run per strategy (variance, random, yoto), 3 tables each
    assert sum(key.startswith("derivatives/tart-robot/sub-") and key.endswith(".tsv")
               for key in alone) == 3 * 3
    assert _demo(tmp_path, 2) == alone
    # every touch the workers rendered is the first run's image; the first run's cache has
    # step 2's touches besides (3 of each of the demo's 8 fabrics)
    in_workers = cache_images(tmp_path / "cache-2")
    alone_images = cache_images(tmp_path / "cache-1")
    assert in_workers and in_workers.items() <= alone_images.items()
    assert len(alone_images) - len(in_workers) == 8 * SIMILARITY_TOUCHES


# ----------------------------------------------------------------------------- pretrain

PRETRAIN = ["robot", "pretrain", "--fabrics-per-structure", "3", "--touches", "3",
            "--exclude-family", "knit", "--exclude-family", "pile",
            "--exclude-family", "nonwoven", "--exclude-family", "mesh",
            "--steps", "2", "--batch-fabrics", "2", "--seed", "5", "--threads", "1",
            "--no-progress"]


def _weights(path: Path) -> dict[str, np.ndarray]:
    import torch

    state = torch.load(path, weights_only=True)["state_dict"]
    return {k: v.numpy() for k, v in state.items()}


def _same(a: dict[str, np.ndarray], b: dict[str, np.ndarray]) -> bool:
    return a.keys() == b.keys() and all(np.array_equal(a[k], b[k]) for k in a)


def test_pretrain_gives_the_same_weights_from_a_cold_and_from_a_warm_cache(tmp_path):
    from robot.fabrics.catalogue import FAMILIES
    from robot.fabrics.sampler import random_catalogue
    from robot.sensors.interface import sample_pose
    from robot.sensors.synthetic import SyntheticSensor
    from tart.cli import main

    def run(name: str, cache: Path) -> dict[str, np.ndarray]:
        assert main([*PRETRAIN, "--out", str(tmp_path / f"{name}.pt"),
                     "--cache-dir", str(cache)]) == 0
        return _weights(tmp_path / f"{name}.pt")

    cold = run("cold", tmp_path / "cold")  # rendered by touch_many, a fabric at a time
    assert len(cache_images(tmp_path / "cold")) == 3 * 3
    # a warm cache filled the way a trial fills it: the same touches one touch() at a time
    # (the touch set's poses: one generator per fabric, seeded (seed, index, 0x70E7))
    catalogue = random_catalogue(list(FAMILIES["woven"]), 3, 5)
    sensor = SyntheticSensor(catalogue, cache_dir=tmp_path / "warm")
    for i, fabric in enumerate(catalogue):
        rng = np.random.default_rng([5, i, 0x70E7])
        for pose in [sample_pose(rng) for _ in range(3)]:
            sensor.touch(fabric, pose)
    assert cache_images(tmp_path / "warm") == cache_images(tmp_path / "cold")
    assert _same(run("warm", tmp_path / "warm"), cold)
    assert _same(run("again", tmp_path / "cold"), cold)  # and from its own cache
