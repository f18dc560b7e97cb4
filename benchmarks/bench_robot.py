"""Robot round latency, trial wall time and peak memory: default vs the paper's configuration.

Run:  PYTHONPATH=. python benchmarks/bench_robot.py [--trials 3] [--strategy variance]
          [--paper-steps 3] [--configurations default,plda] [--out LATENCY.tsv]

Head-mode configurations (the protocol default, whose trunk is the packaged
``tactile-v1``; the ``plda`` learner on the same trunk, whose round is one touch's trunk
features and the posterior draws, ``plda-adaptive``, which also weighs its spread scales
by the trial's sub-trials, and ``plda-tempered``, which fits its spreads on a grid and
weighs its learning rates by them; the random trunk it replaced; the filter bank): full trials to
budget 25 (20 rounds) on the synthetic hard fabrics (touches cached after the
first run), timing every round's decision (``compute_s``: acquisition, update,
MC prediction), all in one run so their ratios are comparable. Paper configuration (Inception-S,
all layers trained, 240x320, 10 rotations, 10 epochs per round): too slow to
run whole, so one round's cost is *measured over a few training steps* at the
training-set sizes of rounds 0, 10 and 20 and extrapolated to 10 epochs
(labelled "extrapolated"; ``--paper-steps 0`` skips it). ``--strategy`` times another
strategy (``name`` or ``name:key=value``, e.g. ``eig:reference=choose``, whose reference
touches add 10 reference copies each to every later prediction).
"""

from __future__ import annotations

import argparse
import os
import resource
import time
from pathlib import Path

import numpy as np
import torch

from benchmarks._trials import strategy_spec
from benchmarks._tsv import append_rows
from robot.core.seeds import trial_seeds
from robot.model.learner import Learner, LearnerSettings
from robot.runs.plan import random_layouts
from robot.runs.trial import run_trial
from robot.sensors.interface import make_sensor
from robot.strategies import make_strategy

HARD8 = ["F01", "F02", "F03", "F04", "F05", "F06", "F08", "F09"]
PAPER = LearnerSettings(train_layers="all", input_size=(240, 320))


def peak_mib() -> float:
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024


CONFIGURATIONS = {
    "default": LearnerSettings(),
    "plda": LearnerSettings(name="plda"),
    "plda-adaptive": LearnerSettings(name="plda-adaptive"),
    "plda-tempered": LearnerSettings(name="plda-tempered"),
    "random trunk": LearnerSettings(weights=None),
    "filterbank": LearnerSettings(name="filterbank", weights=None),
}
"""The head-mode configurations timed round by round (the protocol default first)."""


LATENCY_FIELDS = ["configuration", "model", "strategy", "round", "trials", "median_s", "max_s",
                  "threads", "load_1min"]


def cold_features() -> None:
    """Forget the trunk features plda's learners keep per process (:mod:`robot.model.plda`),
    so that a configuration timed after another embeds its touches itself, as the first did."""
    from robot.model import plda

    plda._FEATURES.clear()


def default_rounds(trials: int, name: str = "default",
                   strategy: str = "variance", out: Path | None = None) -> dict[int, float]:
    """Median decision latency (``compute_s``) at rounds 0, 10, 15 and 20 of full trials
    (appended to ``out``, with the torch threads and the load average, when given)."""
    sensor = make_sensor("synthetic")
    settings = CONFIGURATIONS[name]
    cold_features()
    rows: dict[int, list[float]] = {0: [], 10: [], 15: [], 20: []}
    reference_touches = []
    walls = []
    for layout in random_layouts(HARD8, trials, 3):
        start = time.perf_counter()
        outcome = run_trial(layout, strategy=make_strategy(strategy_spec(strategy)),
                            budgets=[25],
                            settings=settings, sensor=sensor,
                            seeds=trial_seeds(0, 0, None, layout.trial), agents=["bench"])[0]
        walls.append(time.perf_counter() - start)
        reference_touches.append(sum(t.object == 0 for t in outcome.touches))
        for r in rows:
            rows[r].append(outcome.rounds[r].compute_s)
    weights = settings.weights or "random"
    print(f"{name} ({settings.name}, trunk {weights}; {trials} trials of 25 touches, "
          f"{strategy}, measured; reference touches per trial: {reference_touches}):")
    print("| round | median latency (s) | max (s) |")
    print("| --- | --- | --- |")
    for r, values in rows.items():
        print(f"| {r} | {np.median(values):.3f} | {max(values):.3f} |")
    print(f"trial wall time (25 touches, cached renders): median {np.median(walls):.1f} s; "
          f"peak RSS so far {peak_mib():.0f} MiB", flush=True)
    if out is not None:
        load = round(os.getloadavg()[0], 2)
        append_rows(out, LATENCY_FIELDS, [
            {"configuration": name, "model": settings.name, "strategy": strategy, "round": r,
             "trials": trials, "median_s": round(float(np.median(v)), 4),
             "max_s": round(float(max(v)), 4), "threads": torch.get_num_threads(),
             "load_1min": load} for r, v in rows.items()])
    return {r: float(np.median(v)) for r, v in rows.items()}


