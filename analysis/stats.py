"""Statistics: participants against each strategy on the same trials, and strategies together.

Every test here counts the participant as the independent unit: one person's 32
trials are not 32 people, and a claim that people differ from a robot must hold
for people, not only for the ones tested. In the order the report gives them:

- :func:`mixed_vs_participants` — the primary test: a logistic mixed model of
  the trials, clustered in participants and crossed with layouts
  (:func:`analysis.glmm.logistic_mixed`), the difference of the accuracies with
  its interval and p (t on participants − 1);
- :func:`paired_participants` — each participant's accuracy paired with the
  strategy's on that participant's trials: paired t-test and Wilcoxon;
- :func:`clustered_mcnemar` — McNemar's test for clustered matched pairs
  (Durkalski et al. 2003): the discordant pairs counted per participant;
- :func:`friedman_strategies` — the strategies against each other, blocks = the
  participants they were matched to (Cochran's Q is Friedman's test on 0/1
  outcomes; on the matched participants' accuracies it is the clustered version).

The pooled tests they replace (the exact McNemar on all pairs, Cochran's Q on all
trials) reject a true "people are as accurate as the robot" far more often than α
when participants differ (the README's power section): :func:`mcnemar_test`
stays, for one 2 × 2 table of independent pairs. pingouin ≥ 0.7 names its p-value
column ``p_val`` (``p-val`` before); the columns here are named independently of that.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy.stats import binomtest, chi2

from analysis.glmm import MIXED_COLUMNS, logistic_mixed
from analysis.groups import HUMANS, first_appearance, group_order, is_participant

__all__ = ["clustered_mcnemar", "durkalski_test", "friedman_strategies", "mcnemar_test",
           "mixed_vs_participants", "paired_participants"]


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


def _paired(trials: pd.DataFrame, carry: Sequence[str] = ()) -> pd.DataFrame:
    """Each matched robot trial next to its participant's trial (same participant, design
    trial); ``versus`` is the participant's group (humans or simulated participants);
    ``carry``: further columns of the participant's trial to keep (e.g. a site)."""
    keys = ["participant", "design_trial"]
    carry = [c for c in carry if c not in keys]
    has_design = trials["design_trial"].notna()
    human = trials[is_participant(trials) & has_design]
    if "group" in human:
        human = human.assign(versus=human["group"].astype(object))
    else:
        human = human.assign(versus=HUMANS)
    robot = trials[(trials["agent_kind"] == "robot") & trials["matched_to"].notna() & has_design]
    lhs = human[[*keys, *carry, "versus", "correct"]].astype(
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


def durkalski_test(human: np.ndarray, robot: np.ndarray, cluster: np.ndarray
                   ) -> dict[str, float]:
    r"""McNemar's test for clustered matched pairs (Durkalski et al. 2003).

    Parameters
    ----------
    human, robot : numpy.ndarray of 0/1
        The two outcomes of each pair.
    cluster : numpy.ndarray
        Each pair's cluster (the participant).

    Returns
    -------
    dict
        ``n_clusters``, ``chi2`` and ``p_val`` (χ² with 1 df); NaN with fewer than two
        clusters or no discordant pair.

    Notes
    -----
    With ``b_k`` and ``c_k`` the two kinds of discordant pair of cluster ``k`` and
    ``n_k`` its pairs, ``d_k = (b_k − c_k) / n_k``:
    :math:`X^2 = (\sum_k d_k)^2 / \sum_k d_k^2`, asymptotically χ²(1) in the number
    of clusters (Durkalski, Palesch, Lipsitz & Rust 2003, *Statistics in Medicine*
    22, 2417–2428; with ``d_k`` as shares, as R's ``clust.bin.pair`` computes it: equal
    clusters give the same statistic either way). Each cluster is one observation,
    its pairs may be correlated in any way, and the denominator is the variance of
    ``Σ d_k`` under the null (no centring), so with K clusters X² ≤ K and, against
    the paired t statistic of the ``d_k``, X² = K t² / (K − 1 + t²): the test is
    conservative with few clusters (its α at 6 participants is about 0.03).

    Examples
    --------
    >>> h = np.array([1, 1, 0, 1, 1, 1, 0, 1])
    >>> r = np.array([0, 1, 1, 0, 0, 0, 1, 1])
    >>> c = np.array([1, 1, 1, 1, 2, 2, 2, 2])
    >>> out = durkalski_test(h, r, c)   # d = (1/4, 1/4): X² = (1/2)² / (1/8) = 2
    >>> out["n_clusters"], round(out["chi2"], 6)
    (2, 2.0)
    """
    human = np.asarray(human, dtype=np.int64)
    robot = np.asarray(robot, dtype=np.int64)
    frame = pd.DataFrame({"c": np.asarray(cluster), "d": human - robot})
    d = frame.groupby("c", sort=True)["d"].mean().to_numpy(np.float64)
    denominator = float(np.sum(d ** 2))
    if len(d) < 2 or denominator == 0:
        return {"n_clusters": len(d), "chi2": np.nan, "p_val": np.nan}
    statistic = float(np.sum(d)) ** 2 / denominator
    return {"n_clusters": len(d), "chi2": statistic, "p_val": float(chi2.sf(statistic, df=1))}


def clustered_mcnemar(trials: pd.DataFrame, order: Sequence[str] | None = None
                      ) -> pd.DataFrame:
    """McNemar's test for clustered matched pairs: each strategy against the participants.

    A robot trial matched to participant ``p`` is paired with ``p``'s trial of
    the same design trial; the pairs are clustered in participants
    (:func:`durkalski_test`). Returns one row per participant group (``versus``:
    ``humans``, or ``simulated``) and strategy (``group``): ``n_units``
    (participants), ``n_pairs``, ``both_correct``, ``human_only``, ``robot_only``,
    ``both_wrong`` (pooled counts, for reading), ``chi2`` and ``p_val``; ``order``
    as in :func:`analysis.accuracy.accuracy`.

    Examples
    --------
    >>> import pandas as pd
    >>> t = pd.DataFrame({"agent_kind": ["human", "robot"], "participant": ["01", "01"],
    ...     "design_trial": [1, 1], "matched_to": pd.array([pd.NA, "01"], dtype="string"),
    ...     "group": ["humans", "variance"], "correct": [0, 1]})
    >>> clustered_mcnemar(t)[["versus", "group", "robot_only", "n_units"]].values.tolist()
    [['humans', 'variance', 1, 1]]
    """
    pairs = _paired(trials)
    rows = []
    for versus, group in _versus_groups(pairs, trials, order):
        part = pairs[(pairs["group"] == group) & (pairs["versus"] == versus)]
        h = part["correct_human"].to_numpy(np.int64)
        r = part["correct_robot"].to_numpy(np.int64)
        test = durkalski_test(h, r, part["participant"].astype(str).to_numpy())
        rows.append({"versus": versus, "group": group, "n_units": test["n_clusters"],
                     "n_pairs": len(part),
                     "both_correct": int(np.sum((h == 1) & (r == 1))),
                     "human_only": int(np.sum((h == 1) & (r == 0))),
                     "robot_only": int(np.sum((h == 0) & (r == 1))),
                     "both_wrong": int(np.sum((h == 0) & (r == 0))),
                     "chi2": test["chi2"], "p_val": test["p_val"]})
    columns = ["versus", "group", "n_units", "n_pairs", "both_correct", "human_only",
               "robot_only", "both_wrong", "chi2", "p_val"]
    return pd.DataFrame(rows, columns=columns)


def mixed_vs_participants(trials: pd.DataFrame, order: Sequence[str] | None = None,
                          shared: Sequence[str] = ("design_trial",),
                          confidence: float = 0.95) -> pd.DataFrame:
    """The primary test: a logistic mixed model of each strategy against the participants.

    On the matched pairs (as :func:`clustered_mcnemar`), the participants' trials and
    the strategy's are fitted together by :func:`analysis.glmm.logistic_mixed`:
    an intercept per participant on the participant's trials (their ability), one
    per participant on the runs matched to them (their budgets), one per layout
    (``shared``: the design trial, the same for both), crossed. The difference is
    the strategy's accuracy minus the participants', each averaged over people (or
    runs) and layouts like these; its interval and p use t with participants − 1
    degrees of freedom. A further crossed grouping (a site) is one more name in
    ``shared``: a column of the participants' trials.

    Returns one row per participant group (``versus``) and strategy (``group``), with
    the columns of :func:`analysis.glmm.logistic_mixed`; ``order`` as in
    :func:`analysis.accuracy.accuracy`. A pair (participant group, strategy) with
    fewer than two participants is left out.
    """
    pairs = _paired(trials, carry=shared)
    rows = []
    for versus, group in _versus_groups(pairs, trials, order):
        part = pairs[(pairs["group"] == group) & (pairs["versus"] == versus)]
        if part["participant"].nunique() < 2:
            continue
        keep = ["participant", "design_trial", *[c for c in shared if c != "design_trial"]]
        long = pd.concat([
            part[keep].assign(group=versus, correct=part["correct_human"].to_numpy()),
            part[keep].assign(group=f"robot:{group}", correct=part["correct_robot"].to_numpy())],
            ignore_index=True)
        row = logistic_mixed(long, versus=versus, shared=shared, confidence=confidence)
        rows.append(row.assign(group=group))
    if not rows:
        return pd.DataFrame(columns=MIXED_COLUMNS)
    return pd.concat(rows, ignore_index=True)


def friedman_strategies(trials: pd.DataFrame, order: Sequence[str] | None = None
                        ) -> pd.DataFrame:
    """The strategies against each other, blocks = the participants they were matched to.

    For each participant a strategy was matched to, each strategy's accuracy on the
    design trials every strategy did for that participant; Friedman's test across
    strategies with participants as blocks (``pingouin.friedman``, ties corrected).
    Cochran's Q is Friedman's test on single 0/1 outcomes; here the block is the
    participant, whose budgets all of the strategy's runs replay, not the trial.
    Unmatched runs have no participant: their trials are left out. Returns one
    row: ``n_strategies``, ``n_units``, ``n_trials`` (per strategy), ``Q``,
    ``dof``, ``p_val``; empty with fewer than two strategies or two participants.
    """
    import pingouin as pg

    columns = ["n_strategies", "n_units", "n_trials", "Q", "dof", "p_val"]
    robot = trials[(trials["agent_kind"] == "robot") & trials["design_trial"].notna()
                   & trials["participant"].notna()]
    robot = robot.assign(participant=robot["participant"].astype(str),
                         design_trial=robot["design_trial"].astype(object).astype(str),
                         group=robot["group"].astype(str),
                         correct=robot["correct"].astype(np.float64))
    counts = robot.groupby(["participant", "design_trial", "group"]).size().unstack(
        fill_value=0)
    if counts.shape[1] < 2:
        return pd.DataFrame(columns=columns)
    complete = counts.index[(counts == 1).all(axis=1)]
    keyed = robot.set_index(["participant", "design_trial"])
    data = keyed[keyed.index.isin(complete)].reset_index()
    acc = data.groupby(["participant", "group"], sort=True)["correct"].mean().reset_index()
    n_units = acc["participant"].nunique()
    if n_units < 2:
        return pd.DataFrame(columns=columns)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        result = pg.friedman(data=acc, dv="correct", within="group", subject="participant")
    return pd.DataFrame([{"n_strategies": counts.shape[1], "n_units": n_units,
                          "n_trials": len(complete), "Q": _value(result, "Q"),
                          "dof": int(_value(result, "ddof1", "dof")),
                          "p_val": _value(result, "p_unc", "p-unc")}], columns=columns)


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
