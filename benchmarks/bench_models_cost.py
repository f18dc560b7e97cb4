"""What one trial of the models sweep (the paper's Fig. 3) costs on this machine.

Run:  PYTHONPATH=. python benchmarks/bench_models_cost.py [--models inception-s,inception-ri]
          [--steps 3] [--threads 1] [--write benchmarks/results/models-trial-cost.tsv]

``protocols/robot-sweep-models.yaml`` trains every layer of each model, at 96×128,
10 rotated copies a touch, 10 epochs after the five initial touches and 10 more after
each of the 20 later ones (budget 25). Too slow to run whole here, so each model's
cost is measured: a few training steps on batches of the learner's own inputs give
the seconds per training image-pass, one MC-dropout prediction its seconds, and the
trial's time is extrapolated from the learner's schedule (the training set of round r
is (4 + r) × 10 copies). The rows are *extrapolated*, say so, and carry the load
average, since other work on the machine inflates them.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

import torch

from benchmarks._tsv import write_rows
from benchmarks.bench_robot import training_cost
from robot.model.learner import LearnerSettings

FIELDS = ["model", "input", "threads", "image_pass_ms", "predict_s", "round0_s", "round20_s",
          "trial_s", "load", "measured"]
ROUNDS = 20  # budget 25: five initial touches, then 20 rounds


def trial_cost(model: str, input_size: tuple[int, int], steps: int) -> dict[str, float]:
    """Seconds per training image-pass and per prediction; round and trial extrapolations."""
    settings = LearnerSettings(name=model, train_layers="all", input_size=input_size)
    image_pass, predict = training_cost(settings, steps)

    def round_s(r: int) -> float:
        epochs = settings.epochs_initial if r == 0 else settings.epochs_per_round
        return image_pass * (4 + r) * settings.rotations * epochs + predict

    return {"image_pass_s": image_pass, "predict_s": predict, "round0_s": round_s(0),
            "round20_s": round_s(ROUNDS), "trial_s": sum(round_s(r) for r in range(ROUNDS + 1))}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--models", default="inception-s,inception-ri")
    parser.add_argument("--input-size", default="96x128", metavar="RxC")
    parser.add_argument("--steps", type=int, default=3, help="training steps measured")
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--write", type=Path, default=None, help="results file (TSV)")
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    rows_, cols = (int(v) for v in args.input_size.lower().split("x"))
    rows = []
    for model in args.models.split(","):
        load = os.getloadavg()[0]
        cost = trial_cost(model, (rows_, cols), args.steps)
        rows.append({"model": model, "input": args.input_size, "threads": args.threads,
                     "image_pass_ms": f"{1000 * cost['image_pass_s']:.1f}",
                     "predict_s": f"{cost['predict_s']:.2f}",
                     "round0_s": f"{cost['round0_s']:.0f}",
                     "round20_s": f"{cost['round20_s']:.0f}",
                     "trial_s": f"{cost['trial_s']:.0f}", "load": f"{load:.1f}",
                     "measured": f"{args.steps} training steps of 32 and one prediction; "
                                 "rounds and trial extrapolated"})
        r = rows[-1]
        print(f"{model} at {args.input_size}, {args.threads} thread(s), load {load:.1f}: "
              f"{r['image_pass_ms']} ms per training image-pass, prediction {r['predict_s']} s; "
              f"round 0 {r['round0_s']} s, round 20 {r['round20_s']} s, a trial to budget 25 "
              f"{cost['trial_s'] / 60:.0f} min (extrapolated)", flush=True)
    if args.write is not None:
        write_rows(args.write, FIELDS, rows)
        print(f"wrote {args.write}")


if __name__ == "__main__":
    main()