def round_cpu(name: str, touches: int = 25, threads: int = 1) -> list[float]:
    """CPU seconds (``time.process_time``, ``threads`` torch threads) of each round's learner
    work after the five initial touches: observe one new touch, update, predict — the part
    of a round's latency that the machine's load does not change (a wall time on an idle core
    is about this; on a shared machine the wall time is this over the process's share).
    Random 240 x 320 images stand in for touches (the cost does not depend on them)."""
    from robot.model.learner import make_learner

    previous = torch.get_num_threads()
    torch.set_num_threads(threads)
    rng = np.random.default_rng(0)
    image = lambda: rng.integers(0, 255, (240, 320, 3), dtype=np.uint8)  # noqa: E731
    settings = CONFIGURATIONS[name]
    cold_features()
    learner = make_learner(settings, 0, background=lambda: image())
    for platform in range(5):
        learner.observe(platform, image())
    learner.update(settings.epochs_initial)
    learner.predict()
    out = []
    for touch in range(touches - 5):
        start = time.process_time()
        learner.observe(1 + touch % 4, image())
        learner.update(settings.epochs_per_round)
        learner.predict()
        out.append(time.process_time() - start)
    torch.set_num_threads(previous)
    return out


def training_cost(settings: LearnerSettings, steps: int) -> tuple[float, float]:
    """Seconds per training image-pass and per MC-dropout prediction of a learner with
    ``settings`` after the five initial touches, measured over ``steps`` training steps
    (after one warm-up step: allocations, kernels)."""
    rng = np.random.default_rng(0)
    learner = Learner(settings, seed=0)
    for platform in range(5):
        learner.observe(platform, rng.integers(0, 255, (240, 320, 3), dtype=np.uint8))
    inputs = torch.cat(learner.train_x)
    labels = torch.cat([torch.full((len(x),), y) for x, y in
                        zip(learner.train_x, learner.train_y, strict=True)])
    net, opt = learner.net, learner.optimizer
    net.train()
    batch = settings.batch_size
    for step in range(steps + 1):
        if step == 1:
            start = time.perf_counter()
        idx = torch.randint(0, len(labels), (batch,))
        loss = torch.nn.functional.cross_entropy(net(inputs[idx]), labels[idx])
        opt.zero_grad()
        loss.backward()
        opt.step()
    per_image = (time.perf_counter() - start) / (steps * batch)
    start = time.perf_counter()
    learner.predict()
    return per_image, time.perf_counter() - start


def paper_rounds(steps: int) -> dict[int, float]:
    per_image, predict_s = training_cost(PAPER, steps)
    print(f"paper configuration: {per_image * 1000:.0f} ms per training image-pass "
          f"(measured over {steps} steps of {PAPER.batch_size}), prediction {predict_s:.2f} s; "
          f"peak RSS {peak_mib():.0f} MiB")
    out = {}
    print("| round | training copies | round latency (s, extrapolated) |")
    print("| --- | --- | --- |")
    for r in (0, 10, 20):
        copies = (4 + r) * PAPER.rotations
        seconds = per_image * copies * PAPER.epochs_per_round + predict_s
        out[r] = seconds
        print(f"| {r} | {copies} | {seconds:.0f} |")
    return out


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--trials", type=int, default=3)
    parser.add_argument("--paper-steps", type=int, default=3)
    parser.add_argument("--configurations", default=",".join(CONFIGURATIONS),
                        help="head-mode configurations to time: " + ", ".join(CONFIGURATIONS))
    parser.add_argument("--threads", type=int, default=2, help="torch threads (2: the target)")
    parser.add_argument("--strategy", default="variance",
                        help="the strategy timed: name or name:key=value (eig:reference=choose)")
    parser.add_argument("--out", type=Path,
                        help="append the round latencies (e.g. benchmarks/results/"
                             "robot-round-latency.tsv)")
    parser.add_argument("--cpu", action="store_true",
                        help="only the CPU time of each round's learner work (round_cpu)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    print(f"torch threads: {torch.get_num_threads()}; load average "
          + " / ".join(f"{v:.2f}" for v in os.getloadavg()) + " (1 / 5 / 15 min)")
    names = args.configurations.split(",")
    if args.cpu:
        for name in names:
            cpu = round_cpu(name)
            print(f"{name}: CPU seconds of a round's learner work (1 torch thread, touches "
                  f"6-25): median {np.median(cpu):.4f}, round 20 {cpu[-1]:.4f}, max "
                  f"{max(cpu):.4f}", flush=True)
            if args.out is not None:
                append_rows(args.out, LATENCY_FIELDS, [
                    {"configuration": name, "model": CONFIGURATIONS[name].name,
                     "strategy": "cpu", "round": 20, "trials": 1,
                     "median_s": round(float(np.median(cpu)), 4),
                     "max_s": round(float(max(cpu)), 4), "threads": 1,
                     "load_1min": round(os.getloadavg()[0], 2)}])
        return
    fast = {name: default_rounds(args.trials, name, args.strategy, args.out)
            for name in names}[names[0]]
    print("load average at the end " + " / ".join(f"{v:.2f}" for v in os.getloadavg()))
    if args.paper_steps < 1:
        return
    slow = paper_rounds(args.paper_steps)
    print(f"| round | {names[0]} (s) | paper (s, extrapolated) | speed-up |")
    print("| --- | --- | --- | --- |")
    for r in (0, 10, 20):
        print(f"| {r} | {fast[r]:.3f} | {slow[r]:.0f} | {slow[r] / fast[r]:.0f}x |")


if __name__ == "__main__":
    main()
