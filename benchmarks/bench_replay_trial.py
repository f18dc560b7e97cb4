"""A replayed trial at budget 9 and its round 0, as ``tart robot run`` plays them.

Run:  PYTHONPATH=. python benchmarks/bench_replay_trial.py [--trials 12] [--data DIR]

The issue-23 targets: a replayed budget-9 trial ≤ 1 s and round 0 ≤ 0.3 s at the
default model (the packaged ``tactile-v1`` trunk, frozen, MC-dropout head), on the
one torch thread every trial runs on (``robot.execution.driver.TRIAL_THREADS``).
A replay data set of the 8 hard synthetic fabrics (12 touches each, seed 0) is
written once into ``--data`` (default: a temporary folder); then one trial is
played to pay the process's one-time costs (torch's first optimiser, the trunk
file, the replay's no-contact frame), and ``--trials`` more random layouts are
timed: each trial's wall time, and the decision latency (``compute_s``) of round 0
(the initial update and prediction after the five initial touches) and of the
later rounds. The first trial's time is printed apart. To compare two checkouts,
run this script from each, alternately, on the same ``--data``.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

import numpy as np
import torch

HARD8 = ["F01", "F02", "F03", "F04", "F05", "F06", "F08", "F09"]


def replay_set(folder: Path) -> Path:
    """The 8 hard fabrics' replay data set (written once)."""
    from robot.fabrics.catalogue import Catalogue, load_catalogue
    from robot.sensors.replay_export import write_synthetic_dataset

    if not folder.exists():
        full = load_catalogue()
        catalogue = Catalogue([full[f] for f in HARD8], full.render, name="hard8")
        write_synthetic_dataset(catalogue, folder, touches_per_fabric=12, seed=0)
    return folder


def main(argv: list[str] | None = None) -> int:
    from robot.core.seeds import trial_seeds
    from robot.execution.driver import TRIAL_THREADS
    from robot.model.learner import LearnerSettings
    from robot.runs.plan import random_layouts
    from robot.runs.trial import run_trial
    from robot.sensors.interface import make_sensor
    from robot.strategies import make_strategy

    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--trials", type=int, default=12)
    parser.add_argument("--data", type=Path, help="the replay data set's folder (kept)")
    args = parser.parse_args(argv)
    torch.set_num_threads(TRIAL_THREADS)
    with tempfile.TemporaryDirectory() as scratch:
        data = replay_set(args.data or Path(scratch) / "hard8")
        sensor = make_sensor("replay", root=str(data))
        settings = LearnerSettings()
        walls, round0, later = [], [], []
        layouts = random_layouts(HARD8, args.trials + 1, 3)
        for k, layout in enumerate(layouts):
            start = time.perf_counter()
            outcome = run_trial(layout, strategy=make_strategy("variance"), budgets=[9],
                                settings=settings, sensor=sensor,
                                seeds=trial_seeds(0, 0, None, layout.trial),
                                agents=["bench"])[0]
            wall = time.perf_counter() - start
            if k == 0:
                first = wall
                continue
            walls.append(wall)
            round0.append(outcome.rounds[0].compute_s)
            later += [r.compute_s for r in outcome.rounds[1:]]
    load = os.getloadavg()[0]
    print(f"replayed Variance trials at budget 9, default model, {TRIAL_THREADS} torch "
          f"thread, {args.trials} timed trials after one warm-up (load average {load:.1f}):")
    print(f"  trial wall time: median {np.median(walls):.2f} s (min {min(walls):.2f}, "
          f"max {max(walls):.2f}); the process's first trial {first:.2f} s")
    print(f"  round 0: median {np.median(round0):.3f} s (min {min(round0):.3f}); "
          f"rounds 1-4: median {np.median(later):.3f} s")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
