"""Accuracy against budget for every strategy on the synthetic benchmark (and YOTO calibration).

Run:  PYTHONPATH=. python benchmarks/bench_accuracy.py [--trials 32] [--max-budget 25]

Every strategy runs each trial once to the largest budget; accuracy at a
smaller budget is read from the same trajectory (a budget-b run is exactly
the first b - 5 rounds, see robot.runs.trial). All strategies meet the same trials
with the same seeds, so round 0 (YOTO, 5 touches) is shared. Prints accuracy
with its binomial standard error per budget and strategy, and the paired
difference of each strategy against Random.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from robot.core.seeds import trial_seeds
from robot.model.learner import LearnerSettings
from robot.runs.plan import random_layouts
from robot.runs.trial import run_trial
from robot.sensors.interface import make_sensor
from robot.strategies import make_strategy

HARD8 = ["F01", "F02", "F03", "F04", "F05", "F06", "F08", "F09"]


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--trials", type=int, default=32)
    parser.add_argument("--budgets", default="5,7,9,15,25")
    parser.add_argument("--strategies", default="variance,entropy,random,toptwo")
    parser.add_argument("--fabrics", default=",".join(HARD8))
    parser.add_argument("--catalogue", default=None)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--weights", default="tactile-v1",
                        help="the trunk (default: %(default)s; 'none': the random trunk)")
    args = parser.parse_args()
    settings = LearnerSettings(weights=None if args.weights == "none" else args.weights)
    budgets = [int(b) for b in args.budgets.split(",")]
    strategies = args.strategies.split(",")
    sensor = make_sensor("synthetic", catalogue=args.catalogue)
    layouts = random_layouts(args.fabrics.split(","), args.trials, args.seed)
    correct = {s: np.zeros((len(layouts), len(budgets))) for s in strategies}
    start = time.perf_counter()
    for i, layout in enumerate(layouts):
        for s in strategies:
            outcomes = run_trial(layout, strategy=make_strategy(s), budgets=budgets,
                                 settings=settings, sensor=sensor,
                                 seeds=trial_seeds(args.seed, 0, None, layout.trial),
                                 agents=[f"b{b}" for b in budgets])
            correct[s][i] = [o.trial.correct for o in outcomes]
        print(f"trial {i + 1}/{len(layouts)} ({time.perf_counter() - start:.0f} s)", flush=True)
    n = len(layouts)
    print(f"\n{n} trials on {args.fabrics}, trunk {args.weights}; accuracy (SE) by budget")
    print("| strategy | " + " | ".join(str(b) for b in budgets) + " |")
    print("| --- |" + " --- |" * len(budgets))
    for s in strategies:
        cells = []
        for j in range(len(budgets)):
            a = correct[s][:, j].mean()
            cells.append(f"{a:.3f} ({np.sqrt(a * (1 - a) / n):.3f})")
        print(f"| {s} | " + " | ".join(cells) + " |")
    if "random" in correct:
        print("\npaired difference vs random (mean, SE over trials)")
        for s in strategies:
            if s == "random":
                continue
            d = correct[s] - correct["random"]
            cells = [f"{d[:, j].mean():+.3f} ({d[:, j].std(ddof=1) / np.sqrt(n):.3f})"
                     for j in range(len(budgets))]
            print(f"| {s} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
