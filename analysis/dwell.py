"""Dwell distributions over objects and the Jensen–Shannon distances between agents.

A trial's dwell distribution is the total touch duration on each object 0–4,
normalised to sum to 1. Two agents are compared by the Jensen–Shannon
distance between their dwell distributions, averaged over the trials they
share. Everything is vectorised over trial pairs: pairs come from a merge on
the shared keys, and the distances of all pairs are computed in one call.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
import pandas as pd

from analysis.groups import group_order, is_participant
from protocols.records import OBJECTS

__all__ = [
    "DWELL_COLUMNS",
    "cluster_order",
    "dwell_distributions",
    "jensenshannon",
    "js_inter_participant",
    "js_matrix",
    "js_participant_strategy",
    "js_per_participant",
    "js_sites",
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
    p = _normalised(np.asarray(p, dtype=np.float64), axis)
    q = _normalised(np.asarray(q, dtype=np.float64), axis)
    return _js_of_normalised(p, q, base, axis)


def _normalised(p: np.ndarray, axis: int = -1) -> np.ndarray:
    return p / p.sum(axis=axis, keepdims=True)


def _js_of_normalised(p: np.ndarray, q: np.ndarray, base: float | None = 2.0,
                      axis: int = -1) -> np.ndarray:
    """:func:`jensenshannon` of distributions already normalised (the same bits)."""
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


_CHUNK = 1 << 20  # trial pairs whose distances are computed at once (bounds the memory)


def _codes(*frames: pd.DataFrame, on: Sequence[str]) -> list[np.ndarray]:
    """Integer codes of the rows' values of ``on``, one array per frame, shared between them
    (a missing value is a value, as a merge matches it)."""
    both = pd.concat([f[list(on)].astype(object) for f in frames], ignore_index=True)
    codes = both.groupby(list(on), sort=False, dropna=False).ngroup().to_numpy(np.int64)
    bounds = np.cumsum([0, *(len(f) for f in frames)])
    return [codes[a:b] for a, b in itertools.pairwise(bounds)]


def _labels(frame: pd.DataFrame, column: str, rows: np.ndarray) -> pd.Categorical:
    """``frame[column]`` (as text) at positions ``rows``, as a categorical of sorted labels."""
    labels, codes = np.unique(frame[column].astype(str).to_numpy(object), return_inverse=True)
    return pd.Categorical.from_codes(codes[rows], categories=labels)


def _matches(left: np.ndarray, right: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Row positions of every (left, right) pair with equal codes, in a merge's order.

    The order of an inner ``pandas.merge``: left rows in order, each followed by its
    right matches in right order. Codes below 0 (a missing key) match nothing.
    """
    size = int(max(left.max(initial=-1), right.max(initial=-1))) + 1
    right_ok = np.flatnonzero(right >= 0)
    by_code = right_ok[np.argsort(right[right_ok], kind="stable")]
    counts = np.bincount(right[right_ok], minlength=size)
    starts = np.concatenate([[0], np.cumsum(counts)[:-1]])
    per_left = np.where(left >= 0, counts[np.maximum(left, 0)], 0)
    li = np.repeat(np.arange(len(left)), per_left)
    first = np.repeat(np.cumsum(per_left) - per_left, per_left)
    ri = by_code[starts[left[li]] + np.arange(len(li)) - first]
    return li, ri


def _distances(p: np.ndarray, q: np.ndarray, li: np.ndarray, ri: np.ndarray) -> np.ndarray:
    """Distances between rows ``p[li]`` and ``q[ri]`` (normalised), in bounded chunks."""
    js = np.empty(len(li), dtype=np.float64)
    for a in range(0, len(li), _CHUNK):
        js[a:a + _CHUNK] = _js_of_normalised(p[li[a:a + _CHUNK]], q[ri[a:a + _CHUNK]])
    return js


