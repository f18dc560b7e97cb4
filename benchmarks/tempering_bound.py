"""How well one learning rate per family could calibrate ``plda-tempered``: the bound behind
docs/robot-plda.md's "what holds its calibration back".

Run:  PYTHONPATH=. python benchmarks/tempering_bound.py --trunks DIR
          [--work benchmarks/results/lofo-active] [--families woven,knit,pile,nonwoven,mesh]
          [--layouts 600] [--out benchmarks/results/tempering-bound.tsv]

``plda-tempered`` (:mod:`robot.model.plda_tempered`) answers ``softmax(lambda log p(D | h))``
mixed over the learning rates ``lambda`` its trial's own sub-trials weigh. On the unseen
families its answers under Random's touch counts stay miscalibrated in some cells. Is that
the rate's choice, trial by trial, or the model? Here every rate of
:data:`~robot.model.plda_tempered.LEARNING_RATES` is tried as *the one rate of the whole
family* (at the spreads ``(tau, rho)`` the trial's likelihood chooses, as shipped), and the
rate with the best mean log score of the match and the rate with the lowest ECE are
reported, each chosen on the very layouts it is scored on: an oracle, which no learner
has. If even that rate leaves a family's ECE above a target, no rule that picks one rate a
family can meet it with this model; a rule picking a rate per trial could only do better
by knowing which trials need which.

The layouts are drawn as Random plays them, from each held-out family's replay data set
(embedded with the trunk that never saw the family, in its prior's coordinates, as
``bench_ceiling.py`` and ``touch_spread.py`` read it): 4 of its fabrics, the match at
random, one reference touch, one touch of each comparison and each further touch of the
budget on a comparison drawn at random; the touches are drawn without replacement from the
fabric's rendered touches (the reference's never among its comparison's).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from benchmarks._tsv import write_rows
from benchmarks.calibration import calibrated_ece, expected_calibration_error
from robot.model.plda import FabricPrior, _softmax
from robot.model.plda_tempered import LEARNING_RATES, fit_tempered

FIELDS = ["family", "budget", "layouts", "accuracy", "confidence", "ece", "ece_calibrated",
          "log_score", "rate_geometric_mean", "best_score_rate", "best_score_ece",
          "best_score_log_score", "best_score_confidence", "best_ece_rate", "best_ece",
          "best_ece_log_score", "best_ece_confidence"]
BUDGETS = (9, 15)
COMPARISONS = 4


@dataclass(frozen=True)
class Layout:
    """One Random trial's touches: per comparison its touches' rows, the reference's row."""

    comparisons: list[np.ndarray]
    reference: int
    match: int


def random_count_layouts(fabrics: np.ndarray, budget: int, layouts: int,
                         rng: np.random.Generator) -> list[Layout]:
    """``layouts`` trials of ``budget`` touches with Random's counts (module docstring): rows
    of ``fabrics`` (one fabric name per rendered touch).

    >>> fabrics = np.repeat(["a", "b", "c", "d", "e"], 10)
    >>> [t] = random_count_layouts(fabrics, 9, 1, np.random.default_rng(0))
    >>> sum(len(c) for c in t.comparisons) + 1, t.reference in t.comparisons[t.match]
    (9, False)
    """
    names = np.unique(fabrics)
    rows = {f: np.flatnonzero(fabrics == f) for f in names}
    out = []
    for _ in range(layouts):
        four = rng.choice(names, COMPARISONS, replace=False)
        match = int(rng.integers(COMPARISONS))
        counts = 1 + np.bincount(rng.integers(0, COMPARISONS, budget - 1 - COMPARISONS),
                                 minlength=COMPARISONS)
        comparisons, reference = [], -1
        for i, fabric in enumerate(four):
            picked = rng.choice(rows[fabric], counts[i] + (i == match), replace=False)
            if i == match:
                reference, picked = int(picked[-1]), picked[:-1]
            comparisons.append(picked)
        out.append(Layout(comparisons, reference, match))
    return out


