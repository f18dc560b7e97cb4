"""Calibration of the match posterior: expected calibration error and reliability, per family.

Run:  PYTHONPATH=. python benchmarks/calibration.py TRIALS.tsv [TRIALS.tsv ...]
          [--representations tactile,plda] [--strategies random] [--bins 10]
          [--figure docs/img/plda-reliability.png] [--out CELLS.tsv] [--by-match-touches]

The trials files are ``bench_lofo_active.py --posteriors`` tables: each row the recorded
match posterior ``p_1..p_4`` of one trial at one budget. The answer is the posterior's
argmax and its *confidence* the posterior's maximum; a learner is calibrated when, of the
answers given with confidence ``c``, a fraction ``c`` is right. Per family, representation,
strategy and budget: the accuracy, the mean confidence, the expected calibration error
(:func:`expected_calibration_error`: ``bins`` equal-width bins of confidence, Naeini et al.
2015; Guo et al. 2017) and the mean log posterior of the match (a proper score). The
figure is a reliability diagram per family, the representations side by side.
``--by-match-touches`` adds accuracy and confidence by how many touches the match's
comparison had (:func:`by_match_touches`; trials with ``t_1..t_4``, ``bench_lofo_active.py
--touch-counts``).
"""

from __future__ import annotations

import argparse
import itertools
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

P = ["p_1", "p_2", "p_3", "p_4"]
LABELS = {"tactile": "MC dropout", "plda": "plda"}


def expected_calibration_error(confidence: np.ndarray, correct: np.ndarray,
                               bins: int = 10) -> float:
    """``sum_b (n_b / N) |accuracy_b - confidence_b|`` over equal-width bins of confidence.

    Examples
    --------
    >>> # 4 answers at 0.9 confidence, 3 right: |0.75 - 0.9| = 0.15; 2 at 0.3, 1 right: 0.2
    >>> round(expected_calibration_error(np.array([.9, .9, .9, .9, .3, .3]),
    ...                                  np.array([1, 1, 1, 0, 1, 0])), 4)
    0.1667
    """
    confidence = np.asarray(confidence, dtype=np.float64)
    correct = np.asarray(correct, dtype=np.float64)
    index = np.minimum((confidence * bins).astype(int), bins - 1)
    total = 0.0
    for b in np.unique(index):
        inside = index == b
        total += inside.mean() * abs(correct[inside].mean() - confidence[inside].mean())
    return float(total)


def calibrated_ece(confidence: np.ndarray, bins: int = 10, draws: int = 2000,
                   seed: int = 0) -> float:
    """The mean ECE of a *perfectly calibrated* learner giving these confidences: each
    answer right with probability its confidence, ``draws`` simulations. A finite set of
    answers shows this much ECE by chance alone (about 0.02 for 100 answers at 0.9).

    >>> round(calibrated_ece(np.full(100, 0.9)), 2)  # E|mean of 100 Bernoulli(0.9) - 0.9|
    0.02
    """
    confidence = np.asarray(confidence, dtype=np.float64)
    rng = np.random.default_rng([seed, 0xECE])
    right = rng.random((draws, len(confidence))) < confidence
    return float(np.mean([expected_calibration_error(confidence, r, bins) for r in right]))


def with_confidence(trials: pd.DataFrame) -> pd.DataFrame:
    """The trials with ``match`` (the match's position, 0-3), ``confidence`` (max
    posterior), ``answer_right`` (its argmax is the match) and ``p_match`` (the posterior of
    the match)."""
    missing = [c for c in P if c not in trials]
    if missing:
        raise SystemExit("the trials have no posterior columns (bench_lofo_active.py "
                         "--posteriors)")
    p = trials[P].to_numpy(dtype=np.float64)
    p = p / p.sum(axis=1, keepdims=True)
    match = np.array([c.split(",").index(r) for c, r in zip(trials["comparisons"],
                                                            trials["reference"], strict=True)])
    out = trials.copy()
    out["match"] = match
    out["confidence"] = p.max(axis=1)
    out["answer_right"] = (p.argmax(axis=1) == match).astype(float)
    out["p_match"] = p[np.arange(len(p)), match]
    return out


