"""One group against another on trials clustered in units: the model, its accuracies, its test.

:func:`logistic_mixed` (a tidy frame in, one tidy row out) fits the model of
:func:`mixed_terms` with :func:`analysis.glmm.laplace.fit_logistic_glmm` and reports the
difference of the two groups' population-averaged accuracies (:func:`difference_test`):
the primary test of participants against a strategy (:mod:`analysis.stats`), and the
one ``tart power --tests mixed`` simulates. Why this model and this test:
``docs/analysis.md``, "Which test answers which question".
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy import stats
from scipy.special import expit

from analysis.glmm.laplace import GlmmFit, Intercepts, fit_logistic_glmm

__all__ = ["MIXED_COLUMNS", "difference_test", "fit_mixed", "logistic_mixed",
           "marginal_difference", "mixed_terms", "population_accuracy"]


_NODES, _WEIGHTS = np.polynomial.hermite_e.hermegauss(40)
_WEIGHTS = _WEIGHTS / _WEIGHTS.sum()


def population_accuracy(eta: float, sd: float) -> float:
    """``E[expit(eta + sd · Z)]``, ``Z ~ Normal(0, 1)``: the accuracy averaged over a population.

    Gauss–Hermite quadrature with 40 nodes (exact to 1e-12 for the SDs of a study).

    Examples
    --------
    >>> round(population_accuracy(0.0, 2.0), 12), round(population_accuracy(1.0, 0.0), 6)
    (0.5, 0.731059)
    """
    return float((_WEIGHTS * expit(eta + sd * _NODES)).sum())


def marginal_difference(fit: GlmmFit, group: str, versus_terms: Sequence[int],
                        group_terms: Sequence[int], versus_index: int = 0
                        ) -> tuple[float, float, float, float]:
    """The population-averaged accuracies of two groups and the SE of their difference.

    The accuracy of a group is averaged over the random effects on its rows
    (:func:`population_accuracy` with the SDs of those terms added in squares):
    for the participants, over people and layouts like these; for a strategy,
    over its runs and the same layouts. The SE is the delta method with the joint
    covariance of (σ, β) (:attr:`GlmmFit.covariance`), so it carries the uncertainty
    of the participants' spread.

    Parameters
    ----------
    fit : GlmmFit
        A fit whose first fixed effect is the intercept (the ``versus`` group) and
        which has a fixed effect named ``group`` (its difference in log-odds).
    group : str
        The fixed effect of the other group.
    versus_terms, group_terms : sequence of int
        Indices (into ``fit.sd``) of the terms on each group's rows.
    versus_index : int
        Index of the intercept in ``fit.beta``.

    Returns
    -------
    (accuracy_versus, accuracy_group, difference, se)
        ``difference = accuracy_group − accuracy_versus``.
    """
    k = len(fit.sd)
    j = fit.names.index(group)

    def accuracies(x: np.ndarray) -> tuple[float, float]:
        sd, beta = x[:k], x[k:]
        a = population_accuracy(beta[versus_index], math.sqrt(sum(sd[i] ** 2
                                                                  for i in versus_terms)))
        b = population_accuracy(beta[versus_index] + beta[j],
                                math.sqrt(sum(sd[i] ** 2 for i in group_terms)))
        return a, b

    x = np.concatenate([fit.sd, fit.beta])
    a, b = accuracies(x)
    grad = np.zeros(len(x))
    for i in range(len(x)):
        e = np.zeros(len(x))
        e[i] = 1e-6
        hi, lo = accuracies(x + e), accuracies(x - e)
        grad[i] = ((hi[1] - hi[0]) - (lo[1] - lo[0])) / 2e-6
    se = math.sqrt(max(float(grad @ fit.covariance @ grad), 0.0))
    return a, b, b - a, se


MIXED_COLUMNS = ["versus", "group", "n_units", "n_trials", "accuracy_versus",
                 "accuracy_group", "difference", "se", "ci_low", "ci_high", "T", "dof",
                 "p_val", "odds_ratio", "or_ci_low", "or_ci_high", "sd_units_versus",
                 "sd_units_group", "sd_shared", "singular", "loglik"]
"""The columns of :func:`logistic_mixed`."""


def logistic_mixed(data: pd.DataFrame, dv: str = "correct", group: str = "group",
                   versus: str | None = None, unit: str = "participant",
                   shared: Sequence[str] = ("design_trial",), confidence: float = 0.95
                   ) -> pd.DataFrame:
    """Logistic mixed model of one group against another on trials clustered in units.

    ``dv ~ group + (0 + versus | unit) + (0 + group | unit) + (1 | shared_1) + ...``
    in lme4's notation: each group's level (fixed), an intercept per unit with its
    own SD in each group (a participant's ability on the participant's trials; on
    a strategy's rows, the run matched to that participant: its budgets), and one
    intercept per level of each ``shared`` grouping (the layout: its difficulty,
    the same for every agent), crossed with the units.

    Parameters
    ----------
    data : pandas.DataFrame
        One row per trial with ``dv`` (0/1), ``group``, ``unit`` and the ``shared``
        columns. ``group`` takes two values.
    dv, group, unit : str
        Column names.
    versus : str, optional
        The reference value of ``group`` (default: the first met).
    shared : sequence of str
        Groupings whose intercepts are shared by both groups' rows (crossed random
        effects): the layout, and e.g. a site.
    confidence : float
        Coverage of the intervals.

    Returns
    -------
    pandas.DataFrame
        One row: ``versus``, ``group``, ``n_units``, ``n_trials``,
        ``accuracy_versus`` and ``accuracy_group`` (the model's accuracies averaged
        over units and layouts like these), ``difference`` (group − versus), ``se``,
        ``ci_low``/``ci_high`` (clipped to [−1, 1]), ``T`` (difference / se),
        ``dof`` (units − 1: the difference's variance is the units' spread),
        ``p_val`` (two-sided, t with ``dof``; the test's columns NaN where a group is
        right or wrong on every trial: no finite log odds), ``odds_ratio`` (the group's against a
        typical unit of ``versus``: ``exp(β)``) with ``or_ci_low``/``or_ci_high`` (t with ``dof``),
        ``sd_units_versus``, ``sd_units_group`` (the units' SDs in log-odds),
        ``sd_shared`` (the shared groupings' SDs, ``;``-separated in their order),
        ``singular`` (terms estimated at SD 0, ``;``-separated) and ``loglik``.

    Examples
    --------
    >>> import pandas as pd
    >>> rng = np.random.default_rng(1)
    >>> rows = [{"participant": p, "design_trial": t, "group": g,
    ...          "correct": int(rng.random() < (0.6 if g == "humans" else 0.9))}
    ...         for p in range(8) for t in range(16) for g in ("humans", "robot")]
    >>> r = logistic_mixed(pd.DataFrame(rows)).iloc[0]
    >>> r["versus"], r["group"], int(r["n_units"]), int(r["dof"]), bool(r["p_val"] < 0.05)
    ('humans', 'robot', 8, 7, True)
    """
    fit, versus, other, n_units = fit_mixed(data, dv, group, versus, unit, shared)
    test = difference_test(fit, n_units, confidence)
    log_or, se_or, quantile = float(fit.beta[1]), float(fit.se[1]), test.pop("quantile")
    observed = data.groupby(group)[dv].mean()
    if observed.isin([0.0, 1.0]).any():
        # separation: a group right (or wrong) on every trial has no finite log odds, and the
        # Wald test of its estimate is no test at all (two participants of one trial each,
        # all the robot's right: "p = 3e-5"); the levels stand, the test is not given
        test.update(se=math.nan, ci_low=math.nan, ci_high=math.nan, T=math.nan,
                    p_val=math.nan)
        se_or = math.nan
    row = {"versus": versus, "group": other, "n_units": n_units, "n_trials": fit.n_obs,
           **test, "odds_ratio": _exp(log_or),
           "or_ci_low": _exp(log_or - quantile * se_or),
           "or_ci_high": _exp(log_or + quantile * se_or),
           "sd_units_versus": float(fit.sd[0]), "sd_units_group": float(fit.sd[1]),
           "sd_shared": ";".join(f"{v:.6g}" for v in fit.sd[2:]),
           "singular": ";".join(fit.singular), "loglik": fit.loglik}
    return pd.DataFrame([row], columns=MIXED_COLUMNS)


def _exp(x: float) -> float:
    """``exp(x)``, infinite past a float's range: with two participants of one trial each
    (``tart demo --trials 1``) every answer can be right on one side, and a log odds ratio's
    interval reaches hundreds."""
    return math.exp(x) if x < 709.0 or math.isnan(x) else math.inf


def mixed_terms(is_other: np.ndarray, unit_codes: np.ndarray, n_units: int,
                shared: Sequence[tuple[str, np.ndarray, int]] = (),
                names: tuple[str, str] = ("units:versus", "units:group")
                ) -> list[Intercepts]:
    """The random-effect terms of :func:`logistic_mixed`: per unit and group, then shared.

    Parameters
    ----------
    is_other : numpy.ndarray
        1 on the other group's rows (the strategy's), 0 on the reference group's.
    unit_codes : numpy.ndarray of int
        Each row's unit (the participant; for a strategy's row, the one it was matched
        to), ``0 .. n_units − 1``.
    n_units : int
        Number of units.
    shared : sequence of (name, codes, n_levels)
        Groupings shared by both groups' rows (the layout; a site).
    names : (str, str)
        Names of the two per-unit terms.
    """
    is_other = np.asarray(is_other, dtype=np.float64)
    return [Intercepts(names[0], unit_codes, n_units, 1 - is_other),
            Intercepts(names[1], unit_codes, n_units, is_other),
            *(Intercepts(name, codes, size) for name, codes, size in shared)]


def difference_test(fit: GlmmFit, n_units: int, confidence: float = 0.95) -> dict[str, float]:
    """The test :func:`logistic_mixed` reports, from a fit of :func:`mixed_terms`' model.

    Returns ``accuracy_versus``, ``accuracy_group``, ``difference``, ``se``,
    ``ci_low``, ``ci_high`` (clipped to [−1, 1]), ``T``, ``dof`` (``n_units − 1``),
    ``p_val`` and the t ``quantile`` of the interval (NaN without degrees of freedom).
    """
    shared_idx = list(range(2, len(fit.terms)))
    a, b, diff, se = marginal_difference(fit, fit.names[1], [0, *shared_idx], [1, *shared_idx])
    dof = n_units - 1
    quantile = float(stats.t.ppf(0.5 + confidence / 2, dof)) if dof > 0 else math.nan
    t_value = diff / se if se > 0 else math.nan
    p = float(2 * stats.t.sf(abs(t_value), dof)) if dof > 0 and se > 0 else math.nan
    return {"accuracy_versus": a, "accuracy_group": b, "difference": diff, "se": se,
            "ci_low": max(diff - quantile * se, -1.0), "ci_high": min(diff + quantile * se, 1.0),
            "T": t_value, "dof": dof, "p_val": p, "quantile": quantile}


def fit_mixed(data: pd.DataFrame, dv: str = "correct", group: str = "group",
              versus: str | None = None, unit: str = "participant",
              shared: Sequence[str] = ("design_trial",)) -> tuple[GlmmFit, str, str, int]:
    """The fit behind :func:`logistic_mixed` (same parameters): the model and its labels.

    Returns
    -------
    (fit, versus, group, n_units)
        The :class:`GlmmFit` (fixed effects ``(Intercept)`` and the other group's name;
        terms ``unit:versus``, ``unit:group``, then the ``shared`` groupings), the
        two values of ``group`` and the number of units.
    """
    shared = [shared] if isinstance(shared, str) else list(shared)
    columns = [dv, group, unit, *shared]
    missing = [c for c in columns if c not in data.columns]
    if missing:
        raise ValueError(f"logistic_mixed: no column {missing[0]!r}")
    frame = data[columns].dropna()
    levels = list(dict.fromkeys(frame[group].astype(str)))
    if versus is None and levels:
        versus = levels[0]
    others = [g for g in levels if g != versus]
    if versus not in levels or len(others) != 1:
        raise ValueError(f"logistic_mixed: {group!r} must take two values, one of them "
                         f"{versus!r}; it takes {levels}")
    other = others[0]
    is_other = (frame[group].astype(str) == other).to_numpy(np.float64)
    y = frame[dv].astype("float64").to_numpy()
    units, unit_codes = np.unique(frame[unit].astype(str).to_numpy(), return_inverse=True)
    groupings = []
    for name in shared:
        values, codes = np.unique(frame[name].astype(str).to_numpy(), return_inverse=True)
        groupings.append((name, codes, len(values)))
    terms = mixed_terms(is_other, unit_codes, len(units), groupings,
                        names=(f"{unit}:{versus}", f"{unit}:{other}"))
    x_fixed = np.column_stack([np.ones(len(y)), is_other])
    fit = fit_logistic_glmm(y, x_fixed, terms, names=("(Intercept)", other))
    return fit, versus, other, len(units)
