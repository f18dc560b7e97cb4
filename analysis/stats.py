"""Statistics: humans against each strategy on the same trials, and strategies against each other.

The tests themselves come from scipy (McNemar: the exact binomial test of the
discordant pairs, as ``statsmodels``' ``mcnemar(exact=True)``), pingouin ≥ 0.7
(Cochran's Q, paired t-test, Wilcoxon); this module only pairs the trials. pingouin 0.7
names its p-value column ``p_val`` (``p-val`` before) and the Wilcoxon
statistic ``W_val``; the columns here are named independently of that.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy.stats import binomtest, chi2

from analysis.groups import HUMANS, first_appearance, group_order, is_participant

__all__ = ["cochran_strategies", "mcnemar_test", "mcnemar_vs_humans", "paired_participants"]


def mcnemar_test(table: np.ndarray | list[list[int]]) -> dict[str, float]:
    """Exact and continuity-corrected McNemar tests of a 2 × 2 paired table.

    Parameters
    ----------
    table : array_like, shape (2, 2)
        ``[[both correct, only first correct], [only second correct, both wrong]]``.

    Returns
    -------
    dict
        ``p_exact`` (two-sided binomial test of the discordant pairs ``b`` of
        ``b + c`` against 1/2), ``chi2`` (:math:`(|b-c|-1)^2/(b+c)`) and ``p_chi2``.

    Examples
    --------
    >>> r = mcnemar_test([[20, 40], [8, 12]])
    >>> round(r["chi2"], 4), float(f"{r['p_exact']:.4g}")
    (20.0208, 3.305e-06)
    """
    table = np.asarray(table, dtype=np.int64)
    if table[0, 1] + table[1, 0] == 0:
        return {"p_exact": 1.0, "chi2": 0.0, "p_chi2": 1.0}
    b, c = int(table[0, 1]), int(table[1, 0])
    exact = binomtest(b, b + c, 0.5, alternative="two-sided").pvalue
    statistic = (abs(b - c) - 1) ** 2 / (b + c)
    return {"p_exact": float(exact), "chi2": float(statistic),
            "p_chi2": float(chi2.sf(statistic, df=1))}


def _paired(trials: pd.DataFrame) -> pd.DataFrame:
    """Each matched robot trial next to its participant's trial (same participant, design
    trial); ``versus`` is the participant's group (humans or simulated participants)."""
    keys = ["participant", "design_trial"]
    has_design = trials["design_trial"].notna()
    human = trials[is_participant(trials) & has_design]
    if "group" in human:
        human = human.assign(versus=human["group"].astype(object))
    else:
        human = human.assign(versus=HUMANS)
    robot = trials[(trials["agent_kind"] == "robot") & trials["matched_to"].notna() & has_design]
    lhs = human[[*keys, "versus", "correct"]].astype(
        {"participant": object, "design_trial": object})
    rhs = robot[[*keys, "group", "correct"]].astype(
        {"participant": object, "design_trial": object, "group": object})
    return lhs.merge(rhs, on=keys, suffixes=("_human", "_robot"))


def _versus_groups(pairs: pd.DataFrame, trials: pd.DataFrame,
                   order: Sequence[str] | None) -> list[tuple[str, str]]:
    known = first_appearance(trials["group"]) if order is None else order
    versus = group_order(pairs["versus"].astype(str).unique().tolist(), known)
    return [(v, g) for v in versus
            for g in group_order(pairs.loc[pairs["versus"] == v, "group"].astype(str)
                                 .unique().tolist(), known)]


def mcnemar_vs_humans(trials: pd.DataFrame, order: Sequence[str] | None = None
                      ) -> pd.DataFrame:
    """Exact McNemar test of each strategy against the humans on the same trials.

    A robot trial matched to participant ``p`` is paired with ``p``'s trial of
    the same design trial. Returns one row per participant group (``versus``:
    ``humans``, or ``simulated`` for simulated participants) and strategy
    (``group``): ``n_pairs``,
    ``both_correct``, ``human_only``, ``robot_only``, ``both_wrong``,
    ``p_exact``, ``chi2`` and ``p_chi2`` (see :func:`mcnemar_test`); ``order`` as in
    :func:`analysis.accuracy.accuracy`.

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"agent_kind": ["human", "robot"], "participant": ["01", "01"],
    ...     "design_trial": [1, 1], "matched_to": pd.array([pd.NA, "01"], dtype="string"),
    ...     "group": ["humans", "variance"], "correct": [0, 1]})
    >>> mcnemar_vs_humans(t)[["versus", "group", "robot_only", "p_exact"]].values.tolist()
    [['humans', 'variance', 1, 1.0]]
    """
    pairs = _paired(trials)
    rows = []
    for versus, group in _versus_groups(pairs, trials, order):
        part = pairs[(pairs["group"] == group) & (pairs["versus"] == versus)]
        h = part["correct_human"].to_numpy(np.int64)
        r = part["correct_robot"].to_numpy(np.int64)
        table = np.array([[np.sum((h == 1) & (r == 1)), np.sum((h == 1) & (r == 0))],
                          [np.sum((h == 0) & (r == 1)), np.sum((h == 0) & (r == 0))]])
        rows.append({"versus": versus, "group": group, "n_pairs": len(part),
                     "both_correct": int(table[0, 0]),
                     "human_only": int(table[0, 1]), "robot_only": int(table[1, 0]),
                     "both_wrong": int(table[1, 1]), **mcnemar_test(table)})
    columns = ["versus", "group", "n_pairs", "both_correct", "human_only", "robot_only",
               "both_wrong", "p_exact", "chi2", "p_chi2"]
    return pd.DataFrame(rows, columns=columns)


