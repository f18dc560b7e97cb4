"""Leave-one-family-out comparison of trunk representations with the few-shot probe.

Run:  PYTHONPATH=. python benchmarks/bench_representations.py
          [--families woven,knit,pile,nonwoven,mesh] [--objectives simclr,supervised]
          [--steps 400] [--augment [KINDS]] [--trunk-seed N]
          [--work benchmarks/results/representations]

For each held-out family X: trunks are pretrained (``robot.training.pretrain``) on random
fabrics of every *other* family, then every representation is probed
(``robot.training.probe``: nearest centroid, z-scored within the trial, 4-way random
layouts) on touches of fabrics of X that no trunk saw: different fabrics (another
seed) of X's structures. The representations:

- ``random``: Inception-S with random weights, batch norm calibrated on the touches
  (the default trunk before tactile-v1);
- ``filterbank`` and ``filterbank-bg``: fixed Gabor-energy statistics, on raw and on
  background-subtracted touches;
- ``<objective>`` and ``<objective>-bg`` for each objective: trunks pretrained
  without X, on raw / background-subtracted touches; with ``--augment`` their views
  also vary in pressure, lighting and gel wear (``robot.training.augment``), and their
  names end in ``-aug`` (``-aug-lighting-wear`` with ``--augment lighting,wear``).

Every representation is probed on the same trials (same layouts and touches) at
1, 2 and 3 touches per comparison fabric. Rendered touch sets and trained trunks are
kept under ``--work``, and every finished (family, representation) appends its rows
(fsynced) to ``--work``/probe.tsv, so a rerun skips what is done.
"""

from __future__ import annotations

import argparse
import csv
import time
from pathlib import Path

import numpy as np
import torch

from benchmarks._tsv import append_rows
from robot.fabrics.catalogue import FAMILIES
from robot.fabrics.sampler import random_catalogue
from robot.training.pretrain import PretrainSettings, pretrain, save_trunk
from robot.training.probe import probe_accuracy
from robot.training.representations import embed, make_trunk
from robot.training.touchset import TouchSet, synthetic_touchset

FIELDS = ["held_out", "representation", "shots", "trials", "fabrics", "correct", "accuracy",
          "se", "train_s", "se_method"]
SE_METHOD = "fabric jackknife"
"""Rows before issue 24 carry ``plain jackknife``: the same leave-a-fabric-out jackknife
without the removal of the trials' surplus noise (larger SEs, same accuracies)."""


def touchset(path: Path, structures: list[str], per_structure: int, touches: int,
             seed: int) -> TouchSet:
    """Render (or read back) ``per_structure`` random fabrics of each structure."""
    if path.exists():
        return TouchSet.load(path)
    started = time.perf_counter()
    catalogue = random_catalogue(structures, per_structure, seed)
    result = synthetic_touchset(catalogue, touches, seed)
    result.save(path)
    print(f"rendered {len(result)} touches of {len(catalogue)} fabrics in "
          f"{time.perf_counter() - started:.0f} s -> {path}", flush=True)
    return TouchSet.load(path)


