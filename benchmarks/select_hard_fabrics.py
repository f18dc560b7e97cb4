"""Choose the hard fabric set of the ablation (robot-sweep-ablation-hard) by a stated rule.

Run from the repository root (about 30 min on a loaded 2-core machine, most of it
rendering; rendered touches are cached)::

    PYTHONPATH=. python benchmarks/select_hard_fabrics.py
    PYTHONPATH=. python benchmarks/select_hard_fabrics.py --pool-seed 4 --dry-run  # another pool

The rule (:mod:`robot.survey.hard_set`), fixed before any trial of the ablation ran and
blind to its results:

- pool: ``random_catalogue(every sampled structure, per_structure=RUNGS, seed=POOL_SEED)``;
  rung ``p`` is the first ``p`` fabrics of each of the 9 structures (9, 18, … fabrics);
- features: the trial learner's frozen trunk (``tactile-v1``, background subtracted, the
  mean of 5 rotated copies: what a trial's MC-dropout head sees);
- each rung's set: the greedy hardest 8 of the pool by pairwise 2AFC confusion, on
  ``--select-touches`` touches a fabric (poses seeded by ``(SELECT_SEED, crc32(id))``);
- each set's difficulty, on ``--measure-touches`` fresh touches a fabric (``MEASURE_SEED``):
  the nearest-centroid 4AFC accuracy with 1 touch of each comparison (the learner-free
  YOTO) and with 6 (about what Random gives each comparison at budget 25: 1 + 20 / 4);
- the set: the rung whose 1-touch accuracy is nearest the paper's YOTO level (the mean of
  its Table I's YOTO column, 48.47 %), among the rungs whose 6-touch accuracy lies in the
  range of the paper's active strategies (50.00–86.56 %).

It writes ``benchmarks/results/hard-fabrics-selection.tsv`` (every rung: its set and
figures, the chosen one marked; the texture-feature figures of ``tart robot difficulty``
for the chosen set and the default one) and the chosen set as the packaged catalogue
``robot/fabrics/fabrics-ablation-hard.yaml`` (ids H01–H08, each fabric's origin in its
name). ``--dry-run`` prints the ladder and writes nothing.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
import zlib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

import numpy as np  # noqa: E402
import yaml  # noqa: E402

from benchmarks._tsv import write_rows  # noqa: E402
from protocols import atomic_write_text  # noqa: E402

RESULTS = ROOT / "benchmarks" / "results" / "hard-fabrics-selection.tsv"
CATALOGUE = ROOT / "robot" / "fabrics" / "fabrics-ablation-hard.yaml"
POOL_SEED = 3
"""The pool's seed: the first that no earlier measurement used (``tactile-v1`` was
pretrained on seed 0's random fabrics, the representation probe used seed 1, the
leave-one-family-out sets seed 2)."""
SELECT_SEED, MEASURE_SEED = 0, 1
RUNGS = 8
K = 8
TRUNK = "tactile-v1"
PAPER_YOTO = (46.88 + 49.22 + 49.06 + 47.19 + 50.00) / 5 / 100
"""The mean of the paper's Table I YOTO column (its five cells: YOTO touches each
platform once, so data augmentation and the dropout rate barely reach it)."""
PAPER_ACTIVE_BAND = (0.50, 0.8656)
"""The lowest and highest of the paper's Table I active-strategy cells (No DA Variance,
DR=0.05 Random)."""
MANY_SHOTS = 6
EASY = ("F01", "F02", "F03", "F04", "F05", "F06", "F08", "F09")
FIELDS = ["rung", "pool_fabrics", "fabrics", "structures", "select_1shot", "shots1", "shots1_se",
          "shots2", "shots4", "shots6", "shots6_se", "texture_afc", "texture_nn", "chosen"]


def _touches(sensor, fabrics: list[str], n: int, seed: int):
    """``n`` touches of every fabric at poses from ``default_rng([seed, crc32(id)])``: a
    fabric's touches do not depend on which others are measured (nor on the set's order)."""
    from robot.sensors.interface import sample_pose

    requests = []
    for fabric in fabrics:
        rng = np.random.default_rng([seed, zlib.crc32(fabric.encode("utf-8"))])
        requests += [(fabric, sample_pose(rng)) for _ in range(n)]
    sensor.reset(seed=seed)
    readings = sensor.touch_many(requests)
    return [f for f, _ in requests], [r.image for r in readings]


def _features(net, images, labels, background):
    from robot.training.representations import embed
    from robot.training.touchset import TouchSet, pooled

    touches = TouchSet(np.stack([pooled(i) for i in images]), tuple(labels),
                       ("",) * len(labels), background)
    return embed(net, touches, background=True, rotations=5, seed=0)


def _texture(images, labels) -> tuple[float, float]:
    from robot.survey.difficulty import difficulty_from_features, texture_features

    result = difficulty_from_features(np.array([texture_features(i) for i in images]), labels,
                                      seed=0, trials=2000)
    return result.afc_accuracy, result.nn_accuracy


def _catalogue_yaml(pool, chosen: list[str], pool_seed: int) -> str:
    entries = []
    for i, fabric in enumerate(chosen, start=1):
        params = pool[fabric].model_dump()
        params.update(id=f"H{i:02d}", name=f"{fabric} of random_catalogue(seed {pool_seed})")
        entries.append(params)
    head = (
        "# The hard fabric set of the paper's ablation (robot-sweep-ablation-hard):\n"
        "# 8 random fabrics chosen by the rule of benchmarks/select_hard_fabrics.py,\n"
        "# before any trial of the ablation ran (the rule and every rung's figures:\n"
        "# benchmarks/results/hard-fabrics-selection.tsv; docs/reproduction.md).\n"
        "# Written by that script: do not edit (a changed parameter re-renders the\n"
        "# fabric and makes another set). Each fabric's name says which one it is.\n")
    body = {"kind": "fabric-catalogue", "name": "tart-ablation-hard",
            "description": "the hardest 8 of a random pool, as hard as the paper's "
                           "ablation data (one-touch 4AFC near its YOTO level)",
            "fabrics": entries}
    return head + yaml.safe_dump(body, sort_keys=False, allow_unicode=True)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pool-seed", type=int, default=POOL_SEED)
    parser.add_argument("--rungs", type=int, default=RUNGS)
    parser.add_argument("--select-touches", type=int, default=8)
    parser.add_argument("--measure-touches", type=int, default=12)
    parser.add_argument("--trials", type=int, default=2000)
    parser.add_argument("--cache-dir", default=None, help="touch cache (default: the user's)")
    parser.add_argument("--dry-run", action="store_true", help="print, write nothing")
    args = parser.parse_args(argv)

    import torch

    from robot.fabrics.catalogue import load_catalogue
    from robot.fabrics.sampler import SAMPLED_STRUCTURES, random_catalogue
    from robot.sensors.synthetic import SyntheticSensor, no_contact_image
    from robot.survey.hard_set import choose_rung, ladder_pools, ladder_subsets
    from robot.training.probe import probe_accuracy
    from robot.training.representations import make_trunk
    from robot.training.touchset import pooled

    torch.set_num_threads(1)
    started = time.perf_counter()
    structures = list(SAMPLED_STRUCTURES)
    pool = random_catalogue(structures, per_structure=args.rungs, seed=args.pool_seed)
    by_structure = {s: [f for f in pool if pool[f].model_dump().get("structure", "woven") == s]
                    for s in structures}
    pools = ladder_pools(by_structure, args.rungs)
    sensor = SyntheticSensor(pool, cache_dir=args.cache_dir)
    background = pooled(no_contact_image(pool.render))
    net = make_trunk(TRUNK)
    labels, images = _touches(sensor, pools[-1], args.select_touches, SELECT_SEED)
    features = _features(net, images, labels, background)
    print(f"selection touches: {len(labels)} ({time.perf_counter() - started:.0f} s)", flush=True)
    sets = ladder_subsets(features, labels, pools, k=K)

    measured: dict[tuple[str, ...], dict] = {}
    rows = []
    for rung, (pool_p, chosen) in enumerate(zip(pools, sets, strict=True), start=1):
        key = tuple(sorted(chosen))
        if key not in measured:
            m_labels, m_images = _touches(sensor, list(key), args.measure_touches, MEASURE_SEED)
            m_feats = _features(net, m_images, m_labels, background)
            probe = {s: probe_accuracy(m_feats, m_labels, shots=s, trials=args.trials,
                                       seed=0).iloc[0] for s in (1, 2, 4, MANY_SHOTS)}
            keep = np.isin(labels, list(key))
            select = probe_accuracy(features[keep], np.asarray(labels)[keep], shots=1,
                                    trials=args.trials, seed=0).iloc[0]["accuracy"]
            measured[key] = {"probe": probe, "select": select, "images": m_images,
                             "labels": m_labels}
        probe = measured[key]["probe"]
        kinds = sorted({pool[f].model_dump().get("structure", "woven") for f in chosen})
        rows.append({"rung": rung, "pool_fabrics": len(pool_p), "fabrics": ",".join(chosen),
                     "structures": ",".join(kinds),
                     "select_1shot": f"{measured[key]['select']:.4f}",
                     "shots1": f"{probe[1]['accuracy']:.4f}",
                     "shots1_se": f"{probe[1]['se']:.4f}",
                     "shots2": f"{probe[2]['accuracy']:.4f}",
                     "shots4": f"{probe[4]['accuracy']:.4f}",
                     "shots6": f"{probe[MANY_SHOTS]['accuracy']:.4f}",
                     "shots6_se": f"{probe[MANY_SHOTS]['se']:.4f}",
                     "texture_afc": "", "texture_nn": "", "chosen": "no"})
        print(f"rung {rung}: pool {len(pool_p)}, {' '.join(chosen)}: 1 touch "
              f"{probe[1]['accuracy']:.3f}, 6 touches {probe[MANY_SHOTS]['accuracy']:.3f} "
              f"(selection touches: {measured[key]['select']:.3f}; "
              f"{time.perf_counter() - started:.0f} s)", flush=True)
    pick = choose_rung([float(r["shots1"]) for r in rows], [float(r["shots6"]) for r in rows],
                       target=PAPER_YOTO, band=PAPER_ACTIVE_BAND)
    rows[pick]["chosen"] = "yes"
    chosen = rows[pick]["fabrics"].split(",")
    m = measured[tuple(sorted(chosen))]
    afc, nn = _texture(m["images"], m["labels"])
    rows[pick].update(texture_afc=f"{afc:.4f}", texture_nn=f"{nn:.4f}")

    # the default (easy) set, measured the same way, for the page
    easy_sensor = SyntheticSensor(load_catalogue("wovens"), cache_dir=args.cache_dir)
    e_labels, e_images = _touches(easy_sensor, list(EASY), args.measure_touches, MEASURE_SEED)
    e_feats = _features(net, e_images, e_labels, pooled(no_contact_image(
        easy_sensor.catalogue.render)))
    e_probe = {s: probe_accuracy(e_feats, e_labels, shots=s, trials=args.trials,
                                 seed=0).iloc[0] for s in (1, 2, 4, MANY_SHOTS)}
    e_afc, e_nn = _texture(e_images, e_labels)
    rows.append({"rung": "easy", "pool_fabrics": 25, "fabrics": ",".join(EASY),
                 "structures": "woven", "select_1shot": "",
                 "shots1": f"{e_probe[1]['accuracy']:.4f}",
                 "shots1_se": f"{e_probe[1]['se']:.4f}",
                 "shots2": f"{e_probe[2]['accuracy']:.4f}",
                 "shots4": f"{e_probe[4]['accuracy']:.4f}",
                 "shots6": f"{e_probe[MANY_SHOTS]['accuracy']:.4f}",
                 "shots6_se": f"{e_probe[MANY_SHOTS]['se']:.4f}",
                 "texture_afc": f"{e_afc:.4f}", "texture_nn": f"{e_nn:.4f}", "chosen": "no"})
    print(f"chosen: rung {pick + 1}, {' '.join(chosen)} (texture-feature 4AFC {afc:.3f}); "
          f"the default set: 1 touch {e_probe[1]['accuracy']:.3f}, texture 4AFC {e_afc:.3f}; "
          f"{time.perf_counter() - started:.0f} s, load {os.getloadavg()[0]:.1f}")
    if args.dry_run:
        return 0
    write_rows(RESULTS, FIELDS, rows)
    text = _catalogue_yaml(pool, chosen, args.pool_seed)
    atomic_write_text(CATALOGUE, text)
    loaded = load_catalogue(CATALOGUE)
    same = [loaded[f"H{i:02d}"].param_hash == pool[f].param_hash
            for i, f in enumerate(chosen, start=1)]
    if not all(same):
        raise SystemExit(f"{CATALOGUE}: a fabric did not survive the round trip")
    print(f"wrote {RESULTS.relative_to(ROOT)} and {CATALOGUE.relative_to(ROOT)}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