def cochran_strategies(trials: pd.DataFrame) -> pd.DataFrame:
    """Cochran's Q across robot strategies on the trials every strategy did.

    A subject is a (participant matched to, design trial) pair (design trial
    alone for unmatched runs); subjects that some strategy lacks, or has more
    than once, are left out. Returns one row: ``n_strategies``, ``n_trials``,
    ``Q``, ``dof``, ``p_val`` (from ``pingouin.cochran``); empty with fewer than
    two strategies.
    """
    import pingouin as pg

    columns = ["n_strategies", "n_trials", "Q", "dof", "p_val"]
    robot = trials[(trials["agent_kind"] == "robot") & trials["design_trial"].notna()]
    robot = robot.assign(
        subject=robot["participant"].astype(object).where(robot["participant"].notna(), "")
        + "|" + robot["design_trial"].astype(object).astype(str),
        group=robot["group"].astype(str), correct=robot["correct"].astype(np.int64))
    counts = robot.groupby(["subject", "group"]).size().unstack(fill_value=0)
    if counts.shape[1] < 2:
        return pd.DataFrame(columns=columns)
    complete = counts.index[(counts == 1).all(axis=1)]
    data = robot[robot["subject"].isin(complete)][["subject", "group", "correct"]]
    if len(complete) < 2:
        return pd.DataFrame(columns=columns)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        result = pg.cochran(data=data, dv="correct", within="group", subject="subject")
    return pd.DataFrame([{"n_strategies": counts.shape[1], "n_trials": len(complete),
                          "Q": _value(result, "Q"), "dof": int(_value(result, "dof")),
                          "p_val": _value(result, "p_unc", "p-unc")}],
                        columns=columns)


def paired_participants(trials: pd.DataFrame, order: Sequence[str] | None = None
                        ) -> pd.DataFrame:
    """Paired t-test and Wilcoxon test of participants' accuracy against each strategy's.

    For each strategy, each participant's accuracy is paired with the
    strategy's accuracy on the trials matched to that participant (both over
    the design trials they share). Returns one row per participant group
    (``versus``) and strategy (``group``): ``n``,
    ``mean_human``, ``mean_robot``, ``T``, ``dof``, ``p_t``, ``cohen_d`` (from
    ``pingouin.ttest(paired=True)``), ``W`` and ``p_w`` (from
    ``pingouin.wilcoxon``; NaN when every difference is 0). Like R's
    ``wilcox.test(paired = TRUE)``, the Wilcoxon p-value is exact below 50
    participants without tied or zero differences, and otherwise the normal
    approximation with continuity correction (zero differences dropped). ``order`` as in
    :func:`analysis.accuracy.accuracy`.
    """
    import pingouin as pg

    columns = ["versus", "group", "n", "mean_human", "mean_robot", "T", "dof", "p_t",
               "cohen_d", "W", "p_w"]
    pairs = _paired(trials)
    rows = []
    for versus, group in _versus_groups(pairs, trials, order):
        part = pairs[(pairs["group"] == group) & (pairs["versus"] == versus)]
        acc = part.groupby("participant", sort=True)[["correct_human", "correct_robot"]].mean()
        x = acc["correct_human"].to_numpy(np.float64)
        y = acc["correct_robot"].to_numpy(np.float64)
        row = {"versus": versus, "group": group, "n": len(acc), "mean_human": x.mean(),
               "mean_robot": y.mean(),
               "T": np.nan, "dof": np.nan, "p_t": np.nan, "cohen_d": np.nan, "W": np.nan,
               "p_w": np.nan}
        if len(acc) >= 2 and np.any(x != y):
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                t = pg.ttest(x, y, paired=True)
                row.update(T=_value(t, "T"), dof=_value(t, "dof"),
                           p_t=_value(t, "p_val", "p-val"),
                           cohen_d=_value(t, "cohen_d", "cohen-d"))
                w = pg.wilcoxon(x, y, **_wilcoxon_method(x - y))
                row.update(W=_value(w, "W_val", "W-val"), p_w=_value(w, "p_val", "p-val"))
        rows.append(row)
    return pd.DataFrame(rows, columns=columns)


def _wilcoxon_method(diff: np.ndarray) -> dict[str, object]:
    """R's ``wilcox.test`` choice: exact below 50 pairs without ties or zeros, else the
    normal approximation with continuity correction (scipy would run a permutation test)."""
    nonzero = np.abs(diff[diff != 0])
    ties = len(np.unique(nonzero)) < len(nonzero) or len(nonzero) < len(diff)
    if len(nonzero) < 50 and not ties:
        return {"method": "exact"}
    return {"method": "approx", "correction": True}


def _value(frame: pd.DataFrame, *names: str) -> float:
    """The first of ``names`` that ``frame`` has (pingouin renamed columns in 0.7)."""
    for name in names:
        if name in frame.columns:
            return float(frame[name].iloc[0])
    raise KeyError(f"none of {names} in {list(frame.columns)}")