def single_rate_posteriors(log_evidence: np.ndarray,
                           rates: np.ndarray = LEARNING_RATES) -> np.ndarray:
    """``softmax_h(lambda log p(D | h))`` for every trial and rate: ``[rates, trials, C]``
    from ``log_evidence [trials, C]``.

    >>> single_rate_posteriors(np.log([[1.0, 3.0]]), np.array([1.0, 0.0]))[:, 0].tolist()
    [[0.25, 0.75], [0.5, 0.5]]
    """
    return _softmax(np.asarray(rates)[:, None, None] * np.asarray(log_evidence)[None], axis=2)


def log_score(posterior: np.ndarray, match: np.ndarray) -> float:
    """The mean log posterior of the match (a proper score: higher is better)."""
    return float(np.mean(np.log(np.maximum(posterior[np.arange(len(match)), match], 1e-300))))


def single_rate_oracle(log_evidence: np.ndarray, match: np.ndarray,
                       rates: np.ndarray = LEARNING_RATES) -> dict:
    """The one rate of ``rates`` with the best mean log score of the match and the one with
    the lowest ECE over these trials (``log_evidence [trials, C]``, ``match [trials]``),
    each with its ECE, log score and mean confidence."""
    single = single_rate_posteriors(log_evidence, rates)
    ece = [expected_calibration_error(p.max(axis=1), p.argmax(axis=1) == match)
           for p in single]
    scores = [log_score(p, match) for p in single]
    out = {}
    for name, k in (("best_score", int(np.argmax(scores))), ("best_ece", int(np.argmin(ece)))):
        out[f"{name}_rate"] = float(rates[k])
        out["best_ece" if name == "best_ece" else f"{name}_ece"] = ece[k]
        out[f"{name}_log_score"] = scores[k]
        out[f"{name}_confidence"] = float(single[k].max(axis=1).mean())
    return out


def family_rows(family: str, y: np.ndarray, fabrics: np.ndarray, prior: FabricPrior,
                layouts: int, seed: int) -> list[dict]:
    """The rows of one family (one a budget): its touches ``y`` in ``prior``'s coordinates."""
    rows = []
    for budget in BUDGETS:
        trials = random_count_layouts(fabrics, budget, layouts,
                                      np.random.default_rng([seed, budget, 0x7E3B]))
        shipped, evidence, rates = [], [], []
        for t in trials:
            fit = fit_tempered(prior, [y[c] for c in t.comparisons], y[[t.reference]])
            shipped.append(fit.posterior)
            evidence.append(fit.log_evidence)
            rates.append(fit.rate_weights @ np.log(LEARNING_RATES))
        shipped, match = np.array(shipped), np.array([t.match for t in trials])
        conf, right = shipped.max(axis=1), shipped.argmax(axis=1) == match
        row = {"family": family, "budget": budget, "layouts": layouts,
               "accuracy": float(right.mean()), "confidence": float(conf.mean()),
               "ece": expected_calibration_error(conf, right),
               "ece_calibrated": calibrated_ece(conf), "log_score": log_score(shipped, match),
               "rate_geometric_mean": float(np.exp(np.mean(rates))),
               **single_rate_oracle(np.array(evidence), match)}
        rows.append({k: round(v, 4) if isinstance(v, float) else v for k, v in row.items()})
    return rows


def main() -> None:
    from benchmarks._held_out import held_out_parser, held_out_touches, positive_int

    parser = held_out_parser(__doc__.splitlines()[0], "benchmarks/results/tempering-bound.tsv")
    parser.add_argument("--layouts", type=positive_int, default=600)
    args = parser.parse_args()
    rows = []
    for family in args.families:
        y, fabrics, prior = held_out_touches(args.trunks, args.work, family, args.seed,
                                             "tempering_bound.py")
        for r in family_rows(family, y, fabrics, prior, args.layouts, args.seed):
            rows.append(r)
            print(f"{family:9s} @{r['budget']}: shipped ECE {r['ece']:.3f} (floor "
                  f"{r['ece_calibrated']:.3f}) log score {r['log_score']:.3f}; best-score rate "
                  f"{r['best_score_rate']:.3f}: ECE {r['best_score_ece']:.3f}, log score "
                  f"{r['best_score_log_score']:.3f}; lowest ECE {r['best_ece']:.3f} at rate "
                  f"{r['best_ece_rate']:.3f} (log score {r['best_ece_log_score']:.3f})",
                  flush=True)
    write_rows(args.out, FIELDS, rows)  # whole, once every family is measured


if __name__ == "__main__":
    main()
