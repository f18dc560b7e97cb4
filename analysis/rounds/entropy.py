"""The prediction's entropy over rounds per strategy (the paper's Fig. 4, right panel).

The paper (Fig. 4, ``fig:active_perf``) plots the entropy of the prediction
against the round for each strategy and notes that *Variance* lowers it faster
than even *Entropy*. Here, from the rounds records:

- :func:`entropy_by_round` — per configuration, strategy and round, the mean
  entropy over the trials that reached the round and its 95 % t interval
  (trials are the independent samples: every trial of a run has its own seeds
  and layout);
- :func:`entropy_area` — per configuration and strategy, each trial's mean
  entropy over rounds 1..last (a lower mean after the same start = a faster
  decrease), with its t interval; and every pair of strategies' difference of
  those means with a Welch interval (unpaired, so it holds whether or not the
  strategies met the same layouts).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy import stats

from analysis.groups import first_appearance, group_order

__all__ = ["entropy_area", "entropy_by_round", "entropy_differences", "t_interval",
           "trial_entropy_areas"]


def t_interval(values: np.ndarray, confidence: float = 0.95) -> tuple[float, float, float, float]:
    """Mean, SD (ddof = 1) and the two-sided t interval of the mean of ``values``.

    Parameters
    ----------
    values : numpy.ndarray
        The sample (NaNs are not allowed).
    confidence : float
        Coverage of the interval.

    Returns
    -------
    tuple of float
        ``(mean, sd, low, high)``; SD and interval are NaN for fewer than two values.

    Examples
    --------
    >>> m, s, lo, hi = t_interval(np.array([1.0, 2.0, 3.0]))
    >>> m, s, round(float(lo), 4), round(float(hi), 4)
    (2.0, 1.0, -0.4841, 4.4841)
    """
    values = np.asarray(values, dtype=np.float64)
    n = len(values)
    mean = float(values.mean()) if n else float("nan")
    if n < 2:
        return mean, float("nan"), float("nan"), float("nan")
    sd = float(values.std(ddof=1))
    half = float(stats.t.ppf(0.5 + confidence / 2, n - 1)) * sd / np.sqrt(n)
    return mean, sd, mean - half, mean + half


def _joined(rounds: pd.DataFrame, trials: pd.DataFrame) -> pd.DataFrame:
    info = trials[["agent", "trial", "group", "configuration"]].astype(
        {"agent": object, "trial": np.int64, "group": object, "configuration": object})
    frame = rounds[["agent", "trial", "round", "entropy"]].astype(
        {"agent": object, "trial": np.int64, "round": np.int64, "entropy": np.float64})
    return frame.merge(info, on=["agent", "trial"], how="inner")


def _ordered(out: pd.DataFrame, trials: pd.DataFrame, order: Sequence[str] | None,
             extra: Sequence[str]) -> pd.DataFrame:
    known = first_appearance(trials["group"]) if order is None else order
    rank = {g: i for i, g in enumerate(group_order(out["group"], known))}
    out = out.assign(_o=out["group"].map(rank)).sort_values(
        ["configuration", "_o", *extra], kind="stable").drop(columns="_o")
    return out.reset_index(drop=True)


def entropy_by_round(rounds: pd.DataFrame, trials: pd.DataFrame, confidence: float = 0.95,
                     order: Sequence[str] | None = None) -> pd.DataFrame:
    """Mean entropy of the prediction per configuration, strategy and round, with its interval.

    Parameters
    ----------
    rounds : pandas.DataFrame
        Rounds records (``agent``, ``trial``, ``round``, ``entropy``).
    trials : pandas.DataFrame
        Robot trials with ``agent``, ``trial``, ``group`` (strategy) and
        ``configuration`` (e.g. :func:`analysis.load.sweep_set`); rounds join
        them on (``agent``, ``trial``), rounds of other trials are left out.
    confidence : float
        Coverage of the t interval of each mean.
    order : sequence of str, optional
        Strategy order of the output (default: as first met in ``trials``).

    Returns
    -------
    pandas.DataFrame
        One row per (``configuration``, ``group``, ``round``): ``n_trials`` (the
        trials that reached the round), ``mean``, ``sd`` (ddof = 1), ``ci_low``,
        ``ci_high`` (t interval of the mean over those trials; NaN for one trial).

    Examples
    --------
    >>> t = pd.DataFrame({"agent": ["v", "v"], "trial": [1, 2], "group": ["variance"] * 2,
    ...                   "configuration": ["c"] * 2})
    >>> r = pd.DataFrame({"agent": ["v"] * 4, "trial": [1, 1, 2, 2], "round": [0, 1, 0, 1],
    ...                   "entropy": [1.0, 0.5, 0.8, 0.1]})
    >>> e = entropy_by_round(r, t)
    >>> e["round"].tolist(), e["n_trials"].tolist(), e["mean"].round(6).tolist()
    ([0, 1], [2, 2], [0.9, 0.3])
    """
    columns = ["configuration", "group", "round", "n_trials", "mean", "sd", "ci_low", "ci_high"]
    frame = _joined(rounds, trials)
    if frame.empty:
        return pd.DataFrame(columns=columns)
    rows = []
    for (conf, group, rnd), part in frame.groupby(["configuration", "group", "round"],
                                                  sort=True):
        mean, sd, low, high = t_interval(part["entropy"].to_numpy(), confidence)
        rows.append((conf, group, int(rnd), len(part), mean, sd, low, high))
    return _ordered(pd.DataFrame(rows, columns=columns), trials, order, ["round"])


def _trial_areas(frame: pd.DataFrame) -> pd.DataFrame:
    later = frame[frame["round"] >= 1]
    return later.groupby(["configuration", "group", "agent", "trial"], sort=True)[
        "entropy"].mean().rename("area").reset_index()


def trial_entropy_areas(rounds: pd.DataFrame, trials: pd.DataFrame) -> pd.DataFrame:
    """Each trial's entropy at round 0 and its mean entropy over rounds 1..last.

    Parameters
    ----------
    rounds, trials : pandas.DataFrame
        As :func:`entropy_by_round`.

    Returns
    -------
    pandas.DataFrame
        One row per trial with a round after round 0: ``configuration``,
        ``strategy``, ``agent``, ``trial``, ``start``, ``area``.
    """
    frame = _joined(rounds, trials)
    areas = _trial_areas(frame)
    start = frame[frame["round"] == 0].set_index(["agent", "trial"])["entropy"]
    areas["start"] = start.reindex(pd.MultiIndex.from_frame(areas[["agent", "trial"]])).to_numpy()
    return areas.rename(columns={"group": "strategy"})[
        ["configuration", "strategy", "agent", "trial", "start", "area"]]


def entropy_area(rounds: pd.DataFrame, trials: pd.DataFrame, confidence: float = 0.95,
                 order: Sequence[str] | None = None) -> pd.DataFrame:
    """Each strategy's mean over trials of the trial's mean entropy over rounds 1..last.

    A strategy that lowers the entropy faster from the same round-0 start has a
    lower value. Trials without a round after round 0 (YOTO, budget 5) do not count.

    Parameters
    ----------
    rounds, trials : pandas.DataFrame
        As :func:`entropy_by_round`.
    confidence : float
        Coverage of the t interval.
    order : sequence of str, optional
        Strategy order of the output.

    Returns
    -------
    pandas.DataFrame
        One row per (``configuration``, ``group``) with rounds after round 0:
        ``n_trials``, ``start`` (mean entropy at round 0 of those trials),
        ``mean``, ``sd``, ``ci_low``, ``ci_high``.

    Examples
    --------
    >>> t = pd.DataFrame({"agent": ["v", "v"], "trial": [1, 2], "group": ["variance"] * 2,
    ...                   "configuration": ["c"] * 2})
    >>> r = pd.DataFrame({"agent": ["v"] * 6, "trial": [1, 1, 1, 2, 2, 2],
    ...                   "round": [0, 1, 2] * 2, "entropy": [1.0, 0.6, 0.2, 1.0, 0.2, 0.2]})
    >>> a = entropy_area(r, t)
    >>> int(a["n_trials"].iloc[0]), float(a["start"].iloc[0]), round(float(a["mean"].iloc[0]), 6)
    (2, 1.0, 0.3)
    """
    columns = ["configuration", "group", "n_trials", "start", "mean", "sd", "ci_low", "ci_high"]
    frame = _joined(rounds, trials)
    areas = _trial_areas(frame)
    if areas.empty:
        return pd.DataFrame(columns=columns)
    start = frame[frame["round"] == 0].set_index(["agent", "trial"])["entropy"]
    rows = []
    for (conf, group), part in areas.groupby(["configuration", "group"], sort=True):
        mean, sd, low, high = t_interval(part["area"].to_numpy(), confidence)
        first = start.reindex(pd.MultiIndex.from_frame(part[["agent", "trial"]])).mean()
        rows.append((conf, group, len(part), float(first), mean, sd, low, high))
    return _ordered(pd.DataFrame(rows, columns=columns), trials, order, [])


def entropy_differences(rounds: pd.DataFrame, trials: pd.DataFrame, confidence: float = 0.95,
                        order: Sequence[str] | None = None) -> pd.DataFrame:
    """Every pair of strategies' difference of :func:`entropy_area`, with a Welch interval.

    Parameters
    ----------
    rounds, trials : pandas.DataFrame
        As :func:`entropy_by_round`.
    confidence : float
        Coverage of the Welch t interval of the difference.
    order : sequence of str, optional
        Strategy order: each pair is (earlier, later) in it.

    Returns
    -------
    pandas.DataFrame
        One row per configuration and pair: ``group_a``, ``group_b``, ``n_a``,
        ``n_b``, ``diff`` (mean of a − mean of b; negative: a lowers the entropy
        faster), ``ci_low``, ``ci_high`` (Welch–Satterthwaite), ``p_val`` (Welch t test).

    Examples
    --------
    >>> t = pd.DataFrame({"agent": ["v", "v", "e", "e"], "trial": [1, 2, 1, 2],
    ...                   "group": ["variance"] * 2 + ["entropy"] * 2,
    ...                   "configuration": ["c"] * 4})
    >>> r = pd.DataFrame({"agent": ["v", "v", "e", "e"], "trial": [1, 2, 1, 2],
    ...                   "round": [1] * 4, "entropy": [0.1, 0.3, 0.5, 0.9]})
    >>> round(float(entropy_differences(r, t)["diff"].iloc[0]), 6)
    -0.5
    """
    columns = ["configuration", "group_a", "group_b", "n_a", "n_b", "diff", "ci_low", "ci_high",
               "p_val"]
    areas = _trial_areas(_joined(rounds, trials))
    rows = []
    known = first_appearance(trials["group"]) if order is None else order
    for conf, part in areas.groupby("configuration", sort=True):
        groups = group_order(part["group"], known)
        for i, a in enumerate(groups):
            for b in groups[i + 1:]:
                x = part.loc[part["group"] == a, "area"].to_numpy(np.float64)
                y = part.loc[part["group"] == b, "area"].to_numpy(np.float64)
                rows.append((conf, a, b, len(x), len(y), *_welch(x, y, confidence)))
    return pd.DataFrame(rows, columns=columns)


def _welch(x: np.ndarray, y: np.ndarray, confidence: float) -> tuple[float, float, float, float]:
    diff = float(x.mean() - y.mean())
    if len(x) < 2 or len(y) < 2:
        return diff, float("nan"), float("nan"), float("nan")
    vx, vy = x.var(ddof=1) / len(x), y.var(ddof=1) / len(y)
    se = float(np.sqrt(vx + vy))
    if se == 0:
        return diff, diff, diff, 1.0 if diff == 0 else 0.0
    df = (vx + vy) ** 2 / (vx ** 2 / (len(x) - 1) + vy ** 2 / (len(y) - 1))
    half = float(stats.t.ppf(0.5 + confidence / 2, df)) * se
    p = float(2 * stats.t.sf(abs(diff) / se, df))
    return diff, diff - half, diff + half, p
