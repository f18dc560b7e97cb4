"""How a fabric's touches spread in the plda prior's coordinates, on the leave-one-family-out
families: the numbers behind docs/robot-plda.md's "where its confidence goes wrong".

Run:  PYTHONPATH=. python benchmarks/touch_spread.py --trunks DIR
          [--work benchmarks/results/lofo-active] [--families woven,knit,pile,nonwoven,mesh]
          [--draws 3000] [--out benchmarks/results/touch-spread.tsv]

``plda`` and ``plda-adaptive`` treat the ``d`` prior coordinates of a touch as independent
given its fabric. Two measurements test that on each held-out family's touches (its replay
data set, embedded with the trunk that never saw the family, as ``bench_ceiling.py`` does,
in the coordinates of that trunk's prior):

- per fabric, the *participation ratio* of its within-fabric covariance,
  ``(sum lambda)^2 / sum lambda^2`` over its eigenvalues: the number of directions its
  touches vary along. Independent coordinates of equal spread give ``d``, less what a
  sample of the fabric's touch count leaves (``model_participation_ratio``: the same ratio
  of as many Gaussian touches in ``d`` independent coordinates, simulated);
- for ``n`` = 1, 2, 4, 8: the squared distance of a touch to the mean of ``n`` other touches
  of its fabric, over ``--draws`` random draws (a fabric, then the touches): its mean (the
  model says ``(1 + 1/n)`` times one touch's spread) and its coefficient of variation, over
  all the family's fabrics (``cv``: a trial's fabrics share one spread in the model) and
  within each fabric (``cv_within_fabric``, the mean of the fabrics' own); the model says
  ``sqrt(2 / d)`` for both, the coefficient of variation of a chi-square with ``d`` degrees
  of freedom.

Nothing is fitted here; each row is one family and ``n``.
"""

from __future__ import annotations

import math

import numpy as np

from benchmarks._tsv import append_rows

FIELDS = ["family", "dims", "fabrics", "touches", "participation_ratio",
          "participation_ratio_min", "participation_ratio_max", "model_participation_ratio",
          "n", "draws", "mean",
          "mean_vs_one", "model_mean_vs_one", "cv", "cv_within_fabric", "model_cv"]
SHOTS = (1, 2, 4, 8)


def participation_ratio(touches: np.ndarray) -> float:
    """``(sum lambda)^2 / sum lambda^2`` of the touches' covariance: how many directions they
    vary along.

    >>> rng = np.random.default_rng(0)
    >>> round(participation_ratio(rng.standard_normal((4000, 5))), 1)  # 5 alike: 5
    5.0
    >>> round(participation_ratio(rng.standard_normal((4000, 1)) @ np.ones((1, 5))), 1)
    1.0
    """
    values = np.clip(np.linalg.eigvalsh(np.cov(touches, rowvar=False)), 0.0, None)
    return float(values.sum() ** 2 / (values ** 2).sum())


def independent_participation_ratio(touches: int, dims: int, repeats: int = 200,
                                    seed: int = 0) -> float:
    """The mean :func:`participation_ratio` of ``touches`` Gaussian touches in ``dims``
    independent coordinates of equal spread: what a fabric measured with that many touches
    would show if the model were right (below ``dims``: a sample's covariance is uneven).

    >>> round(independent_participation_ratio(4000, 5), 1)
    5.0
    """
    rng = np.random.default_rng([seed, touches, dims])
    return float(np.mean([participation_ratio(rng.standard_normal((touches, dims)))
                          for _ in range(repeats)]))


def distances_to_means(y: np.ndarray, fabrics: np.ndarray, n: int, draws: int,
                       rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """Squared distances of a touch to the mean of ``n`` other touches of its fabric, one per
    draw (a fabric at random, then ``n + 1`` of its touches without replacement), and the
    fabric (its index) of each draw."""
    names = np.unique(fabrics)
    rows = {f: np.flatnonzero(fabrics == f) for f in names}
    out, which = np.empty(draws), rng.integers(len(names), size=draws)
    for k in range(draws):
        picked = rng.choice(rows[names[which[k]]], n + 1, replace=False)
        out[k] = ((y[picked[0]] - y[picked[1:]].mean(axis=0)) ** 2).sum()
    return out, which


def _cv(values: np.ndarray) -> float:
    return float(values.std() / values.mean())


def family_rows(family: str, y: np.ndarray, fabrics: np.ndarray, draws: int,
                seed: int) -> list[dict]:
    """The rows of one family: its touches ``y`` in prior coordinates and their fabrics."""
    names, counts = np.unique(fabrics, return_counts=True)
    ratios = [participation_ratio(y[fabrics == f]) for f in names]
    rng = np.random.default_rng([seed, 0x5B2E])
    spread, which = {}, {}
    for n in SHOTS:
        spread[n], which[n] = distances_to_means(y, fabrics, n, draws, rng)
    d = y.shape[1]

    def within(n: int) -> float:  # the mean over fabrics of each fabric's own CV
        return float(np.mean([_cv(spread[n][which[n] == k]) for k in np.unique(which[n])]))

    return [{"family": family, "dims": d, "fabrics": len(ratios), "touches": len(y),
             "participation_ratio": round(float(np.mean(ratios)), 2),
             "participation_ratio_min": round(float(np.min(ratios)), 2),
             "participation_ratio_max": round(float(np.max(ratios)), 2),
             "model_participation_ratio": round(independent_participation_ratio(
                 int(np.median(counts)), d, seed=seed), 2),
             "n": n, "draws": draws, "mean": round(float(s.mean()), 3),
             "mean_vs_one": round(float(s.mean() / spread[1].mean()), 3),
             "model_mean_vs_one": round((1 + 1 / n) / 2, 3),
             "cv": round(_cv(s), 3), "cv_within_fabric": round(within(n), 3),
             "model_cv": round(math.sqrt(2 / d), 3)} for n, s in spread.items()]


def main() -> None:
    from benchmarks._held_out import held_out_parser, held_out_touches, positive_int

    parser = held_out_parser(__doc__.splitlines()[0], "benchmarks/results/touch-spread.tsv")
    parser.add_argument("--draws", type=positive_int, default=3000)
    args = parser.parse_args()
    rows = []
    for family in args.families:
        y, fabrics, _ = held_out_touches(args.trunks, args.work, family, args.seed,
                                         "touch_spread.py")
        rows += family_rows(family, y, fabrics, args.draws, args.seed)
    # the old table is replaced only once every family is measured: a run that stops on a
    # missing trunk or prior leaves it as it was
    args.out.unlink(missing_ok=True)
    append_rows(args.out, FIELDS, rows)
    for r in rows:
        print(f"{r['family']:9s} d {r['dims']} PR {r['participation_ratio']:.2f} (model "
              f"{r['model_participation_ratio']:.2f}) n {r['n']}: "
              f"mean x{r['mean_vs_one']:.2f} (model x{r['model_mean_vs_one']:.2f}), "
              f"CV {r['cv']:.2f}, within a fabric {r['cv_within_fabric']:.2f} (model "
              f"{r['model_cv']:.2f})", flush=True)


if __name__ == "__main__":
    main()
