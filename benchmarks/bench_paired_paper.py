"""Paired accuracy: the fast default against the paper's algorithm at the default input size.

Run:  PYTHONPATH=. python benchmarks/bench_paired_paper.py [--trials 200] [--strategy variance]
          [--out benchmarks/results/paired-paper-variance-seed0.tsv] [--workers 2]

With ``--out`` every finished trial's outcomes are appended (and fsynced) to a
TSV, and a rerun with the same arguments skips the trials already there, so the
slow side can run in the background and be stopped and resumed at will.
``--workers N`` runs N trials at once in separate processes, each on one torch
thread (as every robot trial runs, see :data:`robot.execution.driver.TRIAL_THREADS`); only
the main process writes the file, and a trial's outcomes do not depend on
which worker ran it or in what order trials finish.

Both sides meet the same random layouts with the same trial seeds (so the same
touches and poses); the only difference is the training regime: the default
trains the head on a batch-norm-calibrated frozen trunk (``train_layers=head``),
the paper's algorithm trains all layers (``train_layers=all``, batch-norm
statistics recalibrated before each prediction) with the same epochs,
rotations and reference copies. Prints accuracy per budget, the paired
difference (default - paper) with its standard error over trials, and each
side's decision latency per round (``compute_s``: round 0 and the mean of the
later rounds). Every trial is an independent layout and seed.
"""

from __future__ import annotations

import argparse
import csv
import multiprocessing
from concurrent.futures import ProcessPoolExecutor, as_completed
from pathlib import Path

import numpy as np
import torch

from benchmarks._trials import play
from benchmarks._tsv import append_rows
from robot.execution.driver import TRIAL_THREADS
from robot.model.learner import LearnerSettings
from robot.runs.plan import random_layouts
from robot.runs.trial import Layout
from robot.sensors.interface import make_sensor

HARD8 = ["F01", "F02", "F03", "F04", "F05", "F06", "F08", "F09"]


SIDES = ("default", "paper")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--trials", type=int, default=24)
    parser.add_argument("--budgets", default="5,9")
    parser.add_argument("--strategy", default="variance")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--workers", type=int, default=1, help="trials run at once")
    parser.add_argument("--out", type=Path, help="append per-trial outcomes here; resume from it")
    parser.add_argument("--weights", default=None,
                        help="the default side's trunk (default: the random trunk the saved "
                             "results were measured with; e.g. tactile-v1)")
    args = parser.parse_args()
    budgets = [int(b) for b in args.budgets.split(",")]
    layouts = random_layouts(HARD8, args.trials, args.seed)
    done = read_done(args.out, args.strategy, args.seed, budgets) if args.out else {}
    results = {i: done[i] for i in range(len(layouts)) if i in done}
    todo = [i for i in range(len(layouts)) if i not in results]
    input_size = LearnerSettings().input_size

    def record(i: int, result: dict) -> None:
        results[i] = result
        if args.out:
            rows = [{"strategy": args.strategy, "seed": args.seed, "trial": i,
                     "side": name, "budget": b, "correct": int(c),
                     "seconds": round(side["seconds"], 3),
                     "round0_s": round(side["round0_s"], 3),
                     "round_s": round(side["round_s"], 3)}
                    for name, side in result.items()
                    for b, c in zip(budgets, side["correct"], strict=True)]
            append_rows(args.out, FIELDS, rows)
        print(f"trial {i + 1}/{len(layouts)} ({len(results)} done): "
              + ", ".join(f"{n} {result[n]['seconds']:.0f} s" for n in SIDES), flush=True)
        report(results, budgets, args.strategy, input_size)

    if args.workers <= 1:
        for i in todo:
            record(i, paired_trial(layouts[i], args.strategy, budgets, args.seed, args.weights))
    else:
        context = multiprocessing.get_context("spawn")
        with ProcessPoolExecutor(args.workers, mp_context=context) as pool:
            futures = {pool.submit(paired_trial, layouts[i], args.strategy, budgets,
                                   args.seed, args.weights): i for i in todo}
            for future in as_completed(futures):
                record(futures[future], future.result())
    if not todo and results:
        report(results, budgets, args.strategy, input_size)


