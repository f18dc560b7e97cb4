"""Most-touched object: is the comparison touched most often the one chosen?"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Literal

import numpy as np
import pandas as pd

from analysis.groups import first_appearance, group_order
from protocols import TartError
from protocols.records import OBJECTS

__all__ = ["TIE_RULES", "most_touched"]

TieRule = Literal["fractional", "any", "none", "exclude"]
TIE_RULES: tuple[str, ...] = ("fractional", "any", "none", "exclude")
_TRIAL_KEY = ["agent", "session", "trial"]


def most_touched(trials: pd.DataFrame, touches: pd.DataFrame, group: str = "group",
                 tie: TieRule = "fractional", order: Sequence[str] | None = None
                 ) -> pd.DataFrame:
    """Share of trials whose most-touched comparison is the chosen one, per group.

    Parameters
    ----------
    trials : pandas.DataFrame
        Trials with the key (``agent``, ``session``, ``trial``), ``response`` and ``group``.
    touches : pandas.DataFrame
        Touches with the key and ``object``. Touches of the reference (object 0)
        do not count. Trials without any touch record are left out.
    group : str
        Column to group by.
    tie : {"fractional", "any", "none", "exclude"}
        How a trial whose top count is shared by ``k`` comparisons counts when
        the response is one of them: ``fractional`` gives ``1/k`` credit,
        ``any`` full credit, ``none`` no credit; ``exclude`` leaves tied trials
        out of numerator and denominator.
    order : sequence of str, optional
        Strategies in the order the output gives them (e.g.
        :attr:`analysis.load.Records.strategies`); default: as first met in
        ``trials``. Participants come first (:func:`analysis.groups.group_order`).

    Returns
    -------
    pandas.DataFrame
        One row per group: ``n_trials`` (counted trials), ``n_tied`` (trials with a
        tie, counted or not), ``credit`` (sum of credits), ``share``
        (``credit / n_trials``). A trial with no response earns no credit.

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"agent": ["a", "a"], "session": ["1", "1"], "trial": [1, 2],
    ...                   "response": [2, 1], "group": ["humans"] * 2})
    >>> e = pd.DataFrame({"agent": ["a"] * 5, "session": ["1"] * 5,
    ...                   "trial": [1, 1, 1, 2, 2], "object": [2, 2, 3, 1, 4]})
    >>> r = most_touched(t, e).iloc[0]
    >>> int(r["n_trials"]), int(r["n_tied"]), float(r["credit"]), float(r["share"])
    (2, 1, 1.5, 0.75)
    """
    if tie not in TIE_RULES:
        raise TartError(f"tie rule {tie!r} is not one of {', '.join(TIE_RULES)}")
    counts = np.zeros((len(trials), len(OBJECTS)), dtype=np.int64)
    has_touch = np.zeros(len(trials), dtype=bool)
    if len(touches):
        index = pd.MultiIndex.from_frame(trials[_TRIAL_KEY].astype(object))
        where = index.get_indexer(pd.MultiIndex.from_frame(touches[_TRIAL_KEY].astype(object)))
        keep = where >= 0
        np.add.at(counts, (where[keep], touches["object"].to_numpy(np.int64)[keep]), 1)
        has_touch[where[keep]] = True
    comparisons = counts[:, 1:]
    top = comparisons.max(axis=1, keepdims=True)
    is_top = comparisons == top
    k = is_top.sum(axis=1)
    response = trials["response"].astype("float64").to_numpy()
    answered = ~np.isnan(response)
    position = np.where(answered, response, 1).astype(np.int64) - 1
    chosen_top = answered & is_top[np.arange(len(trials)), position]
    tied = k > 1
    if tie == "fractional":
        credit = np.where(chosen_top, 1.0 / k, 0.0)
    elif tie == "any":
        credit = chosen_top.astype(np.float64)
    else:
        credit = (chosen_top & ~tied).astype(np.float64)
    counted = has_touch & ~(tied if tie == "exclude" else np.zeros_like(tied))
    frame = pd.DataFrame({
        group: trials[group].astype(str).to_numpy(),
        "counted": counted,
        "tied": tied & has_touch,
        "credit": np.where(counted, credit, 0.0),
    })
    out = frame.groupby(group, sort=True).agg(
        n_trials=("counted", "sum"), n_tied=("tied", "sum"), credit=("credit", "sum"))
    out["n_trials"] = out["n_trials"].astype(np.int64)
    out["n_tied"] = out["n_tied"].astype(np.int64)
    with np.errstate(invalid="ignore", divide="ignore"):
        out["share"] = out["credit"] / out["n_trials"].where(out["n_trials"] > 0)
    known = first_appearance(trials[group]) if order is None else order
    out = out.reindex(group_order(out.index, known))
    out.index.name = group
    return out.reset_index()