def calibration_cells(trials: pd.DataFrame, bins: int = 10) -> pd.DataFrame:
    """Per family (and all families pooled), representation, strategy and budget."""
    trials = with_confidence(trials)
    rows = []
    pooled = trials.assign(family="all")
    for (family, rep, strategy, budget), g in pd.concat([trials, pooled]).groupby(
            ["family", "representation", "strategy", "budget"], sort=False):
        rows.append({"family": family, "representation": rep, "strategy": strategy,
                     "budget": int(budget), "trials": len(g),
                     "accuracy": float(g["answer_right"].mean()),
                     "confidence": float(g["confidence"].mean()),
                     "ece": expected_calibration_error(g["confidence"], g["answer_right"], bins),
                     "ece_calibrated": calibrated_ece(g["confidence"], bins, draws=500),
                     "log_score": float(np.log(np.maximum(g["p_match"], 1e-12)).mean())})
    return pd.DataFrame(rows)


COUNT_COLUMNS = ["t_1", "t_2", "t_3", "t_4"]
TOUCH_BUCKETS = (1, 2, 3, 4)
"""How many touches the match's comparison had: 1, 2, 3, and 4 or more (the last)."""


def by_match_touches(trials: pd.DataFrame, bins: int = 10) -> pd.DataFrame:
    """Per representation, strategy, budget and the number of touches the *match's*
    comparison had (:data:`TOUCH_BUCKETS`, all families pooled): the trials, their share,
    accuracy, mean confidence and ECE.

    A learner cannot know which comparison is the match, so a calibrated one may be right
    less often when the match was touched once, but then its confidence must fall with it.
    The trials need the ``t_1..t_4`` columns (``bench_lofo_active.py --touch-counts``).

    Examples
    --------
    >>> rows = pd.DataFrame({"family": "f", "representation": "r", "strategy": "s",
    ...     "budget": 9, "reference": ["a", "b"], "comparisons": ["a,b,c,d", "a,b,c,d"],
    ...     "p_1": [.7, .1], "p_2": [.1, .1], "p_3": [.1, .7], "p_4": [.1, .1],
    ...     "t_1": [1, 3], "t_2": [1, 3], "t_3": [3, 1], "t_4": [3, 1]})
    >>> cells = by_match_touches(rows)
    >>> cells["match_touches"].tolist(), cells["accuracy"].tolist()
    ([1, 3], [1.0, 0.0])
    >>> cells["confidence"].round(2).tolist()
    [0.7, 0.7]
    """
    missing = [c for c in COUNT_COLUMNS if c not in trials]
    if missing:
        raise SystemExit("the trials have no touch-count columns (bench_lofo_active.py "
                         "--touch-counts)")
    trials = with_confidence(trials)
    counts = trials[COUNT_COLUMNS].to_numpy(dtype=int)
    own = counts[np.arange(len(counts)), trials["match"].to_numpy()]
    trials = trials.assign(match_touches=np.minimum(own, TOUCH_BUCKETS[-1]))
    rows = []
    for (rep, strategy, budget), cell in trials.groupby(
            ["representation", "strategy", "budget"], sort=False):
        for touches, g in cell.groupby("match_touches"):
            rows.append({"representation": rep, "strategy": strategy, "budget": int(budget),
                         "match_touches": int(touches), "trials": len(g),
                         "share": len(g) / len(cell),
                         "accuracy": float(g["answer_right"].mean()),
                         "confidence": float(g["confidence"].mean()),
                         "ece": expected_calibration_error(g["confidence"], g["answer_right"],
                                                           bins)})
    return pd.DataFrame(rows)


def match_touches_table(cells: pd.DataFrame, representations: list[str], strategy: str,
                        budgets: list[int]) -> str:
    """Markdown: a row per touch count of the match's comparison, per budget and
    representation its accuracy / mean confidence (trials)."""
    index = cells.set_index(["representation", "strategy", "budget", "match_touches"])

    def text(touches: int, r: str, b: int) -> str | None:
        if (r, strategy, b, touches) not in index.index:
            return None
        c = index.loc[(r, strategy, b, touches)]
        return f"{c['accuracy']:.2f} / {c['confidence']:.2f} (n={int(c['trials'])})"

    rows = [(t, "once" if t == 1 else f"{t}+ times" if t == TOUCH_BUCKETS[-1] else f"{t} times")
            for t in TOUCH_BUCKETS]
    return _budget_grid("match's comparison touched", rows, representations, budgets, text)


