"""Learning curves from rounds records: accuracy, variance and entropy against round."""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from analysis.groups import first_appearance, group_order
from protocols.records import N_COMPARISONS

__all__ = ["CURVE_MEASURES", "learning_curves"]

_VARIANCES = [f"var_{i}" for i in range(1, N_COMPARISONS + 1)]
CURVE_MEASURES = {"accuracy": "Accuracy", "variance": "Mean variance", "entropy": "Entropy"}


def learning_curves(rounds: pd.DataFrame, trials: pd.DataFrame, ddof: int = 1,
                    order: Sequence[str] | None = None) -> pd.DataFrame:
    """Mean ± SD across robot units of accuracy, variance and entropy at each round.

    Parameters
    ----------
    rounds : pandas.DataFrame
        Rounds records (``agent``, ``trial``, ``round``, ``var_1..var_4``,
        ``entropy``, ``correct``).
    trials : pandas.DataFrame
        Trials with ``agent``, ``trial``, ``group`` (strategy), ``configuration``
        and ``unit``; rounds join them on (``agent``, ``trial``).
    ddof : int
        Delta degrees of freedom of the SD across units.
    order : sequence of str, optional
        Strategies in the order the output gives them (e.g.
        :attr:`analysis.load.Records.strategies`); default: as first met in
        ``trials``. Participants come first (:func:`analysis.groups.group_order`).

    Returns
    -------
    pandas.DataFrame
        One row per (``configuration``, ``group``, ``round``): ``n_units``,
        ``n_trials`` (trials that reached the round), and ``<m>_mean`` /
        ``<m>_sd`` for ``m`` in accuracy (mean of ``correct``), variance (mean of
        ``var_1..var_4``) and entropy. Each unit's value is first averaged over
        its trials, then mean and SD are taken across units (SD is NaN for a
        single unit).

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"agent": ["r", "s"], "trial": [1, 1], "group": ["variance"] * 2,
    ...                   "configuration": ["default"] * 2, "unit": ["r", "s"]})
    >>> r = pd.DataFrame({"agent": ["r", "s"], "trial": [1, 1], "round": [0, 0],
    ...     "var_1": [0.1, 0.3], "var_2": [0.1, 0.3], "var_3": [0.1, 0.3], "var_4": [0.1, 0.3],
    ...     "entropy": [1.0, 0.5], "correct": [1, 0]})
    >>> c = learning_curves(r, t)
    >>> float(c["accuracy_mean"].iloc[0]), round(float(c["variance_mean"].iloc[0]), 6)
    (0.5, 0.2)
    """
    keys = ["configuration", "group", "round"]
    columns = [*keys, "n_units", "n_trials"]
    for m in CURVE_MEASURES:
        columns += [f"{m}_mean", f"{m}_sd"]
    if rounds.empty:
        return pd.DataFrame(columns=columns)
    info = trials[["agent", "trial", "group", "configuration", "unit"]].astype(
        {"agent": object, "trial": np.int64, "group": object, "configuration": object,
         "unit": object})
    frame = rounds.astype({"agent": object, "trial": np.int64}).merge(
        info, on=["agent", "trial"], how="inner")
    frame = frame.assign(
        accuracy=frame["correct"].astype("float64"),
        variance=frame[_VARIANCES].to_numpy(np.float64).mean(axis=1),
        entropy=frame["entropy"].astype("float64"),
    )
    measures = list(CURVE_MEASURES)
    per_unit = frame.groupby([*keys, "unit"], sort=True)[measures].mean()
    n_trials = frame.groupby(keys, sort=True).size()
    grouped = per_unit.groupby(level=keys, sort=True)
    means = grouped.mean().add_suffix("_mean")
    sds = grouped.std(ddof=ddof).add_suffix("_sd")
    out = pd.concat([grouped.size().rename("n_units"), n_trials.rename("n_trials"),
                     means, sds], axis=1).reset_index()
    known = first_appearance(trials["group"]) if order is None else order
    rank = {g: i for i, g in enumerate(group_order(out["group"], known))}
    out = out.assign(_o=out["group"].map(rank)).sort_values(
        ["configuration", "_o", "round"], kind="stable").drop(columns="_o")
    return out[columns].reset_index(drop=True)
