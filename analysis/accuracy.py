"""Accuracy: per agent, per group, per participant and per fabric, and the confusions.

A group's accuracy is the mean of its agents' accuracies (mean of ``correct``
per unit) ± the SD across those units, with a t interval over those units (the
independent ones: a participant's 32 trials are one participant), and, for
reading, the Wilson interval of the pooled trials and an exact binomial test
against chance (the paper's Tables I and II). Per reference fabric it is pooled
over trials, and the confusion matrix says which fabric was chosen instead.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy.stats import binomtest
from scipy.stats import t as t_dist

from analysis.groups import first_appearance, group_order
from protocols.records import COMPARISONS

__all__ = [
    "accuracy",
    "binomial_test",
    "chosen_fabric",
    "confusion_matrix",
    "fabric_accuracy",
    "participant_accuracy",
    "unit_interval",
    "wilson_ci",
]


def wilson_ci(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a proportion ``k / n``.

    Parameters
    ----------
    k, n : int
        Successes and trials (``n > 0``).
    confidence : float
        Coverage of the interval.

    Returns
    -------
    (low, high) : tuple of float

    Notes
    -----
    :math:`\\frac{\\hat p + z^2/2n \\pm z\\sqrt{\\hat p(1-\\hat p)/n + z^2/4n^2}}{1 + z^2/n}`,
    computed by ``scipy.stats.binomtest(k, n).proportion_ci(method="wilson")``.

    Examples
    --------
    >>> [round(x, 6) for x in wilson_ci(18, 20)]
    [0.698966, 0.972134]
    """
    ci = binomtest(int(k), int(n)).proportion_ci(confidence_level=confidence, method="wilson")
    return float(ci.low), float(ci.high)


def unit_interval(mean: float, sd: float, n: int, confidence: float = 0.95
                  ) -> tuple[float, float]:
    """t interval of a mean over ``n`` independent units: ``mean ± t(n − 1) · sd / √n``.

    Clipped to [0, 1] (an accuracy); NaN for fewer than two units.

    Examples
    --------
    >>> [round(v, 4) for v in unit_interval(0.6688, 0.1693, 10)]   # the paper's humans
    [0.5477, 0.7899]
    """
    if n < 2 or not np.isfinite(sd):
        return float("nan"), float("nan")
    half = float(t_dist.ppf(0.5 + confidence / 2, n - 1)) * sd / np.sqrt(n)
    return float(max(mean - half, 0.0)), float(min(mean + half, 1.0))


def binomial_test(k: int, n: int, p: float = 0.25, confidence: float = 0.95) -> dict[str, float]:
    """Exact two-sided binomial test of ``k`` successes in ``n`` against ``p``.

    Returns a dict with ``p_val`` (two-sided, as R's ``binom.test``) and the
    Clopper–Pearson interval ``cp_low``, ``cp_high``.

    Examples
    --------
    >>> round(binomial_test(20, 100)["p_val"], 10)
    0.298372097
    """
    result = binomtest(int(k), int(n), p, alternative="two-sided")
    ci = result.proportion_ci(confidence_level=confidence, method="exact")
    return {"p_val": float(result.pvalue), "cp_low": float(ci.low), "cp_high": float(ci.high)}


