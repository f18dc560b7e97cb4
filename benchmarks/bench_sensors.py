"""Speed of the tactile data sources: synthetic render (cold, fresh, cached) and replay.

Run from the repository root::

    PYTHONPATH=$PWD python benchmarks/bench_sensors.py [--touches 30]

Prints, for each path, the median and 90th-percentile milliseconds per touch
and the images per second (1 / mean). Targets (issue 4): a cached touch under
5 ms, a fresh render under 0.5 s.

- *cold*: the first touch in a fresh process (taxim loads its calibration and
  JAX compiles the renderer) — paid once per process, and only on a cache miss;
- *first touch of a fabric*: builds that fabric's 40 mm height map (memoised);
- *fresh*: a new pose of a fabric already seen (what a simulated trial pays);
- *touch_many*: fresh touches asked for 8 at a time (rendered one by one since
  issue 27: a touch is one image whether it comes alone or in a batch);
- *before/after issue 27*: in one process, alternating, taxim's own jitted
  renderer on XLA's default threads (one touch, and a ``vmap`` batch of 8: what
  the sensor did before) against the fixed one-touch single-threaded program it
  uses now (:func:`robot.sensors.synthetic._program`), per image;
- *cached*: the same poses again from the on-disk cache, by a new sensor;
- *replay*: a recorded data set of PNG files (written here from synthetic touches).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from PIL import Image

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from robot.sensors.interface import TouchPose, sample_pose
from robot.sensors.replay import ReplaySensor
from robot.sensors.synthetic import SyntheticSensor


def _row(label: str, seconds: list[float]) -> str:
    ms = sorted(1000.0 * s for s in seconds)
    p90 = ms[min(len(ms) - 1, round(0.9 * (len(ms) - 1)))]
    rate = 1000.0 / statistics.fmean(ms)
    return f"{label:<34} {len(ms):>4} {statistics.median(ms):>10.2f} {p90:>10.2f} {rate:>10.1f}"


def _before_after(sensor: SyntheticSensor, requests: list, rounds: int) -> list[str]:
    """Per-image render time of the renderer before issue 27 and now, interleaved."""
    from robot.sensors import synthetic

    heights = np.stack([synthetic._pressed_height(sensor.catalogue[f], p) for f, p in requests])
    taxim = synthetic._taxim()
    taxim.render(heights, with_shadow=False)  # compile both of the old programs
    taxim.render(heights[0], with_shadow=False)
    times: dict[str, list[float]] = {"old, alone": [], "old, vmap batch of 8": [], "now": []}
    for _ in range(rounds):
        t0 = time.perf_counter()
        for h in heights:
            np.asarray(taxim.render(h, with_shadow=False))
        times["old, alone"].append((time.perf_counter() - t0) / len(heights))
        t0 = time.perf_counter()
        np.asarray(taxim.render(heights, with_shadow=False))
        times["old, vmap batch of 8"].append((time.perf_counter() - t0) / len(heights))
        t0 = time.perf_counter()
        for h in heights:
            synthetic._render_float(h, False)
        times["now"].append((time.perf_counter() - t0) / len(heights))
    return [_row(f"render only: {label}", values) for label, values in times.items()]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--touches", type=int, default=30, help="touches per measurement")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    n = args.touches
    rng = np.random.default_rng(args.seed)
    fabrics = ["F01", "F11", "F14", "F18", "F20"]
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        cache = Path(tmp) / "cache"
        sensor = SyntheticSensor(cache_dir=cache)

        t0 = time.perf_counter()
        sensor.touch(fabrics[0], TouchPose())
        rows.append(_row("cold (taxim init + JIT, 1st touch)", [time.perf_counter() - t0]))

        firsts = []
        for fabric in fabrics[1:]:
            t0 = time.perf_counter()
            sensor.touch(fabric, TouchPose())
            firsts.append(time.perf_counter() - t0)
        rows.append(_row("first touch of a fabric", firsts))

        poses = [(fabrics[i % len(fabrics)], sample_pose(rng)) for i in range(n)]
        fresh, images = [], []
        for fabric, pose in poses:
            t0 = time.perf_counter()
            reading = sensor.touch(fabric, pose)
            fresh.append(time.perf_counter() - t0)
            images.append((fabric, reading.image))
        rows.append(_row("fresh render (+ cache write)", fresh))

        uncached = SyntheticSensor(use_cache=False)
        plain = []
        for fabric, pose in poses[: max(5, n // 3)]:
            t0 = time.perf_counter()
            uncached.touch(fabric, pose)
            plain.append(time.perf_counter() - t0)
        rows.append(_row("fresh render (no cache)", plain))

        batched_sensor = SyntheticSensor(use_cache=False)
        batch = poses[: 2 * 8]
        t0 = time.perf_counter()
        batched_sensor.touch_many(batch[:8])  # compiles the batched renderer once
        compile_s = time.perf_counter() - t0
        t0 = time.perf_counter()
        batched_sensor.touch_many(batch[8:])
        per_image = (time.perf_counter() - t0) / len(batch[8:])
        rows.append(_row("fresh, touch_many (8)", [per_image]))
        rows.append(_row("  first 8 (per image)", [compile_s / 8]))
        rows += _before_after(sensor, poses[:8], rounds=max(2, n // 8))

        again = SyntheticSensor(cache_dir=cache)
        cached = []
        for fabric, pose in poses:
            t0 = time.perf_counter()
            reading = again.touch(fabric, pose)
            cached.append(time.perf_counter() - t0)
            assert reading.metadata["cached"]
        rows.append(_row("cached (disk)", cached))

        root = Path(tmp) / "dataset"
        for k, (fabric, image) in enumerate(images):
            (root / fabric).mkdir(parents=True, exist_ok=True)
            Image.fromarray(image).save(root / fabric / f"{k:04d}.png")
        replay = ReplaySensor(root)
        replay.reset(seed=args.seed)
        counts: dict[str, int] = {}
        replayed = []
        for fabric, _image in images:
            counts[fabric] = counts.get(fabric, 0) + 1
            t0 = time.perf_counter()
            replay.touch(fabric, TouchPose())
            replayed.append(time.perf_counter() - t0)
        rows.append(_row("replay (PNG data set)", replayed))

    print(f"{'path':<34} {'n':>4} {'median ms':>10} {'p90 ms':>10} {'images/s':>10}")
    print("\n".join(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
