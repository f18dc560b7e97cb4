"""Confusion matrices over fabrics and per-fabric accuracy."""

from __future__ import annotations

import numpy as np
import pandas as pd

from analysis.load import group_order

__all__ = ["chosen_fabric", "confusion_matrix", "fabric_accuracy"]

_COMPARISONS = [f"comparison_{i}" for i in range(1, 5)]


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
    layout = trials[_COMPARISONS].astype(object).to_numpy()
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
        for c in _COMPARISONS:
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


def fabric_accuracy(trials: pd.DataFrame, group: str = "group") -> pd.DataFrame:
    """Accuracy per reference fabric and group (pooled trials).

    Returns a wide frame: rows = reference fabrics, columns = groups in report
    order, values = share of correct trials (NaN where a group never met that
    fabric as reference).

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
    wide = wide.reindex(columns=group_order(list(wide.columns)))
    wide.index.name = None
    wide.columns.name = None
    return wide
