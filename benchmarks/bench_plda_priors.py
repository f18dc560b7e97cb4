"""The PLDA learner's fabric priors for the leave-one-family-out trunks (and the packaged one).

Run:  PYTHONPATH=. python benchmarks/bench_plda_priors.py --trunks DIR
          [--families woven,knit,pile,nonwoven,mesh] [--packaged]
          [--fabrics-per-structure 12] [--touches 8] [--threads 1]
          [--out benchmarks/results/plda-prior-selection.tsv]

For each held-out family X, the trunk ``DIR/simclr-bg-without-X-300-s0.pt``
(``bench_representations.py`` writes it) gets its prior ``...-s0.prior.npz`` beside it,
learned from fresh random fabrics (seed 3, :data:`robot.training.fabric_prior.PRIOR_SEED`)
of every *other* family: X's touches are never embedded, so neither the prior nor the
choice of its hyper-parameters sees the held-out family. The hyper-parameters are chosen
by leave-one-family-out over the four training families
(:func:`robot.training.fabric_prior.fit_selected_prior`); every score is appended to
``--out`` (``held_out``: the trunk's held-out family; ``family``: the training family left
out of the fit), and the choice is printed. ``--packaged`` also makes the packaged
``tactile-v1``'s prior from every family into ``DIR/tactile-v1.prior.npz`` (what
``tart robot prior`` does; copy it beside the packaged trunk). The embedded touches are
kept in ``DIR/<trunk>.prior-features.npz``.

The rendered prior touches are kept in ``DIR/prior-<F>x<T>-s3.npz``.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
import torch

from benchmarks._tsv import append_rows
from robot.fabrics.catalogue import FAMILIES
from robot.model.registry import DEFAULT_INPUT_SIZE
from robot.training.fabric_prior import PRIOR_SEED, prior_touchset
from robot.training.touchset import TouchSet

FIELDS = ["held_out", "family", "dims", "shrinkage", "nu", "spread", "log_score", "accuracy",
          "chosen"]
GRID = ["dims", "shrinkage", "nu", "spread"]


def touches(work: Path, per_structure: int, count: int) -> TouchSet:
    path = work / f"prior-{per_structure}x{count}-s{PRIOR_SEED}.npz"
    if not path.exists():
        started = time.perf_counter()
        structures = [s for members in FAMILIES.values() for s in members]
        prior_touchset(structures, per_structure, count).save(path)
        print(f"rendered the prior's touches in {time.perf_counter() - started:.0f} s -> "
              f"{path}", flush=True)
    return TouchSet.load(path)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--trunks", type=Path, required=True)
    parser.add_argument("--families", default=",".join(FAMILIES))
    parser.add_argument("--packaged", action="store_true")
    parser.add_argument("--fabrics-per-structure", type=int, default=12)
    parser.add_argument("--touches", type=int, default=8)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--out", type=Path,
                        default=Path("benchmarks/results/plda-prior-selection.tsv"))
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    from robot.training.fabric_prior import make_prior

    pool = touches(args.trunks, args.fabrics_per_structure, args.touches)
    jobs = [(f, args.trunks / f"simclr-bg-without-{f}-300-s0.pt")
            for f in args.families.split(",") if f]
    if args.packaged:
        from robot.model.trunks import trunk_path

        jobs.append(("none", trunk_path("tactile-v1")))
    for held_out, trunk in jobs:
        started = time.perf_counter()
        cache = args.trunks / f"{Path(trunk).stem}.prior-features.npz"
        exclude = [] if held_out == "none" else [held_out]
        command = ("tart robot prior --trunk "
                   + ("tactile-v1" if held_out == "none" else f"{Path(trunk).name} "
                      f"--exclude-family {held_out}")
                   + f" --fabrics-per-structure {args.fabrics_per_structure} --touches "
                     f"{args.touches} (as benchmarks/bench_plda_priors.py makes it)")
        prior, scores = make_prior(trunk, pool, exclude=exclude,
                                   input_size=DEFAULT_INPUT_SIZE, features_cache=cache,
                                   command=command, out=(
                                       args.trunks / "tactile-v1.prior.npz"
                                       if held_out == "none" else None))
        chosen = (prior.card["dims"], prior.card["shrinkage"], prior.nu, prior.spread)
        rows = [{"held_out": held_out, **{k: r[k] for k in ("family", "dims", "shrinkage")},
                 "nu": "inf" if math.isinf(r["nu"]) else r["nu"], "spread": r["spread"],
                 "log_score": round(r["log_score"], 4), "accuracy": round(r["accuracy"], 4),
                 "chosen": int(tuple(r[k] for k in GRID) == chosen)}
                for r in scores.to_dict("records")]
        append_rows(args.out, FIELDS, rows)
        mean = scores.groupby(GRID)[["log_score", "accuracy"]].mean()
        best = mean.loc[chosen]
        print(f"{held_out:9s} dims {chosen[0]}, shrinkage {chosen[1]}, nu {chosen[2]}, "
              f"spread {chosen[3]}: "
              f"inner log score {best['log_score']:.3f}, accuracy {best['accuracy']:.3f} "
              f"(over {np.unique(scores['family']).size} training families) "
              f"[{time.perf_counter() - started:.0f} s]", flush=True)


if __name__ == "__main__":
    main()