def _pairs(left: pd.DataFrame, right: pd.DataFrame, on: Sequence[str],
           left_label: str, right_label: str) -> pd.DataFrame:
    """All pairs of a left and a right trial that agree on ``on``, with their distance.

    Pairs are found on integer codes (not by a merge of frames), so their number,
    the square of the agents at a design trial, is the only cost that grows faster
    than the records; the distances are computed in chunks. ``row`` and ``col`` are
    categorical (their labels' sorted codes), which :func:`_summarise` groups on.
    """
    lkey, rkey = _codes(left, right, on=list(on))
    li, ri = _matches(lkey, rkey)
    ltrial, rtrial = _codes(left, right, on=_TRIAL_KEY)
    keep = ltrial[li] != rtrial[ri]  # a trial is never paired with itself
    li, ri = li[keep], ri[keep]
    p = _normalised(left[DWELL_COLUMNS].to_numpy(np.float64))
    q = p if right is left else _normalised(right[DWELL_COLUMNS].to_numpy(np.float64))
    if right is left:  # d(a, b) = d(b, a) bit for bit: compute each unordered pair once
        lo = li < ri
        js = np.empty(len(li), dtype=np.float64)
        js[lo] = _distances(p, q, li[lo], ri[lo])
        size = max(len(left), 1)
        order = np.argsort(li[lo] * size + ri[lo], kind="stable")
        mirror = np.searchsorted(li[lo][order] * size + ri[lo][order],
                                 ri[~lo] * size + li[~lo])
        js[~lo] = js[lo][order][mirror]
    else:
        js = _distances(p, q, li, ri)
    return pd.DataFrame({"row": _labels(left, left_label, li),
                         "col": _labels(right, right_label, ri), "js": js})


def _summarise(pairs: pd.DataFrame) -> pd.DataFrame:
    grouped = pairs.groupby(["row", "col"], sort=True, observed=True)["js"]
    out = grouped.agg(mean="mean", sd="std", n_pairs="size").reset_index()
    return out.astype({"row": str, "col": str})


def _layout(dwell: pd.DataFrame) -> str:
    """What makes two agents' trials the same: the layout where the records name one
    (:func:`analysis.load.layouts`: a design trial, or a site's own where sites differ),
    else the design trial."""
    return "layout" if "layout" in dwell else "design_trial"


def _usable(dwell: pd.DataFrame) -> pd.DataFrame:
    ok = dwell[DWELL_COLUMNS[0]].notna() & dwell["design_trial"].notna()
    return dwell[ok]


