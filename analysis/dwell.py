"""Dwell distributions over objects and the Jensen–Shannon distances between agents.

A trial's dwell distribution is the total touch duration on each object 0–4,
normalised to sum to 1. Two agents are compared by the Jensen–Shannon
distance between their dwell distributions, averaged over the trials they
share. Everything is vectorised over trial pairs: pairs come from a merge on
the shared keys, and the distances of all pairs are computed in one call.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from analysis.groups import group_order, is_participant
from protocols.records import OBJECTS

__all__ = [
    "DWELL_COLUMNS",
    "dwell_distributions",
    "jensenshannon",
    "js_inter_participant",
    "js_matrix",
    "js_participant_strategy",
    "js_strategy_strategy",
]

DWELL_COLUMNS = [f"dwell_{i}" for i in OBJECTS]
_TRIAL_KEY = ["agent", "session", "trial"]


def jensenshannon(p: np.ndarray, q: np.ndarray, base: float = 2.0, axis: int = -1) -> np.ndarray:
    """Jensen–Shannon distance between distributions, row by row, never NaN.

    Parameters
    ----------
    p, q : array_like
        Non-negative weights, broadcastable against each other; each is
        normalised to sum to 1 along ``axis``.
    base : float
        Logarithm base (2 gives distances in [0, 1]).
    axis : int
        Axis holding the distribution.

    Returns
    -------
    numpy.ndarray
        :math:`\\sqrt{(D(p\\|m) + D(q\\|m)) / 2}` with :math:`m = (p+q)/2`, in float64.

    Notes
    -----
    The same formula as ``scipy.spatial.distance.jensenshannon``, but the
    divergence is clipped at 0 before the square root: for near-identical
    inputs rounding can make it a tiny negative number, for which scipy
    returns NaN (scipy issue 20083); here the distance is 0.

    Examples
    --------
    >>> float(jensenshannon([1, 0, 0], [0, 1, 0]))
    1.0
    >>> p = [0.3062274488332743, 0.009783981888877902, 0.14432175592816504,
    ...      0.11456842235875399, 0.42509839099092883]
    >>> q = list(p); q[0] = 0.3062274488332753
    >>> float(jensenshannon(p, q)) < 1e-7
    True
    """
    p = np.asarray(p, dtype=np.float64)
    q = np.asarray(q, dtype=np.float64)
    p = p / p.sum(axis=axis, keepdims=True)
    q = q / q.sum(axis=axis, keepdims=True)
    m = (p + q) / 2.0
    with np.errstate(divide="ignore", invalid="ignore"):
        left = np.where(p > 0, p * np.log(p / m), 0.0)
        right = np.where(q > 0, q * np.log(q / m), 0.0)
    divergence = (left.sum(axis=axis) + right.sum(axis=axis)) / 2.0
    if base is not None:
        divergence = divergence / np.log(base)
    return np.sqrt(np.maximum(divergence, 0.0))


def dwell_distributions(trials: pd.DataFrame, touches: pd.DataFrame) -> pd.DataFrame:
    """Normalised total touch duration per object 0–4 for every trial.

    Parameters
    ----------
    trials : pandas.DataFrame
        Trials with ``agent``, ``session``, ``trial``.
    touches : pandas.DataFrame
        Touches with the same key plus ``object`` and ``duration``.

    Returns
    -------
    pandas.DataFrame
        ``trials`` (same index) with ``dwell_total`` (seconds) and ``dwell_0`` …
        ``dwell_4`` (fractions summing to 1; NaN for a trial without touches or
        whose touches all last 0 s).

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"agent": ["a"], "session": ["1"], "trial": [1]})
    >>> e = pd.DataFrame({"agent": ["a"] * 3, "session": ["1"] * 3, "trial": [1] * 3,
    ...                   "object": [0, 2, 0], "duration": [1.0, 2.0, 1.0]})
    >>> dwell_distributions(t, e)[DWELL_COLUMNS].values.tolist()
    [[0.5, 0.0, 0.5, 0.0, 0.0]]
    """
    totals = np.zeros((len(trials), len(OBJECTS)), dtype=np.float64)
    if len(touches):
        index = pd.MultiIndex.from_frame(trials[_TRIAL_KEY].astype(object))
        where = index.get_indexer(pd.MultiIndex.from_frame(touches[_TRIAL_KEY].astype(object)))
        keep = where >= 0
        np.add.at(totals, (where[keep], touches["object"].to_numpy(np.int64)[keep]),
                  touches["duration"].to_numpy(np.float64)[keep])
    total = totals.sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        dist = np.where(total[:, None] > 0, totals / total[:, None], np.nan)
    out = trials.copy()
    out["dwell_total"] = total
    for i, name in enumerate(DWELL_COLUMNS):
        out[name] = dist[:, i]
    return out


def _pairs(left: pd.DataFrame, right: pd.DataFrame, on: Sequence[str],
           left_label: str, right_label: str) -> pd.DataFrame:
    """All pairs of a left and a right trial that agree on ``on``, with their distance."""
    cols = [*_TRIAL_KEY, *DWELL_COLUMNS]
    lhs = left[[*on, left_label, *cols]].rename(columns={left_label: "row"})
    rhs = right[[*on, right_label, *cols]].rename(columns={right_label: "col"})
    lhs = lhs.astype({k: object for k in on})
    rhs = rhs.astype({k: object for k in on})
    merged = lhs.merge(rhs, on=list(on), suffixes=("_l", "_r"))
    same = np.ones(len(merged), dtype=bool)
    for k in _TRIAL_KEY:
        same &= (merged[f"{k}_l"].astype(object) == merged[f"{k}_r"].astype(object)).to_numpy()
    merged = merged[~same]
    p = merged[[f"{c}_l" for c in DWELL_COLUMNS]].to_numpy(np.float64)
    q = merged[[f"{c}_r" for c in DWELL_COLUMNS]].to_numpy(np.float64)
    out = merged[["row", "col"]].astype(str).reset_index(drop=True)
    out["js"] = jensenshannon(p, q) if len(merged) else np.zeros(0)
    return out


def _summarise(pairs: pd.DataFrame) -> pd.DataFrame:
    grouped = pairs.groupby(["row", "col"], sort=True)["js"]
    return grouped.agg(mean="mean", sd="std", n_pairs="size").reset_index()


def _usable(dwell: pd.DataFrame) -> pd.DataFrame:
    ok = dwell[DWELL_COLUMNS[0]].notna() & dwell["design_trial"].notna()
    return dwell[ok]


def js_inter_participant(dwell: pd.DataFrame) -> pd.DataFrame:
    """Jensen–Shannon distance between every two participants over shared design trials.

    Parameters
    ----------
    dwell : pandas.DataFrame
        Output of :func:`dwell_distributions` on trials with ``agent_kind``,
        ``unit`` and ``design_trial``.

    Returns
    -------
    pandas.DataFrame
        Long format: ``row``, ``col`` (participants), ``mean`` (distance averaged
        over the pairs of their trials with the same design trial), ``sd`` and
        ``n_pairs``. A trial is never paired with itself, so the diagonal is
        empty unless a participant met a design trial twice.

    Examples
    --------
    >>> import pandas as pd
    >>> d = pd.DataFrame({"agent": ["a", "b"], "session": ["1", "1"], "trial": [1, 1],
    ...     "agent_kind": ["human"] * 2, "unit": ["a", "b"], "design_trial": [3, 3],
    ...     "dwell_0": [1.0, 0.0], "dwell_1": [0.0, 1.0], "dwell_2": [0.0] * 2,
    ...     "dwell_3": [0.0] * 2, "dwell_4": [0.0] * 2})
    >>> js_inter_participant(d)[["row", "col", "mean"]].values.tolist()
    [['a', 'b', 1.0], ['b', 'a', 1.0]]
    """
    human = _usable(dwell[is_participant(dwell)])
    if "group" not in human:
        human = human.assign(group="humans")
    return _summarise(_pairs(human, human, ["group", "design_trial"], "unit", "unit"))


def js_participant_strategy(dwell: pd.DataFrame) -> pd.DataFrame:
    """Jensen–Shannon distance of each participant to each robot strategy.

    A matched robot trial is paired with the trial of the participant it was
    matched to that has the same design trial; an unmatched robot trial with
    every participant's trial of its design trial. Same output as
    :func:`js_inter_participant`, with ``row`` = participant, ``col`` = strategy.
    """
    usable = _usable(dwell)
    human = usable[is_participant(usable)]
    robot = usable[usable["agent_kind"] == "robot"]
    matched = robot[robot["matched_to"].notna()]
    free = robot[robot["matched_to"].isna()]
    parts = [
        _pairs(human, matched, ["participant", "design_trial"], "unit", "group"),
        _pairs(human, free, ["design_trial"], "unit", "group"),
    ]
    return _summarise(pd.concat(parts, ignore_index=True))


def js_strategy_strategy(dwell: pd.DataFrame) -> pd.DataFrame:
    """Jensen–Shannon distance between robot strategies over shared trials.

    Trials are shared when they have the same design trial and were matched to
    the same participant (or both unmatched). Same output as
    :func:`js_inter_participant`, with strategies as ``row`` and ``col``.
    """
    robot = _usable(dwell[dwell["agent_kind"] == "robot"])
    robot = robot.assign(_p=robot["participant"].astype(object).where(
        robot["participant"].notna(), ""))
    return _summarise(_pairs(robot, robot, ["_p", "design_trial"], "group", "group"))


def js_matrix(long: pd.DataFrame, value: str = "mean", rows: Sequence[str] | None = None,
              cols: Sequence[str] | None = None, order: Sequence[str] | None = None
              ) -> pd.DataFrame:
    """Pivot a long distance frame into a matrix (rows × cols), groups in report order.

    Parameters
    ----------
    long : pandas.DataFrame
        ``row``, ``col`` and ``value`` columns (a ``js_*`` function's output).
    value : str
        The column to pivot.
    rows, cols : sequence of str, optional
        Row and column labels in order (default: rows sorted, columns in group order).
    order : sequence of str, optional
        The strategy order of the default columns (:func:`analysis.groups.group_order`).

    Returns
    -------
    pandas.DataFrame

    Examples
    --------
    >>> import pandas as pd
    >>> long = pd.DataFrame({"row": ["a"], "col": ["variance"], "mean": [0.2]})
    >>> js_matrix(long).values.tolist()
    [[0.2]]
    """
    matrix = long.pivot(index="row", columns="col", values=value)
    rows = list(rows) if rows is not None else sorted(matrix.index)
    cols = list(cols) if cols is not None else group_order(matrix.columns, order)
    matrix = matrix.reindex(index=rows, columns=cols)
    matrix.index.name = None
    matrix.columns.name = None
    return matrix
