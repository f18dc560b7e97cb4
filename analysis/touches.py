"""Touches: how many per trial (per design trial, per group) and, on hardware, how hard.

The counts are the paper's touches-per-design-trial figure and the distribution of
touches per trial in each group. The forces: a robot touch pressed by a real arm
(the Franka) records the contact force when its image was captured (``force_n``),
the largest force during the press (``peak_force_n``), the force threshold the
press was to stop at (``force_threshold_n``) and the sensor's depth below the
calibrated contact (``depth_mm``). Human, synthetic and replay touches have none of
them (``n/a``) and are left out of the force table.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd

from analysis.groups import first_appearance, group_order

__all__ = [
    "FORCE_COLUMNS",
    "force_distribution",
    "touch_counts_check",
    "touches_distribution",
    "touches_per_trial",
]


def touches_per_trial(trials: pd.DataFrame, ddof: int = 1, kind: str = "human") -> pd.DataFrame:
    """Mean ± standard error of the touches per design trial across participants.

    Parameters
    ----------
    trials : pandas.DataFrame
        Trials with ``agent_kind``, ``unit`` (participant), ``design_trial`` and
        ``n_touches``. Only rows of ``kind`` are used; rows without a design
        trial are left out.
    ddof : int
        Delta degrees of freedom of the SD the SE is built from.
    kind : str
        The participants' ``agent_kind``: ``human`` or ``simulated``.

    Returns
    -------
    pandas.DataFrame
        One row per design trial: ``design_trial``, ``n_participants``, ``mean``,
        ``sd``, ``se`` (``sd / sqrt(n)``), ``min``, ``max``. A participant who met a
        design trial more than once contributes the mean of those trials.

    Examples
    --------
    >>> import pandas as pd
    >>> d = pd.DataFrame({"agent_kind": ["human"] * 3, "unit": ["a", "b", "c"],
    ...                   "design_trial": [1, 1, 1], "n_touches": [5, 7, 9]})
    >>> r = touches_per_trial(d)
    >>> float(r["mean"].iloc[0]), float(r["sd"].iloc[0]), round(float(r["se"].iloc[0]), 4)
    (7.0, 2.0, 1.1547)
    """
    human = trials[(trials["agent_kind"] == kind) & trials["design_trial"].notna()]
    per = (human.assign(design_trial=human["design_trial"].astype(np.int64),
                        n_touches=human["n_touches"].astype("float64"))
           .groupby(["design_trial", "unit"], sort=True)["n_touches"].mean())
    grouped = per.groupby(level="design_trial", sort=True)
    out = pd.DataFrame({
        "n_participants": grouped.size(),
        "mean": grouped.mean(),
        "sd": grouped.std(ddof=ddof),
        "min": grouped.min(),
        "max": grouped.max(),
    })
    out["se"] = out["sd"] / np.sqrt(out["n_participants"])
    out = out.reset_index()
    return out[["design_trial", "n_participants", "mean", "sd", "se", "min", "max"]]


def touches_distribution(trials: pd.DataFrame, group: str = "group",
                         order: Sequence[str] | None = None) -> pd.DataFrame:
    """How many trials of each group used each number of touches.

    Parameters
    ----------
    trials : pandas.DataFrame
        Trials with ``n_touches`` and the ``group`` column.
    group : str
        Column naming the group.
    order : sequence of str, optional
        Strategies in the order the output gives them (e.g.
        :attr:`analysis.load.Records.strategies`); default: as first met in
        ``trials``. Participants come first (:func:`analysis.groups.group_order`).

    Returns
    -------
    pandas.DataFrame

        Wide: one row per group, ``n_trials``, ``mean``, ``sd``,
    ``median``, ``min``, ``max`` of ``n_touches``, then one column per observed
    touch count (``5``, ``6``, ...) holding the number of trials.

    Examples
    --------
    >>> import pandas as pd
    >>> d = pd.DataFrame({"group": ["humans", "humans", "yoto"], "n_touches": [6, 8, 5]})
    >>> touches_distribution(d)[["group", "median", 5, 6, 7, 8]].values.tolist()
    [['humans', 7.0, 0, 1, 0, 1], ['yoto', 5.0, 1, 0, 0, 0]]
    """
    frame = trials[[group, "n_touches"]].copy()
    frame["n_touches"] = frame["n_touches"].astype(np.int64)
    frame[group] = frame[group].astype(str)
    stats = frame.groupby(group, sort=True)["n_touches"].agg(
        n_trials="size", mean="mean", sd="std", median="median", min="min", max="max")
    counts = pd.crosstab(frame[group], frame["n_touches"])
    if len(counts.columns):
        full = range(int(min(counts.columns)), int(max(counts.columns)) + 1)
        counts = counts.reindex(columns=list(full), fill_value=0)
    known = first_appearance(frame[group]) if order is None else order
    out = stats.join(counts).reindex(group_order(stats.index, known))
    out.index.name = group
    out.columns = [c if isinstance(c, str) else int(c) for c in out.columns]
    out["median"] = out["median"].astype("float64")
    return out.reset_index()


def touch_counts_check(trials: pd.DataFrame, touches: pd.DataFrame) -> pd.DataFrame:
    """Trials whose ``n_touches`` differs from the number of touch records they have.

    Only trials with at least one touch record are checked. Returns the trials'
    ``agent``, ``session``, ``trial``, ``n_touches`` and ``recorded``.

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"agent": ["a"], "session": ["1"], "trial": [1], "n_touches": [6]})
    >>> e = pd.DataFrame({"agent": ["a"] * 5, "session": ["1"] * 5, "trial": [1] * 5})
    >>> touch_counts_check(t, e)["recorded"].tolist()
    [5]
    """
    key = ["agent", "session", "trial"]
    if touches.empty:
        return pd.DataFrame(columns=[*key, "n_touches", "recorded"])
    recorded = touches.groupby(key, sort=True).size().rename("recorded").reset_index()
    recorded[key] = recorded[key].astype(object)
    left = trials[[*key, "n_touches"]].astype({"agent": object, "session": object,
                                                "trial": np.int64})
    recorded["trial"] = recorded["trial"].astype(np.int64)
    merged = left.merge(recorded, on=key, how="inner")
    bad = merged[merged["n_touches"].astype(np.int64) != merged["recorded"]]
    return bad.reset_index(drop=True)


# --- press forces (hardware) -----------------------------------------------------------

FORCE_COLUMNS = ("force_n", "peak_force_n", "depth_mm")
_SHORT = {"force_n": "force", "peak_force_n": "peak", "depth_mm": "depth",
          "ratio": "ratio"}


def force_distribution(touches: pd.DataFrame, run: str = "session") -> pd.DataFrame:
    """Distribution of the force at capture, the peak force and the depth, per robot run.

    Parameters
    ----------
    touches : pandas.DataFrame
        Touch records (the touches table's columns). Rows without a recorded peak force
        (human, synthetic and replay touches, old files) are left out.
    run : str
        Column naming the run (robot touches carry the run label in ``session``).

    Returns
    -------
    pandas.DataFrame
        One row per run with pressed touches: ``run``, ``n`` (touches), then for
        ``force`` (at capture, N), ``peak`` (N), ``depth`` (mm) and ``ratio`` (peak
        force / threshold, the overshoot; NaN where no threshold was recorded) the
        ``_median``, ``_p95`` (linear interpolation, numpy's default) and ``_max``;
        ``ratio_n`` counts the touches with a threshold. Empty (with these columns)
        when no touch has a recorded force.

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"session": ["r1", "r1", "r1", "p01"],
    ...                   "force_n": [3.0, 4.0, 5.0, None],
    ...                   "peak_force_n": [3.3, 4.4, 6.0, None],
    ...                   "force_threshold_n": [3.0, 4.0, 5.0, None],
    ...                   "depth_mm": [0.5, 1.0, 1.5, None]})
    >>> r = force_distribution(t)
    >>> r[["run", "n", "peak_median", "peak_max", "ratio_max"]].round(3).to_dict("records")
    [{'run': 'r1', 'n': 3, 'peak_median': 4.4, 'peak_max': 6.0, 'ratio_max': 1.2}]
    """
    stats = ("median", "p95", "max")
    columns = (["run", "n"] + [f"{_SHORT[c]}_{s}" for c in (*FORCE_COLUMNS, "ratio")
                               for s in stats] + ["ratio_n"])
    if touches.empty or "peak_force_n" not in touches:
        return pd.DataFrame(columns=columns)
    pressed = touches[touches["peak_force_n"].notna()].copy()
    if pressed.empty:
        return pd.DataFrame(columns=columns)
    threshold = (pressed["force_threshold_n"].astype("float64")
                 if "force_threshold_n" in pressed else pd.Series(np.nan, index=pressed.index))
    pressed["ratio"] = pressed["peak_force_n"].astype("float64") / threshold.where(threshold > 0)
    rows = []
    for name, group in pressed.groupby(run, sort=True):
        row: dict[str, object] = {"run": str(name), "n": len(group)}
        for column in (*FORCE_COLUMNS, "ratio"):
            values = group[column].astype("float64").dropna().to_numpy()
            short = _SHORT[column]
            if len(values):
                row[f"{short}_median"] = float(np.median(values))
                row[f"{short}_p95"] = float(np.percentile(values, 95))
                row[f"{short}_max"] = float(values.max())
            else:
                row.update({f"{short}_{s}": np.nan for s in stats})
        row["ratio_n"] = int(group["ratio"].notna().sum())
        rows.append(row)
    return pd.DataFrame(rows, columns=columns)