def _budget_grid(first: str, rows: list[tuple[Any, str]], representations: list[str],
                 budgets: list[int], text: Callable[[Any, str, int], str | None]) -> str:
    """A markdown table: a row per ``(key, label)`` of ``rows``, a column per budget and
    representation, each cell ``text(key, representation, budget)`` (``–`` where None)."""
    header = [first] + [f"{LABELS.get(r, r)} @{b}" for b in budgets for r in representations]
    lines = ["| " + " | ".join(header) + " |", "|" + " --- |" * len(header)]
    for key, label in rows:
        cells = [text(key, r, b) or "–" for b in budgets for r in representations]
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


ROUNDING_FLOOR = 5e-7
"""The trials tables keep ``p_*`` to 6 decimals: a recorded 0 is a posterior below half a
unit of the last decimal, and is read as that (its logarithm would otherwise be -inf, and
one confident wrong answer would decide a fitted temperature)."""


def temper(posteriors: np.ndarray, temperature: float) -> np.ndarray:
    """Temperature scaling (Guo et al. 2017): ``p_i^(1/T) / sum_j p_j^(1/T)``, rows of
    ``posteriors`` (each at least :data:`ROUNDING_FLOOR`). ``T > 1`` widens, ``T < 1``
    sharpens; the argmax, so the accuracy, stays.

    >>> temper(np.array([[0.8, 0.2]]), 2.0).round(3).tolist()   # sqrt(.8), sqrt(.2), normed
    [[0.667, 0.333]]
    """
    logs = np.log(np.maximum(np.asarray(posteriors, dtype=np.float64),
                             ROUNDING_FLOOR)) / temperature
    logs -= logs.max(axis=1, keepdims=True)
    z = np.exp(logs)
    return z / z.sum(axis=1, keepdims=True)


def fit_temperature(posteriors: np.ndarray, match: np.ndarray) -> float:
    """The ``T`` in [0.1, 50] that maximises the mean log posterior of the match after
    :func:`temper` (a proper score: it fits calibration, not accuracy)."""
    from scipy.optimize import minimize_scalar

    rows = np.arange(len(match))

    def loss(log_t: float) -> float:
        tempered = temper(posteriors, math.exp(log_t))
        return -float(np.log(tempered[rows, match]).mean())

    return math.exp(minimize_scalar(loss, bounds=(math.log(0.1), math.log(50.0)),
                                    method="bounded", options={"xatol": 1e-4}).x)


def cross_fitted_temperature(trials: pd.DataFrame, bins: int = 10) -> pd.DataFrame:
    """Temperature scaling as a learner could use it on a family it has never seen: per
    representation, strategy and budget, each family's ``T`` fitted on the *other*
    families' trials (:func:`fit_temperature`), then its ECE before and after.

    Returns one row per family and cell: ``temperature``, ``trials``, ``accuracy``
    (unchanged by ``T``), ``ece`` (``T = 1``), ``ece_tempered`` and ``confidence_tempered``.
    """
    trials = with_confidence(trials)
    rows = []
    for (rep, strategy, budget), cell in trials.groupby(
            ["representation", "strategy", "budget"], sort=False):
        p = cell[P].to_numpy(dtype=np.float64)
        p = p / p.sum(axis=1, keepdims=True)
        match = cell["match"].to_numpy()
        families = cell["family"].to_numpy()
        for family in dict.fromkeys(families.tolist()):
            own, others = families == family, families != family
            if not others.any():
                continue
            t = fit_temperature(p[others], match[others])
            tempered = temper(p[own], t)
            right = (tempered.argmax(axis=1) == match[own]).astype(float)
            rows.append({"family": family, "representation": rep, "strategy": strategy,
                         "budget": int(budget), "trials": int(own.sum()), "temperature": t,
                         "accuracy": float(right.mean()),
                         "ece": expected_calibration_error(p[own].max(axis=1), right, bins),
                         "ece_tempered": expected_calibration_error(tempered.max(axis=1),
                                                                    right, bins),
                         "confidence_tempered": float(tempered.max(axis=1).mean())})
    return pd.DataFrame(rows)