def js_inter_participant(dwell: pd.DataFrame) -> pd.DataFrame:
    """Jensen–Shannon distance between every two participants over shared design trials.

    Parameters
    ----------
    dwell : pandas.DataFrame
        Output of :func:`dwell_distributions` on trials with ``agent_kind``,
        ``unit`` and ``design_trial`` (and ``layout``, when several sites' designs
        differ: :func:`analysis.load.layouts`).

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
    return _summarise(_pairs(human, human, ["group", _layout(human)], "unit", "unit"))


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
        _pairs(human, free, [_layout(usable)], "unit", "group"),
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
    return _summarise(_pairs(robot, robot, ["_p", _layout(robot)], "group", "group"))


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


def js_per_participant(inter: pd.DataFrame) -> pd.DataFrame:
    """Each participant's distances to the others, summarised: one row per participant.

    Parameters
    ----------
    inter : pandas.DataFrame
        :func:`js_inter_participant`'s output (``row``, ``col``, ``mean``, ``n_pairs``).

    Returns
    -------
    pandas.DataFrame
        ``participant``, ``n_others`` (participants it shares a design trial with),
        ``mean``, ``sd`` (ddof = 1), ``min`` and ``max`` of its mean distances to
        them, and ``n_pairs`` (the trial pairs behind them), sorted by participant.

    Examples
    --------
    >>> import pandas as pd
    >>> inter = pd.DataFrame({"row": ["a", "a", "b", "b", "c", "c"],
    ...                       "col": ["b", "c", "a", "c", "a", "b"],
    ...                       "mean": [0.2, 0.4, 0.2, 0.6, 0.4, 0.6], "n_pairs": [2] * 6})
    >>> js_per_participant(inter)[["participant", "n_others", "mean", "max"]].values.tolist()
    [['a', 2, 0.30000000000000004, 0.4], ['b', 2, 0.4, 0.6], ['c', 2, 0.5, 0.6]]
    """
    others = inter[inter["row"] != inter["col"]]
    grouped = others.groupby("row", sort=True)
    out = grouped["mean"].agg(n_others="size", mean="mean", sd="std", min="min", max="max")
    out["n_pairs"] = grouped["n_pairs"].sum()
    return out.rename_axis("participant").reset_index()


def js_sites(inter: pd.DataFrame, site_of: dict[str, str]) -> pd.DataFrame:
    """Mean distance between participants within each site and between every two sites.

    Parameters
    ----------
    inter : pandas.DataFrame
        :func:`js_inter_participant`'s output.
    site_of : dict
        Participant → site.

    Returns
    -------
    pandas.DataFrame
        Long format: ``row``, ``col`` (sites), ``mean`` (over the pairs of
        participants, one from each, of their mean distance; within a site, each
        pair once), ``sd`` (ddof = 1) and ``n_pairs`` (pairs of participants).

    Examples
    --------
    >>> import pandas as pd
    >>> inter = pd.DataFrame({"row": ["a", "b", "a", "c", "b", "c"],
    ...                       "col": ["b", "a", "c", "a", "c", "b"],
    ...                       "mean": [0.2, 0.2, 0.4, 0.4, 0.6, 0.6]})
    >>> js_sites(inter, {"a": "X", "b": "X", "c": "Y"})[["row", "col", "mean", "n_pairs"]
    ...     ].values.tolist()
    [['X', 'X', 0.2, 1], ['X', 'Y', 0.5, 2], ['Y', 'X', 0.5, 2]]
    """
    pairs = inter[inter["row"].astype(str) < inter["col"].astype(str)]
    a = pairs["row"].astype(str).map(site_of)
    b = pairs["col"].astype(str).map(site_of)
    both = pd.concat([pd.DataFrame({"row": a, "col": b, "js": pairs["mean"]}),
                      pd.DataFrame({"row": b, "col": a, "js": pairs["mean"]})[a != b]],
                     ignore_index=True)
    out = both.groupby(["row", "col"], sort=True)["js"].agg(mean="mean", sd="std",
                                                            n_pairs="size")
    return out.reset_index()


def cluster_order(matrix: pd.DataFrame) -> list[str]:
    """The rows of a distance matrix in the leaf order of average-linkage clustering.

    For drawing a matrix too large to read cell by cell: agents whose distances are
    alike end up side by side, so blocks show. Missing distances (two agents without
    a shared design trial) count as the mean of the known ones, for the ordering
    only; ties keep the rows' order (the same order every time).

    Parameters
    ----------
    matrix : pandas.DataFrame
        Square and symmetric (e.g. :func:`js_matrix` of :func:`js_inter_participant`),
        rows and columns alike.

    Returns
    -------
    list of str
        The row labels in order.

    Examples
    --------
    >>> import pandas as pd
    >>> m = pd.DataFrame([[0, .9, .1, .8], [.9, 0, .85, .1], [.1, .85, 0, .9],
    ...                   [.8, .1, .9, 0]], index=list("abcd"), columns=list("abcd"))
    >>> cluster_order(m)
    ['a', 'c', 'b', 'd']
    """
    from scipy.cluster.hierarchy import leaves_list, linkage
    from scipy.spatial.distance import squareform

    labels = [str(r) for r in matrix.index]
    if len(labels) < 3:
        return labels
    d = matrix.to_numpy(dtype=np.float64, copy=True)
    off = ~np.eye(len(d), dtype=bool)
    known = d[off & np.isfinite(d)]
    d[~np.isfinite(d)] = known.mean() if len(known) else 0.0
    d = (d + d.T) / 2.0
    np.fill_diagonal(d, 0.0)
    tree = linkage(squareform(d, checks=False), method="average")
    return [labels[i] for i in leaves_list(tree)]
