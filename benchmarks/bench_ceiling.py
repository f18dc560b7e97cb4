"""The task's ceiling on unseen families: what the trunk's features allow, against what is reached.

Run:  PYTHONPATH=. python benchmarks/bench_ceiling.py --trunks DIR
          [--work /tmp/lofo-active] [--families woven,knit,pile,nonwoven,mesh]
          [--layouts 2000] [--strategies TRIALS.tsv] [--out benchmarks/results/ceiling.tsv]
          [--gaps-out benchmarks/results/ceiling-gaps.tsv] [--no-table]

For each held-out family X, on the leave-one-family-out benchmark's held-out data set
(``bench_lofo_active.py``: 8 random fabrics of X, seed 2, 24 touches each) and with the trunk
pretrained without X (``DIR/simclr-bg-without-X-300-s0.pt``) and its fabric prior
(``bench_plda_priors.py``), every touch is embedded once, as the ``plda`` learner embeds it
(the mean trunk feature over 10 evenly spaced rotated copies). Then on ``--layouts`` random
4-way layouts of X's fabrics (the same layouts and touches for every rule; a touch is never
both a comparison and a reference touch):

- ``oracle``: Gaussian fabrics with a shared covariance (LDA) that *knows* each comparison
  fabric's touch distribution: its mean from every touch of the fabric but the reference
  touches, the covariance the family's pooled within-fabric covariance from all its touches
  (Ledoit-Wolf shrinkage); ``k`` = 1, 2, 3, 5 reference touches of the match combined as a
  product of likelihoods. No learner that sees a few touches of a fabric can know more;
- ``nearest-centroid``: the probe's rule (cosine similarity of z-scored features to each
  comparison's centroid) with ``n`` = 1, 2, 4, 8 touches of each comparison, one
  reference touch;
- ``plda``: the ``plda`` learner's match posterior (:func:`robot.model.plda.match_posterior`)
  under the trunk's prior, the same ``n`` and one reference touch; ``plda-tempered`` the
  ``plda-tempered`` learner's (:func:`robot.model.plda_tempered.tempered_match_posterior`)
  on the same touches. Neither draws from the rules' generators, so adding one leaves the
  others' draws as they were.

The SE is the jackknife over the family's fabrics
(:func:`robot.training.probe.fabric_jackknife_se`).
With ``--strategies`` (a ``bench_lofo_active.py`` trials file), each strategy's trials also get
their k-matched ceiling: the oracle on the trial's own layout with as many reference touches
as the trial spent (20 draws of those touches), so a strategy's gap to what its reference
touches allowed is paired, trial by trial (``--gaps-out``).

Rows are appended to ``--out`` (fsynced); a rerun replaces nothing: delete the file first.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from benchmarks._tsv import append_rows
from robot.fabrics.catalogue import FAMILIES
from robot.model.learner import LearnerSettings
from robot.model.plda import PldaLearner, match_posterior
from robot.model.plda_tempered import tempered_match_posterior
from robot.sensors.replay import ReplaySensor
from robot.training.probe import fabric_jackknife_se

FIELDS = ["family", "rule", "comparison_touches", "reference_touches", "layouts", "fabrics",
          "accuracy", "se"]
ORACLE_K = (1, 2, 3, 5)
FEW_SHOT_N = (1, 2, 4, 8)


def trunk_file(trunks: Path, family: str) -> Path:
    return trunks / f"simclr-bg-without-{family}-300-s0.pt"


def embedded(folder: Path, trunk: Path) -> tuple[np.ndarray, np.ndarray, PldaLearner]:
    """Every touch of the data set embedded by a ``plda`` learner: features ``[n, D]``, fabrics.

    The features are kept beside the data set (``<folder>.<trunk>.features.npz``) and read
    back by a later run with the same trunk (its SHA-256 is in the file).
    """
    from robot.model.plda import trunk_sha256

    sensor = ReplaySensor(folder)
    learner = PldaLearner(LearnerSettings(name="plda", weights=str(trunk)), 0,
                          background=sensor.no_contact_frame)
    cache = folder.with_name(f"{folder.name}.{trunk.stem}.features.npz")
    sha = trunk_sha256(trunk)
    if cache.exists():
        kept = np.load(cache)
        if str(kept["trunk_sha256"]) == sha:
            return kept["x"], kept["fabrics"], learner
    rows, fabrics = [], []
    for fabric in sensor.fabrics:
        for path in sensor.samples(fabric):
            rows.append(learner._embed(sensor.load(path)).double().mean(dim=0).numpy())
            fabrics.append(fabric)
    x, names = np.stack(rows), np.asarray(fabrics)
    np.savez(cache, x=x, fabrics=names, trunk_sha256=np.asarray(sha))
    return x, names, learner


class Oracle:
    """LDA knowing the family's fabrics: shared shrunk covariance, fabric means less the
    reference touches."""

    def __init__(self, x: np.ndarray, fabrics: np.ndarray) -> None:
        from sklearn.covariance import LedoitWolf

        self.names = sorted(set(fabrics.tolist()))
        self.rows = {f: np.flatnonzero(fabrics == f) for f in self.names}
        self.means = {f: x[r].mean(axis=0) for f, r in self.rows.items()}
        residual = np.concatenate([x[r] - self.means[f] for f, r in self.rows.items()])
        covariance = LedoitWolf(assume_centered=True).fit(residual).covariance_
        values, vectors = np.linalg.eigh(covariance)
        self.whiten = vectors / np.sqrt(values)  # z = x @ whiten: identity covariance
        self.z = x @ self.whiten
        self.zmeans = {f: self.z[r].mean(axis=0) for f, r in self.rows.items()}

    def decide(self, comparisons: list[str], reference_rows: np.ndarray) -> int:
        match = None
        scores = []
        for f in comparisons:
            mean = self.zmeans[f]
            used = np.intersect1d(self.rows[f], reference_rows)
            if len(used):  # the reference touches are this fabric's: its mean without them
                match = f
                n = len(self.rows[f])
                mean = (n * mean - self.z[used].sum(axis=0)) / (n - len(used))
            scores.append(-((self.z[reference_rows] - mean) ** 2).sum())
        assert match is not None
        return int(np.argmax(scores))


def layouts(fabrics: np.ndarray, count: int, seed: int) -> list[tuple[list[str], int]]:
    rng = np.random.default_rng([seed, 0xCE11])
    names = sorted(set(fabrics.tolist()))
    out = []
    for _ in range(count):
        chosen = list(rng.choice(names, size=4, replace=False))
        out.append((chosen, int(rng.integers(4))))
    return out


def draw_touches(rows: dict[str, np.ndarray], layout: list[str], match: int, n: int, k: int,
                 rng: np.random.Generator) -> tuple[list[np.ndarray], np.ndarray]:
    comparison = []
    reference = None
    for i, f in enumerate(layout):
        picked = rng.choice(rows[f], size=n + (k if i == match else 0), replace=False)
        comparison.append(picked[:n])
        if i == match:
            reference = picked[n:]
    return comparison, reference


def evaluate(family: str, x: np.ndarray, fabrics: np.ndarray, learner: PldaLearner,
             count: int, seed: int) -> list[dict]:
    oracle = Oracle(x, fabrics)
    rows = oracle.rows
    z = (x - x.mean(axis=0)) / (x.std(axis=0) + 1e-9)
    y = learner.prior.coordinates(x)
    plan = layouts(fabrics, count, seed)
    results = []

    def row(rule: str, n: int | str, k: int, hits: list[float]) -> dict:
        involved = [set(lay) for lay, _ in plan]
        return {"family": family, "rule": rule, "comparison_touches": n,
                "reference_touches": k, "layouts": len(hits),
                "fabrics": len(set(fabrics.tolist())), "accuracy": round(float(np.mean(hits)), 4),
                "se": round(fabric_jackknife_se(hits, involved), 4)}

    for k in ORACLE_K:
        rng = np.random.default_rng([seed, k, 0x0AC])
        hits = []
        for lay, match in plan:
            _, reference = draw_touches(rows, lay, match, 0, k, rng)
            hits.append(float(oracle.decide(lay, reference) == match))
        results.append(row("oracle", "all", k, hits))
    for n in FEW_SHOT_N:
        rng = np.random.default_rng([seed, n, 0xF5])
        near, plda, tempered = [], [], []
        for lay, match in plan:
            comparison, reference = draw_touches(rows, lay, match, n, 1, rng)
            centroids = np.stack([z[c].mean(axis=0) for c in comparison])
            centroids /= np.linalg.norm(centroids, axis=1, keepdims=True) + 1e-12
            ref = z[reference[0]] / (np.linalg.norm(z[reference[0]]) + 1e-12)
            near.append(float(np.argmax(centroids @ ref) == match))
            groups = [y[c] for c in comparison]
            posterior = match_posterior(learner.prior, groups, y[reference])
            plda.append(float(np.argmax(posterior) == match))
            posterior = tempered_match_posterior(learner.prior, groups, y[reference])
            tempered.append(float(np.argmax(posterior) == match))
        results.append(row("nearest-centroid", n, 1, near))
        results.append(row("plda", n, 1, plda))
        results.append(row("plda-tempered", n, 1, tempered))
    return results


def k_matched(family: str, x: np.ndarray, fabrics: np.ndarray, trials: pd.DataFrame,
              draws: int = 20, seed: int = 0) -> pd.DataFrame:
    """Per trial of ``trials`` (one family): the oracle's accuracy on that layout with as many
    reference touches as the trial spent, over ``draws`` draws of those touches."""
    oracle = Oracle(x, fabrics)
    rng = np.random.default_rng([seed, 0x6A9])
    out = []
    for t in trials.itertuples():
        layout = t.comparisons.split(",")
        match = layout.index(t.reference)
        k = int(getattr(t, "reference_touches", 1))
        hits = [oracle.decide(layout, draw_touches(oracle.rows, layout, match, 0, k, rng)[1])
                == match for _ in range(draws)]
        out.append({"ceiling": float(np.mean(hits))})
    return pd.DataFrame(out, index=trials.index)


def main() -> None:
    from benchmarks.bench_lofo_active import held_out_set

    parser = argparse.ArgumentParser()
    parser.add_argument("--trunks", type=Path, required=True)
    parser.add_argument("--work", type=Path, default=Path("benchmarks/results/lofo-active"))
    parser.add_argument("--families", default=",".join(FAMILIES))
    parser.add_argument("--layouts", type=int, default=2000)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=1)
    parser.add_argument("--strategies", type=Path, help="a bench_lofo_active.py trials file")
    parser.add_argument("--representation", default="plda",
                        help="the trials' representation whose gaps are computed")
    parser.add_argument("--out", type=Path, default=Path("benchmarks/results/ceiling.tsv"))
    parser.add_argument("--no-table", action="store_true",
                        help="only the k-matched ceilings of --strategies (no --out rows)")
    parser.add_argument("--gaps-out", type=Path,
                        default=Path("benchmarks/results/ceiling-gaps.tsv"))
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    trials = None
    if args.strategies is not None:
        trials = pd.read_csv(args.strategies, sep="\t")
        trials = trials[trials["representation"] == args.representation]
    gaps = []
    for family in args.families.split(","):
        started = time.perf_counter()
        folder = held_out_set(args.work, family, 8, 24, args.seed + 2)
        x, fabrics, learner = embedded(folder, trunk_file(args.trunks, family))
        embed_s = time.perf_counter() - started
        if not args.no_table:
            rows = evaluate(family, x, fabrics, learner, args.layouts, args.seed)
            append_rows(args.out, FIELDS, rows)
            print(f"{family}: " + ", ".join(
                f"{r['rule']} n={r['comparison_touches']} k={r['reference_touches']} "
                f"{r['accuracy']:.3f}" for r in rows)
                + f" [embedding {embed_s:.0f} s, all {time.perf_counter() - started:.0f} s]",
                flush=True)
        if trials is not None:
            mine = trials[trials["family"] == family]
            if len(mine):
                gaps.append(mine.join(k_matched(family, x, fabrics, mine, seed=args.seed)))
    if gaps:
        table = pd.concat(gaps)[["family", "representation", "strategy", "trial", "budget",
                                 "correct", "reference_touches", "ceiling"]]
        table.to_csv(args.gaps_out, sep="\t", index=False, float_format="%.4f")
        print(f"{len(table)} trials' k-matched ceilings -> {args.gaps_out}")


if __name__ == "__main__":
    main()
