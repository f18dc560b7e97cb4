"""A few-shot probe of a representation: the study's task without the active part.

A trunk is only as good as what a handful of touches per comparison lets a
simple rule tell apart. :func:`probe_accuracy` plays the study's task on touch
features: four comparison fabrics, ``shots`` touches of each, one touch of the
reference (one of the four, never a touch used as a comparison touch), and the
nearest centroid (cosine similarity) names the match. Features are first z-scored
over all the touches given (as batch norm calibrated on a lab's touches would
standardise them); z-scoring within a trial's five touches would instead blow up
the dimensions that carry nothing in that trial to unit variance. ``shots=1`` corresponds to
YOTO's five touches, ``shots=2`` to nine touches spread evenly.

The same layouts and touches (drawn from ``seed``) are used for every
representation given the same features' rows, so two representations are
compared on the same trials (paired).

The trials reuse a finite pool of touches of a finite set of fabrics, so they are
not independent evidence: the standard error is a jackknife over fabrics (each
fabric left out in turn with every trial it takes part in), not the binomial SE of
independent trials, which would understate the uncertainty.

Examples
--------
>>> import numpy as np
>>> rng = np.random.default_rng(0)
>>> fabrics = np.repeat(np.arange(6), 5)
>>> features = np.eye(6)[fabrics] + 0.1 * rng.standard_normal((30, 6))
>>> probe_accuracy(features, fabrics, shots=1, trials=50, seed=0)["accuracy"].item()
1.0
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

__all__ = ["fabric_jackknife_se", "fabric_jackknife_variance", "paired_fabric_test",
           "probe_accuracy", "probe_trials"]


def fabric_jackknife_variance(hits: Sequence[float], involved: Sequence[set]
                              ) -> tuple[float, float]:
    """``(V, s^2 / N)``: :func:`fabric_jackknife_se`'s variance before its floor, and the floor.

    ``V`` may be below the floor, or negative, where the trials' noise swamps the
    fabrics' part: a sum of several such variances is floored once, after summing.
    """
    hits = np.asarray(hits, dtype=np.float64)
    n = len(hits)
    names = sorted({name for trial in involved for name in trial})
    k = len(names)
    kept = np.array([[name not in trial for trial in involved] for name in names])
    leave_out = np.array([hits[row].mean() for row in kept])  # exact when all hits agree
    weights = kept / kept.sum(axis=1, keepdims=True)
    jackknife = (k - 1) / k * np.sum((leave_out - leave_out.mean()) ** 2)
    surplus = (k - 1) / k * np.sum((weights - weights.mean(axis=0)) ** 2) - 1 / n
    noise = hits.var(ddof=1) if n > 1 else 0.0
    return float(jackknife - surplus * noise), float(noise / n)


def fabric_jackknife_se(hits: Sequence[float], involved: Sequence[set]) -> float:
    """Standard error over fabrics of the mean of ``hits``: the jackknife, less its trial noise.

    Each fabric is left out in turn with every trial it takes part in
    (``involved[t]``: the fabrics of trial ``t``), giving ``k`` leave-out means
    ``mean_-f = w_f . hits`` (``w_f``: weight ``1 / N_f`` on the ``N_f`` trials without
    ``f``). The jackknife ``V_J = (k - 1) / k * sum_f (mean_-f - mean(mean_-f))^2``
    measures how the mean moves with the fabrics, so it carries to other fabrics of
    the family, but when a trial holds ``r`` of the ``k`` fabrics, leaving one out drops
    ``r / k`` of the trials (half, for 4 of 8), and the trials' own noise then enters
    ``V_J`` inflated: by ``G N`` where ``G = (k - 1) / k * sum_f ||w_f - mean_f w_f||^2``
    (``G = 1 / N`` for the ordinary jackknife, one trial per unit; about
    ``(k - 1) r / ((k - r) N)``, 7 / N for 4 of 8 fabrics). The SE removes that
    surplus, ``V = V_J - (G - 1 / N) s^2`` with ``s^2`` the trials' variance, and is
    never below the binomial-like ``s / sqrt(N)`` of independent trials.

    Use it when trials share a finite set of fabrics: they are then not independent
    evidence, and the SE of independent trials would understate the uncertainty.

    Examples
    --------
    >>> round(fabric_jackknife_se([1, 0, 1], [{"a", "b"}, {"b", "c"}, {"a", "c"}]), 4)
    0.3333
    """
    variance, floor = fabric_jackknife_variance(hits, involved)
    return float(np.sqrt(max(variance, floor)))


def paired_fabric_test(differences: Sequence[float], involved: Sequence[set],
                       groups: Sequence[str]) -> dict[str, float]:
    """Test a paired difference of trials that share fabrics, over groups of fabrics.

    ``differences[t]`` is ``a_t - b_t`` on trial ``t`` (two strategies on one layout
    with one seed: ``-1``, ``0`` or ``1``); ``involved[t]`` its fabrics; ``groups[t]``
    its group (the held-out family, whose fabrics no other group shares). Per group
    ``g``: the mean difference ``d_g`` and its variance ``V_g``
    (:func:`fabric_jackknife_variance`, over the group's ``k_g`` fabrics). Over the ``G``
    groups (weighted alike, as a table's mean of families is): ``D = mean_g d_g`` and
    ``SE = sqrt(max(sum_g V_g, sum_g s_g^2 / N_g)) / G`` (floored once, on the sum: never
    below the SE of independent trials), ``t = D / SE`` on the Welch-Satterthwaite
    degrees of freedom ``df = (sum_g V_g)^2 / sum_g (V_g^2 / (k_g - 1))``; ``p`` is
    two-sided. McNemar's exact test on the same pairs is a test for these fabrics; this
    one lets the difference vary with the fabrics, so it asks whether the difference
    carries to other fabrics of the groups.

    Examples
    --------
    >>> r = paired_fabric_test([1, 0, 1, 0, 0, -1],
    ...                        [{"a", "b"}, {"b", "c"}, {"a", "c"},
    ...                         {"x", "y"}, {"y", "z"}, {"x", "z"}],
    ...                        ["A", "A", "A", "B", "B", "B"])
    >>> round(r["difference"], 4), round(r["se"], 4), round(r["df"], 2), round(r["t"], 4)
    (0.1667, 0.2357, 4.0, 0.7071)
    """
    from scipy.stats import t as student_t

    differences = np.asarray(differences, dtype=np.float64)
    groups = np.asarray(groups)
    means, variances, floors, dfs = [], [], [], []
    for g in dict.fromkeys(groups.tolist()):
        rows = np.flatnonzero(groups == g)
        fabrics = [involved[i] for i in rows]
        variance, floor = fabric_jackknife_variance(differences[rows], fabrics)
        means.append(differences[rows].mean())
        variances.append(variance)
        floors.append(floor)
        dfs.append(len({name for trial in fabrics for name in trial}) - 1)
    variances = np.asarray(variances)
    total = max(float(variances.sum()), float(np.sum(floors)))
    diff = float(np.mean(means))
    se = float(np.sqrt(total) / len(means))
    denominator = float(np.sum(variances ** 2 / np.asarray(dfs)))
    df = float(total ** 2 / denominator) if denominator > 0 else np.inf
    t = diff / se if se > 0 else (0.0 if diff == 0 else np.copysign(np.inf, diff))
    p = float(2 * student_t.sf(abs(t), df))  # df = inf: the normal
    return {"difference": diff, "se": se, "df": df, "t": float(t), "p": p,
            "groups": len(means), "trials": len(differences)}


def probe_trials(fabrics: Sequence, shots: int, trials: int, seed: int
                 ) -> list[tuple[np.ndarray, np.ndarray, int]]:
    """Random probe trials: ``(comparison rows [4, shots], reference row, match index)``.

    Fabrics need ``shots + 1`` touches to be a match and ``shots`` to be a comparison;
    a layout draws four distinct fabrics that have them.
    """
    fabrics = np.asarray(fabrics)
    names = np.unique(fabrics)
    rows = {name: np.flatnonzero(fabrics == name) for name in names}
    can_match = [n for n in names if len(rows[n]) >= shots + 1]
    if len(names) < 4 or not can_match:
        raise ValueError(f"a probe with {shots} shot(s) needs 4 fabrics with {shots} touches "
                         f"and one with {shots + 1}")
    rng = np.random.default_rng([int(seed), int(shots), 0x9B0E])
    out = []
    for _ in range(trials):
        match = can_match[rng.integers(len(can_match))]
        others = [n for n in names if n != match and len(rows[n]) >= shots]
        chosen = [*rng.choice(others, size=3, replace=False), match]
        order = rng.permutation(4)
        layout = [chosen[i] for i in order]
        comparison = np.array([rng.choice(rows[n], size=shots, replace=False) for n in layout])
        position = layout.index(match)
        spare = np.setdiff1d(rows[match], comparison[position])
        out.append((comparison, int(rng.choice(spare)), position))
    return out


def probe_accuracy(features: np.ndarray, fabrics: Sequence, *, shots: int = 1,
                   trials: int = 200, seed: int = 0) -> pd.DataFrame:
    """Accuracy of the nearest-centroid rule on random 4-way trials.

    Parameters
    ----------
    features
        ``[n, d]``, one row per touch.
    fabrics
        The fabric of each row.
    shots
        Touches per comparison fabric.
    trials
        Random layouts.
    seed
        Seeds the layouts and the touches drawn.

    Returns
    -------
    pandas.DataFrame
        One row: ``shots``, ``trials``, ``fabrics`` (distinct fabrics in the trials),
        ``correct``, ``accuracy``, ``se`` (jackknife over fabrics).
    """
    features = np.asarray(features, dtype=np.float64)
    fabrics = np.asarray(fabrics)
    z = (features - features.mean(axis=0)) / (features.std(axis=0) + 1e-9)
    plan = probe_trials(fabrics, shots, trials, seed)
    hits = np.zeros(len(plan))
    involved = []
    for t, (comparison, reference, match) in enumerate(plan):
        centroids = z[comparison].mean(axis=1)
        centroids /= np.linalg.norm(centroids, axis=1, keepdims=True) + 1e-12
        ref = z[reference] / (np.linalg.norm(z[reference]) + 1e-12)
        hits[t] = float(np.argmax(centroids @ ref) == match)
        involved.append(set(fabrics[comparison[:, 0]].tolist()))
    se = fabric_jackknife_se(hits, involved)
    k = len({name for trial in involved for name in trial})
    return pd.DataFrame([{"shots": shots, "trials": len(plan), "fabrics": k,
                          "correct": int(hits.sum()), "accuracy": float(hits.mean()),
                          "se": se}])