FAMILY_ORDER = ("woven", "knit", "pile", "nonwoven", "mesh", "all")


def calibration_table(cells: pd.DataFrame, representations: list[str], strategy: str,
                      budgets: list[int]) -> str:
    """Markdown: a row per family, per budget and representation its ECE (accuracy / mean
    confidence, trials)."""
    index = cells.set_index(["family", "representation", "strategy", "budget"])

    def text(family: str, r: str, b: int) -> str | None:
        if (family, r, strategy, b) not in index.index:
            return None
        c = index.loc[(family, r, strategy, b)]
        return (f"{c['ece']:.3f} ({c['accuracy']:.2f} / {c['confidence']:.2f}, "
                f"n={int(c['trials'])})")

    rows = [(f, "all families pooled" if f == "all" else f)
            for f in FAMILY_ORDER if f in set(cells["family"])]
    return _budget_grid("held-out family", rows, representations, budgets, text)


def reliability_figure(trials: pd.DataFrame, representations: list[str], strategy: str,
                       path: Path, bins: int = 10) -> None:
    """A reliability diagram per family (all budgets of ``strategy``): accuracy against
    confidence per bin, each representation a line, the diagonal perfect calibration."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    trials = with_confidence(trials[trials["strategy"] == strategy])
    families = [f for f in FAMILY_ORDER if f in set(trials["family"])] + ["all"]
    fig, axes = plt.subplots(1, len(families), figsize=(2.3 * len(families), 2.6),
                             sharey=True)
    for ax, family in zip(axes, families, strict=True):
        part = trials if family == "all" else trials[trials["family"] == family]
        ax.plot([0.25, 1], [0.25, 1], color="0.7", lw=0.8)
        for rep, marker in zip(representations, itertools.cycle("os^Dv"), strict=False):
            g = part[part["representation"] == rep]
            index = np.minimum((g["confidence"] * bins).astype(int), bins - 1)
            table = g.groupby(index).agg(c=("confidence", "mean"), a=("answer_right", "mean"),
                                         n=("confidence", "size"))
            table = table[table["n"] >= 5]
            ece = expected_calibration_error(g["confidence"], g["answer_right"], bins)
            ax.plot(table["c"], table["a"], marker=marker, ms=3, lw=1,
                    label=f"{LABELS.get(rep, rep)} (ECE {ece:.3f})")
        ax.set_title("all families" if family == "all" else family, fontsize=9)
        ax.set_xlim(0.2, 1.02)
        ax.set_ylim(0.0, 1.02)
        ax.set_xlabel("confidence", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.legend(fontsize=6, loc="upper left")
    axes[0].set_ylabel("accuracy", fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=150, metadata={"Software": None})
    plt.close(fig)


def main() -> None:
    from benchmarks.lofo_table import read_trials

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("trials_files", nargs="+", type=Path)
    parser.add_argument("--representations", default="tactile,plda")
    parser.add_argument("--strategy", default="random")
    parser.add_argument("--bins", type=int, default=10)
    parser.add_argument("--figure", type=Path)
    parser.add_argument("--out", type=Path)
    parser.add_argument("--by-match-touches", action="store_true",
                        help="accuracy and confidence by the match's touches (needs t_1..t_4)")
    args = parser.parse_args()
    trials = read_trials(args.trials_files)
    reps = args.representations.split(",")
    trials = trials[trials["representation"].isin(reps)]
    cells = calibration_cells(trials, args.bins)
    budgets = sorted(set(cells["budget"]))
    print(calibration_table(cells, reps, args.strategy, budgets))
    if args.by_match_touches:
        print()
        print(match_touches_table(by_match_touches(trials, args.bins), reps, args.strategy,
                                  budgets))
    if args.figure:
        reliability_figure(trials, reps, args.strategy, args.figure, args.bins)
        print(f"-> {args.figure}")
    if args.out:
        cells.to_csv(args.out, sep="\t", index=False, float_format="%.4f")


if __name__ == "__main__":
    main()