def paired_trial(layout: Layout, strategy: str, budgets: list[int], seed: int,
                 weights: str | None = None) -> dict:
    """Both sides of one paired trial: ``{side: {correct, seconds, round0_s, round_s}}``.

    ``weights``: the default side's trunk (``None``: the random trunk, as the results in
    ``benchmarks/results/paired-paper-*.tsv`` were measured; ``tactile-v1``: today's default).
    """
    torch.set_num_threads(TRIAL_THREADS)
    sensor = make_sensor("synthetic")
    fast = LearnerSettings(weights=weights)
    paper = LearnerSettings(train_layers="all")  # every layer from its random initialisation
    result = {}
    for name, settings in zip(SIDES, (fast, paper), strict=True):
        side = play(layout, strategy, budgets, settings, sensor, seed)
        later = side.pop("later_s")
        result[name] = dict(side, round_s=float(np.mean(later)) if later else 0.0)
    return result


FIELDS = ["strategy", "seed", "trial", "side", "budget", "correct", "seconds", "round0_s",
          "round_s"]


def read_done(path: Path, strategy: str, seed: int, budgets: list[int]) -> dict:
    """Trials of this strategy and seed with both sides complete: {trial: {side: ...}}."""
    if not path.exists():
        return {}
    found: dict = {}
    with open(path, newline="", encoding="utf-8") as handle:
        for row in csv.DictReader(handle, delimiter="\t"):
            if row["strategy"] != strategy or int(row["seed"]) != seed:
                continue
            side = found.setdefault(int(row["trial"]), {}).setdefault(row["side"], {})
            side[int(row["budget"])] = (int(row["correct"]), float(row["seconds"]),
                                        float(row["round0_s"]), float(row["round_s"]))
    done = {}
    for trial, sides in found.items():
        if all(set(sides.get(n, {})) >= set(budgets) for n in SIDES):
            done[trial] = {n: {"correct": [sides[n][b][0] for b in budgets],
                               "seconds": sides[n][budgets[0]][1],
                               "round0_s": sides[n][budgets[0]][2],
                               "round_s": sides[n][budgets[0]][3]}
                           for n in SIDES}
    return done


def report(results: dict, budgets: list[int], strategy: str,
           input_size: tuple[int, int]) -> None:
    """Print the paired table over the finished trials (printed after every trial, so a
    run stopped early still reports what it measured)."""
    trials = sorted(results)
    n = len(trials)
    correct = {name: np.array([results[i][name]["correct"] for i in trials], dtype=float)
               for name in SIDES}
    print(f"{n} paired trials, strategy {strategy}, input {input_size}")
    print("| budget | default (SE) | paper, all layers (SE) | default - paper (SE) |")
    print("| --- | --- | --- | --- |")
    for j, b in enumerate(budgets):
        d, p = correct["default"][:, j], correct["paper"][:, j]
        diff = d - p
        se = diff.std(ddof=1) / np.sqrt(n) if n > 1 else float("nan")
        sd, sp = (x.std(ddof=1) / np.sqrt(n) if n > 1 else float("nan") for x in (d, p))
        print(f"| {b} | {d.mean():.3f} ({sd:.3f}) | {p.mean():.3f} ({sp:.3f}) | "
              f"{diff.mean():+.3f} ({se:.3f}) |")
    for name in SIDES:
        seconds = np.array([results[i][name]["seconds"] for i in trials])
        r0 = np.array([results[i][name]["round0_s"] for i in trials])
        rr = np.array([results[i][name]["round_s"] for i in trials])
        print(f"{name}: {seconds.mean():.1f} s per trial; decision latency round 0 median "
              f"{np.median(r0):.2f} s, later rounds median {np.median(rr):.2f} s "
              f"(max {rr.max():.2f} s)", flush=True)


if __name__ == "__main__":
    main()