def done_rows(path: Path) -> set[tuple[str, str]]:
    if not path.exists():
        return set()
    with open(path, newline="", encoding="utf-8") as handle:
        return {(r["held_out"], r["representation"]) for r in csv.DictReader(handle,
                                                                             delimiter="\t")}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--families", default=",".join(FAMILIES))
    parser.add_argument("--objectives", default="simclr,supervised")
    parser.add_argument("--background", default="raw,bg",
                        help="which inputs the pretrained trunks get: raw, bg or both")
    parser.add_argument("--augment", nargs="?", const="pressure,lighting,wear", default="",
                        help="pretrain with these GelSight augmentations (alone: all three)")
    parser.add_argument("--fabrics-per-structure", type=int, default=16)
    parser.add_argument("--touches", type=int, default=8)
    parser.add_argument("--eval-fabrics", type=int, default=10, help="per structure")
    parser.add_argument("--eval-touches", type=int, default=6)
    parser.add_argument("--steps", type=int, default=400)
    parser.add_argument("--batch-fabrics", type=int, default=32)
    parser.add_argument("--trials", type=int, default=400, help="probe trials per cell")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--tag", default="",
                        help="appended to the trained trunks' names (e.g. --tag=-16x8)")
    parser.add_argument("--trunk-seed", type=int,
                        help="seed of the pretraining alone (default: --seed); the touch sets "
                             "and probe trials stay --seed's, the trunks' names end in -tN")
    parser.add_argument("--work", type=Path, default=Path("benchmarks/results/representations"))
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    args.work.mkdir(parents=True, exist_ok=True)
    structures = [s for members in FAMILIES.values() for s in members]
    train = touchset(args.work / f"train-{args.fabrics_per_structure}x{args.touches}"
                     f"-s{args.seed}.npz", structures, args.fabrics_per_structure,
                     args.touches, args.seed)
    held = touchset(args.work / f"eval-{args.eval_fabrics}x{args.eval_touches}"
                    f"-s{args.seed + 1}.npz", structures, args.eval_fabrics,
                    args.eval_touches, args.seed + 1)
    table = args.work / "probe.tsv"
    done = done_rows(table)
    kinds = [k for k in args.background.split(",") if k]
    families = args.families.split(",")
    fixed = ["random", "filterbank", "filterbank-bg"]
    augment = PretrainSettings(augment=args.augment).augment
    tag = "" if not augment else "-aug" if len(augment) == 3 else "-aug-" + "-".join(augment)
    trunk_seed = args.seed if args.trunk_seed is None else args.trunk_seed
    tag += args.tag + ("" if trunk_seed == args.seed else f"-t{trunk_seed}")
    trained = [(f"{o}{'-bg' if k == 'bg' else ''}{tag}", o, k == "bg")
               for o in args.objectives.split(",") if o for k in kinds]
    # the fixed representations of every family first (cheap), then the trained trunks
    cells = [(family, name, None, name.endswith("-bg")) for family in families for name in fixed]
    cells += [(family, name, o, bg) for family in families for name, o, bg in trained]
    for family, name, objective, background in cells:
        evaluation = held.subset(np.asarray(held.families) == family)
        if (family, name) in done:
            continue
        started = time.perf_counter()
        if objective is None:
            net = make_trunk(name.removesuffix("-bg"))
            calibrate = name == "random"
        else:
            weights = args.work / f"{name}-without-{family}-{args.steps}-s{args.seed}.pt"
            if not weights.exists():
                subset = train.subset(np.asarray(train.families) != family)
                settings = PretrainSettings(objective=objective, background=background,
                                            steps=args.steps,
                                            batch_fabrics=args.batch_fabrics,
                                            seed=trunk_seed, augment=args.augment)
                model = pretrain(subset, settings)
                save_trunk(model, weights, command="benchmarks/bench_representations.py")
            net, calibrate = make_trunk(weights), False
        train_s = time.perf_counter() - started
        features = embed(net, evaluation, background=background, calibrate=calibrate,
                         seed=args.seed)
        rows = []
        for shots in (1, 2, 3):
            result = probe_accuracy(features, evaluation.fabrics, shots=shots,
                                    trials=args.trials, seed=args.seed).iloc[0]
            rows.append({"held_out": family, "representation": name, "shots": shots,
                         "trials": int(result.trials), "fabrics": int(result.fabrics),
                     "correct": int(result.correct),
                         "accuracy": round(float(result.accuracy), 4),
                         "se": round(float(result.se), 4), "train_s": round(train_s, 1),
                         "se_method": SE_METHOD})
        append_rows(table, FIELDS, rows)
        print(f"{family:9s} {name:15s} " + "  ".join(
            f"{r['shots']} shot {r['accuracy']:.3f} ({r['se']:.3f})" for r in rows)
            + f"  [{train_s:.0f} s]", flush=True)


if __name__ == "__main__":
    main()