def accuracy(
    data: pd.DataFrame,
    dv: str = "correct",
    group: str | Sequence[str] = "group",
    unit: str = "unit",
    chance: float = 0.25,
    ddof: int = 1,
    confidence: float = 0.95,
    order: Sequence[str] | None = None,
) -> pd.DataFrame:
    """Accuracy of each group: mean ± SD across units, Wilson CI and binomial test.

    Parameters
    ----------
    data : pandas.DataFrame
        Long format, one row per trial, with ``dv`` (0/1), the ``group`` column(s)
        and ``unit`` (the agent an SD is taken across).
    dv, group, unit : str
        Column names; ``group`` may be a list (e.g. ``["configuration", "group"]``).
    chance : float
        Success probability under the null (0.25 for four comparisons).
    ddof : int
        Delta degrees of freedom of the SD across units (1: sample SD).
    confidence : float
        Coverage of the Wilson and Clopper–Pearson intervals.
    order : sequence of str, optional
        Strategies in the order the output gives them (e.g.
        :attr:`analysis.load.Records.strategies`); default: as first met in
        ``data``. Participants come first (:func:`analysis.groups.group_order`).

    Returns
    -------
    pandas.DataFrame
        One row per group: the group column(s), ``n_units``, ``n_trials``,
        ``n_correct``, ``mean`` (mean of the units' accuracies), ``sd`` (across
        units; NaN with a single unit), ``t_low``/``t_high`` (t interval of the
        mean over the units, :func:`unit_interval`; NaN with one unit), ``pooled``
        (``n_correct / n_trials``), ``ci_low``/``ci_high`` (Wilson, pooled trials:
        as if every trial were an independent agent), ``cp_low``/``cp_high``
        (Clopper–Pearson, pooled), ``p_val`` (exact two-sided binomial test against
        ``chance``: exact under its null, every unit at chance, where trials are
        independent).

    Examples
    --------
    >>> import pandas as pd
    >>> d = pd.DataFrame({"group": ["h"] * 4, "unit": ["a", "a", "b", "b"],
    ...                   "correct": [1, 1, 1, 0]})
    >>> r = accuracy(d)
    >>> float(r["mean"].iloc[0]), round(float(r["sd"].iloc[0]), 4), float(r["pooled"].iloc[0])
    (0.75, 0.3536, 0.75)
    """
    groups = [group] if isinstance(group, str) else list(group)
    frame = data[[*groups, unit, dv]].copy()
    frame[dv] = frame[dv].astype("float64")
    per_unit = frame.groupby([*groups, unit], sort=True, observed=True)[dv].mean()
    units = per_unit.groupby(level=list(range(len(groups))), sort=True, observed=True)
    pooled = frame.groupby(groups, sort=True, observed=True)[dv].agg(["size", "sum"])
    out = pd.DataFrame({
        "n_units": units.size(),
        "n_trials": pooled["size"].astype(np.int64),
        "n_correct": pooled["sum"].round().astype(np.int64),
        "mean": units.mean(),
        "sd": units.std(ddof=ddof),
    })
    interval = [unit_interval(m, sd, n, confidence)
                for m, sd, n in zip(out["mean"], out["sd"], out["n_units"], strict=True)]
    out["t_low"] = [c[0] for c in interval]
    out["t_high"] = [c[1] for c in interval]
    out["pooled"] = out["n_correct"] / out["n_trials"]
    ci = [wilson_ci(k, n, confidence) for k, n in zip(out["n_correct"], out["n_trials"],
                                                       strict=True)]
    tests = [binomial_test(k, n, chance, confidence)
             for k, n in zip(out["n_correct"], out["n_trials"], strict=True)]
    out["ci_low"] = [c[0] for c in ci]
    out["ci_high"] = [c[1] for c in ci]
    out["cp_low"] = [t["cp_low"] for t in tests]
    out["cp_high"] = [t["cp_high"] for t in tests]
    out["p_val"] = [t["p_val"] for t in tests]
    out = out.reset_index()
    if "group" in groups:
        known = first_appearance(data["group"]) if order is None else order
        rank = {g: i for i, g in enumerate(group_order(out["group"], known))}
        sort_cols = [g if g != "group" else "_order" for g in groups]
        out["_order"] = out["group"].astype(str).map(rank)
        out = out.sort_values(sort_cols, kind="stable").drop(columns="_order")
    return out.reset_index(drop=True)


def participant_accuracy(trials: pd.DataFrame, confidence: float = 0.95) -> pd.DataFrame:
    """Accuracy of each participant (human or simulated) over all their trials.

    Parameters
    ----------
    trials : pandas.DataFrame
        Trials with ``agent_kind``, ``unit``, ``correct`` and ``n_touches``.
    confidence : float
        Coverage of the Wilson interval.

    Returns one row per participant: ``participant``, ``kind``, ``n_trials``,
    ``n_correct``, ``accuracy``, ``ci_low``, ``ci_high`` (Wilson), ``p_val``
    (binomial test against 0.25) and ``mean_touches``.

    Examples
    --------
    >>> import pandas as pd
    >>> d = pd.DataFrame({"agent": ["01", "01"], "agent_kind": ["human"] * 2,
    ...                   "group": ["humans"] * 2, "unit": ["01"] * 2,
    ...                   "correct": [1, 0], "n_touches": [6, 8]})
    >>> participant_accuracy(d)[["participant", "accuracy", "mean_touches"]].values.tolist()
    [['01', 0.5, 7.0]]
    """
    human = trials[trials["agent_kind"].isin(["human", "simulated"])]
    if human.empty:
        return pd.DataFrame(columns=["participant", "kind", "n_trials", "n_correct",
                                     "accuracy", "ci_low", "ci_high", "p_val",
                                     "mean_touches"])
    acc = accuracy(human.assign(_p=human["unit"]), group="_p", unit="unit",
                   confidence=confidence).rename(columns={"_p": "unit"})
    touches = human.groupby("unit", sort=True)["n_touches"].mean().astype("float64")
    kinds = human.groupby("unit", sort=True)["agent_kind"].first().astype(str)
    out = pd.DataFrame({
        "participant": acc["unit"].astype(str),
        "kind": kinds.reindex(acc["unit"]).to_numpy(),
        "n_trials": acc["n_trials"],
        "n_correct": acc["n_correct"],
        "accuracy": acc["pooled"],
        "ci_low": acc["ci_low"],
        "ci_high": acc["ci_high"],
        "p_val": acc["p_val"],
        "mean_touches": touches.reindex(acc["unit"]).to_numpy(),
    })
    order = np.argsort(out["kind"].map({"human": 0, "simulated": 1}).to_numpy(), kind="stable")
    return out.iloc[order].reset_index(drop=True)


# --- per fabric: accuracy and confusions ----------------------------------------------

def chosen_fabric(trials: pd.DataFrame) -> pd.Series:
    """The fabric on the platform a trial's response chose (``<NA>`` without a response).

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"comparison_1": ["A"], "comparison_2": ["B"], "comparison_3": ["C"],
    ...                   "comparison_4": ["D"], "response": pd.array([3], dtype="Int64")})
    >>> chosen_fabric(t).tolist()
    ['C']
    """
    layout = trials[COMPARISONS].astype(object).to_numpy()
    response = trials["response"].astype("float64").to_numpy()
    answered = ~np.isnan(response)
    position = np.where(answered, response, 1).astype(np.int64) - 1
    picked = layout[np.arange(len(trials)), position]
    return pd.Series(pd.array(np.where(answered, picked, None), dtype="string"),
                     index=trials.index, name="chosen")


def confusion_matrix(trials: pd.DataFrame, fabrics: list[str] | None = None,
                     normalize: bool = False) -> pd.DataFrame:
    """Counts of (reference fabric, chosen fabric) over answered trials.

    Parameters
    ----------
    trials : pandas.DataFrame
        Trials with ``reference``, ``comparison_1..4`` and ``response``. Trials
        without a response are left out.
    fabrics : list of str, optional
        Row and column order (default: every fabric seen, sorted).
    normalize : bool
        Divide each row by its total (rows without trials stay NaN).

    Returns
    -------
    pandas.DataFrame
        Rows = reference fabric, columns = chosen fabric.

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"reference": ["A", "A"], "comparison_1": ["A", "B"],
    ...     "comparison_2": ["B", "A"], "comparison_3": ["C", "C"], "comparison_4": ["D", "D"],
    ...     "response": pd.array([1, 1], dtype="Int64")})
    >>> confusion_matrix(t, ["A", "B"]).values.tolist()
    [[1, 1], [0, 0]]
    """
    if fabrics is None:
        seen = set(trials["reference"].astype(str))
        for c in COMPARISONS:
            seen |= set(trials[c].astype(str))
        fabrics = sorted(seen)
    chosen = chosen_fabric(trials)
    ok = chosen.notna()
    table = pd.crosstab(pd.Categorical(trials.loc[ok, "reference"].astype(str),
                                       categories=fabrics),
                        pd.Categorical(chosen[ok].astype(str), categories=fabrics),
                        dropna=False)
    table = table.reindex(index=fabrics, columns=fabrics, fill_value=0).astype(np.int64)
    table.index.name = None
    table.columns.name = None
    if normalize:
        totals = table.sum(axis=1)
        return table.div(totals.where(totals > 0), axis=0)
    return table


def fabric_accuracy(trials: pd.DataFrame, group: str = "group",
                    order: Sequence[str] | None = None) -> pd.DataFrame:
    """Accuracy per reference fabric and group (pooled trials).

    Parameters
    ----------
    trials : pandas.DataFrame
        Trials with ``reference``, ``correct`` and the ``group`` column.
    group : str
        Column naming the group.
    order : sequence of str, optional
        Strategies in the order the output gives them (e.g.
        :attr:`analysis.load.Records.strategies`); default: as first met in
        ``trials``. Participants come first (:func:`analysis.groups.group_order`).

    Returns
    -------
    pandas.DataFrame
        Wide: rows = reference fabrics, columns = groups in report order, values =
        share of correct trials (NaN where a group never met that fabric as reference).

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"reference": ["A", "A", "B"], "correct": [1, 0, 1],
    ...                   "group": ["humans"] * 3})
    >>> fabric_accuracy(t).values.tolist()
    [[0.5], [1.0]]
    """
    frame = trials.assign(correct=trials["correct"].astype("float64"),
                          reference=trials["reference"].astype(str),
                          **{group: trials[group].astype(str)})
    wide = frame.pivot_table(index="reference", columns=group, values="correct",
                             aggfunc="mean", observed=True, sort=True)
    known = first_appearance(trials[group]) if order is None else order
    wide = wide.reindex(columns=group_order(list(wide.columns), known))
    wide.index.name = None
    wide.columns.name = None
    return wide
