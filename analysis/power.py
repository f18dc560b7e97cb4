"""Power analysis by simulation: how many participants does a study need?

``tart power`` answers it for the two comparisons the report makes between
participants and a robot strategy matched to them, and gives each test's power
*and* its type I error (the share of studies it rejects when the robot is exactly
as accurate as the participants' mean: ``--robot`` set to ``--humans``).

**Accuracy.** Each of ``n`` participants does ``n_trials`` trials and the robot
repeats every one of them (matched runs, as ``tart robot run --matched-to``).
A participant's accuracy is drawn around ``p_participants`` and a matched
robot run's around ``p_robot``; the spread between agents follows the same
convention as the simulated participants (:mod:`study.simulate`): the given SD
is that of the *observed* accuracies, and the true spread is what is left after
the binomial variance of ``n_trials`` trials (none when the SD is below that
floor). Layouts may differ in difficulty as the simulator's do with a
fabric-similarity matrix (``--similarity``): trial ``t`` of every agent has the
logit offset ``−o_t`` and an agent of accuracy ``a`` succeeds on it with
probability ``sigmoid(θ − o_t)``, ``θ`` solving ``mean_t sigmoid(θ − o_t) = a``
(the simulator's step 1–3, ``o_t = difficulty_slope · z_t``); ``layout_sd``
draws the ``o_t`` of each simulated study from ``Normal(0, layout_sd)``
(the simulator's ``z_t`` have SD 1 and its slope is 0.8), ``layout_offsets``
fixes them. The same layouts are hard for participants and robot alike, which
correlates their outcomes on a trial. Each simulated study is analysed with the
report's tests, the participant the unit of each (:mod:`analysis.stats`):

- ``mixed``: the logistic mixed model (:func:`analysis.glmm.logistic_mixed`'s
  model and test, fitted to every simulated study: about 20–60 ms each);
- ``ttest`` and ``wilcoxon``: on the per-participant accuracy differences (the
  report's exact/approximate Wilcoxon choice);
- ``mcnemar``: McNemar's test for clustered matched pairs (Durkalski 2003,
  :func:`analysis.stats.durkalski_test`).

The exact McNemar test on all pooled pairs is not offered: with participants as
different as the paper's it rejects a true null in about a fifth of the studies
(one participant's trials are not independent pairs); :func:`mcnemar_exact_power`
keeps its power for independent pairs.

**Jensen–Shannon distance.** Whether participants explore more like each other
than like a strategy: per participant ``d_i`` = mean JS distance to the
strategy − mean JS distance to the other participants (both in the report's
JS tables), ``d_i ~ Normal(js_difference, js_sd)`` across participants, tested
with a one-sample t-test and a Wilcoxon test of ``d_i = 0``. ``js_sd`` is the
between-participant SD of that difference — measure it on a pilot (or on
simulated participants) and give it.

**Defaults: the paper's human study** (section IV-C, its table of final
accuracies, label ``table:experiment_acc``, the suite's Table II): 32 trials
per participant, participants 66.88 % ± 16.93 % (``p_participants`` 0.669, the
abstract's 66.9 %; ``sd_participants`` 0.1693), Variance 90.00 %
(``p_robot`` 0.90). Of the participants' 16.93 %, the binomial floor of 32
trials is ``sqrt(0.669 · 0.331 / 32)`` = 8.3 points, so the true spread
between participants is ``sqrt(16.93² − 8.3²)`` = 14.7 points. The paper does
not say what its robot columns' ± (Variance ± 15.24 %) are taken over, so
``sd_robot`` defaults to 0: matched runs differ by the binomial spread alone.

Power is the share of ``n_sim`` simulated studies with ``p < alpha``, with its
Monte-Carlo standard error ``sqrt(power (1 − power) / n_sim)``. Same seed, same
table: every ``n`` uses its own generator seeded from ``(seed, n)``.

**The command's options** are one pydantic model,
:class:`analysis.power_settings.PowerSettings` (each option's default and check
declared once); :func:`power_study` runs it.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np
import pandas as pd
from scipy import stats
from scipy.special import expit

from analysis.power_settings import PowerSettings
from protocols import TartError

__all__ = ["FAST_TESTS", "POWER_TESTS", "mcnemar_exact_power", "pooled_mcnemar_p",
           "power_accuracy", "power_js", "power_study", "power_table", "simulated_studies"]

POWER_TESTS: tuple[str, ...] = ("mixed", "ttest", "wilcoxon", "mcnemar")
"""Every accuracy test ``tart power`` simulates, the primary test first."""

FAST_TESTS: tuple[str, ...] = ("ttest", "wilcoxon", "mcnemar")
"""The tests simulated in milliseconds for thousands of studies (the mixed model fits
each study: opt in with ``--tests``)."""

def power_study(settings: PowerSettings) -> pd.DataFrame:
    """Both comparisons of ``tart power`` for one option set: power and type I error.

    Parameters
    ----------
    settings : PowerSettings
        The validated options.

    Returns
    -------
    pandas.DataFrame
        The rows of :func:`power_accuracy` followed by those of :func:`power_js`, each
        with ``type_i`` and ``type_i_se``: the same test's rejection rate and its
        Monte-Carlo SE at the null (the robot as accurate as the participants; a JS
        difference of 0), from studies simulated apart.

    Examples
    --------
    >>> r = power_study(PowerSettings(participants=(6,), sims=50))
    >>> sorted(set(r["comparison"])), list(r["test"])
    (['accuracy', 'js'], ['ttest', 'wilcoxon', 'mcnemar', 'ttest', 'wilcoxon'])
    """
    s = settings
    common = {"sd_participants": s.humans_sd, "sd_robot": s.robot_sd, "n_trials": s.trials,
              "alpha": s.alpha, "n_sim": s.sims, "seed": s.seed, "tests": s.tests,
              "layout_sd": s.layout_sd, "workers": s.workers}
    accuracy = power_accuracy(s.participants, s.humans, s.robot, **common)
    null = (accuracy if s.robot == s.humans else
            power_accuracy(s.participants, s.humans, s.humans, **{**common, "seed": s.seed + 1}))
    js = power_js(s.participants, s.js_difference, s.js_sd, s.alpha, s.sims, s.seed)
    js_null = (js if s.js_difference == 0 else
               power_js(s.participants, 0.0, s.js_sd, s.alpha, s.sims, s.seed + 1))
    out = []
    for power, at_null in ((accuracy, null), (js, js_null)):
        keyed = at_null.set_index(["n_participants", "test"])
        out.append(power.assign(
            type_i=[float(keyed.at[(n, t), "power"]) for n, t in
                    zip(power["n_participants"], power["test"], strict=True)],
            type_i_se=[float(keyed.at[(n, t), "mc_se"]) for n, t in
                       zip(power["n_participants"], power["test"], strict=True)]))
    return pd.concat(out, ignore_index=True)


def _true_sd(observed_sd: float, p: float, n_trials: int) -> float:
    return math.sqrt(max(observed_sd ** 2 - p * (1 - p) / n_trials, 0.0))


def _abilities(rng: np.random.Generator, shape: tuple[int, int], p: float, sd: float,
               n_trials: int) -> np.ndarray:
    spread = _true_sd(sd, p, n_trials)
    if spread == 0:
        return np.full(shape, p)
    return np.clip(rng.normal(p, spread, size=shape), 0.0, 1.0)


def _trial_probabilities(ability: np.ndarray, offsets: np.ndarray | None) -> np.ndarray:
    """P(correct) of each agent on each layout: ``sigmoid(θ − o_t)``, θ matching the ability.

    ``ability`` is (sims, agents), ``offsets`` (sims, trials) or None (every layout alike:
    the ability itself on every trial). Newton's method on θ, vectorised.
    """
    if offsets is None:
        return ability[..., None]
    a = np.clip(ability, 1e-4, 1 - 1e-4)[..., None]
    o = offsets[:, None, :]
    theta = np.log(a / (1 - a))
    for _ in range(60):
        p = expit(theta - o)
        gap = p.mean(axis=2, keepdims=True) - a
        step = gap / np.maximum((p * (1 - p)).mean(axis=2, keepdims=True), 1e-12)
        theta = theta - step
        if np.abs(gap).max() < 1e-12:
            break
    return np.where(ability[..., None] <= 0, 0.0,
                    np.where(ability[..., None] >= 1, 1.0, expit(theta - o)))


def _ttest_p(d: np.ndarray) -> np.ndarray:
    """Two-sided one-sample t-test of each row of ``d`` against 0 (NaN when all equal)."""
    n = d.shape[1]
    mean = d.mean(axis=1)
    sd = d.std(axis=1, ddof=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = mean / (sd / math.sqrt(n))
    p = 2 * stats.t.sf(np.abs(t), df=n - 1)
    return np.where(sd > 0, p, np.where(mean != 0, 0.0, 1.0))


@functools.lru_cache(maxsize=64)
def _signed_rank_null(m: int) -> tuple[np.ndarray, np.ndarray]:
    """P(W+ <= w) and P(W+ >= w), w = 0..m(m+1)/2, of the signed-rank sum of m untied ranks."""
    counts = np.zeros(m * (m + 1) // 2 + 1)
    counts[0] = 1.0
    for k in range(1, m + 1):  # each rank k is in W+ or not: counts(w) += counts(w - k)
        counts[k:] = counts[k:] + counts[:-k].copy()
    pmf = counts / counts.sum()
    return np.cumsum(pmf), np.cumsum(pmf[::-1])[::-1]


def _wilcoxon_p(d: np.ndarray) -> np.ndarray:
    """Two-sided Wilcoxon signed-rank p-value of each row of ``d``, as the report computes it.

    The report's choice (:func:`analysis.stats._wilcoxon_method`, R's
    ``wilcox.test``): exact below 50 pairs without ties or zero differences,
    else the normal approximation with tie and continuity correction, zeros
    dropped (``scipy.stats.wilcoxon(zero_method="wilcox")``); vectorised over
    rows (the tests compare it with scipy's row by row). 1 when every
    difference is 0.
    """
    d = np.asarray(d, dtype=np.float64)
    size = d.shape[1]
    magnitude = np.where(d != 0, np.abs(d), np.nan)
    ranks = stats.rankdata(magnitude, axis=1, nan_policy="omit")
    nonzero = (d != 0).sum(axis=1)
    r_plus = np.nansum(np.where(d > 0, ranks, 0.0), axis=1)
    ordered = np.sort(magnitude, axis=1)
    tied = np.any(ordered[:, 1:] == ordered[:, :-1], axis=1)
    ties = np.zeros(len(d))
    for i in np.flatnonzero(tied):
        _, counts = np.unique(magnitude[i][~np.isnan(magnitude[i])], return_counts=True)
        ties[i] = float(np.sum(counts ** 3 - counts))
    out = np.ones(len(d))
    exact = (nonzero == size) & ~tied & (size < 50)
    if exact.any():
        cdf, sf = _signed_rank_null(size)
        w = r_plus[exact].round().astype(np.int64)
        out[exact] = np.minimum(1.0, 2 * np.minimum(cdf[w], sf[w]))
    approx = ~exact & (nonzero > 0)
    n = nonzero[approx].astype(np.float64)
    mean = n * (n + 1) / 4
    var = n * (n + 1) * (2 * n + 1) / 24 - ties[approx] / 48
    diff = r_plus[approx] - mean
    diff = diff - 0.5 * np.sign(diff)
    with np.errstate(divide="ignore", invalid="ignore"):
        z = np.where(var > 0, diff / np.sqrt(var), 0.0)
    out[approx] = 2 * stats.norm.sf(np.abs(z))
    return out


def _mcnemar_p(b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """Exact two-sided McNemar p-values (binomial test of b of b + c against 1/2)."""
    n = b + c
    low = np.minimum(b, c)
    p = np.minimum(1.0, 2 * stats.binom.cdf(low, n, 0.5))
    return np.where(n > 0, p, 1.0)


def _durkalski_p(d: np.ndarray) -> np.ndarray:
    """McNemar for clustered pairs of each row of per-participant differences ``d``
    (:func:`analysis.stats.durkalski_test`: ``d_k = (b_k − c_k) / n_k``); 1 with no
    discordant pair."""
    denominator = (d ** 2).sum(axis=1)
    with np.errstate(divide="ignore", invalid="ignore"):
        statistic = np.where(denominator > 0, d.sum(axis=1) ** 2 / denominator, 0.0)
    return stats.chi2.sf(statistic, df=1)


def _mixed_p(study: tuple[np.ndarray, np.ndarray]) -> float:
    """The mixed model's p of one simulated study (participants' and robot's outcomes)."""
    from analysis.glmm import difference_test, fit_logistic_glmm, mixed_terms

    h, r = study
    n, trials = h.shape
    unit = np.tile(np.repeat(np.arange(n), trials), 2)
    layout = np.tile(np.arange(trials), 2 * n)
    robot = np.repeat([0.0, 1.0], n * trials)
    y = np.concatenate([h.ravel(), r.ravel()]).astype(np.float64)
    terms = mixed_terms(robot, unit, n, [("layout", layout, trials)])
    fit = fit_logistic_glmm(y, np.column_stack([np.ones(len(y)), robot]), terms,
                            names=("(Intercept)", "robot"))
    p = difference_test(fit, n)["p_val"]
    return 1.0 if math.isnan(p) else p


def _mixed_ps(h: np.ndarray, r: np.ndarray, workers: int) -> np.ndarray:
    """The mixed model's p of every simulated study, in ``workers`` processes."""
    from threadpoolctl import threadpool_limits

    studies = [(h[i], r[i]) for i in range(len(h))]
    if workers <= 1:
        with threadpool_limits(1):  # tiny matrices: BLAS threads only wait on each other
            return np.array([_mixed_p(st) for st in studies])
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor

    context = multiprocessing.get_context("fork")
    with ProcessPoolExecutor(workers, mp_context=context, initializer=_one_thread) as pool:
        return np.array(list(pool.map(_mixed_p, studies, chunksize=max(1, len(studies)
                                                                        // (8 * workers)))))


def _one_thread() -> None:
    from threadpoolctl import threadpool_limits

    threadpool_limits(1)


def simulated_studies(n: int, p_participants: float = 0.669, p_robot: float = 0.90,
                      sd_participants: float = 0.1693, sd_robot: float = 0.0,
                      n_trials: int = 32, n_sim: int = 2000, seed: int = 0,
                      layout_sd: float = 0.0, layout_offsets: Sequence[float] | None = None
                      ) -> tuple[np.ndarray, np.ndarray]:
    """The simulated studies :func:`power_accuracy` analyses (same arguments, same draws).

    Returns
    -------
    (participants, robot) : numpy.ndarray of bool, shape (n_sim, n, n_trials)
        Each study's outcomes: participant ``i``'s trial ``t`` and the robot's trial
        matched to it.

    Examples
    --------
    >>> h, r = simulated_studies(6, n_sim=3)
    >>> h.shape, r.shape, h.dtype.name
    ((3, 6, 32), (3, 6, 32), 'bool')
    """
    rng = np.random.default_rng([int(seed), int(n), 0xACC])
    human = _abilities(rng, (n_sim, n), p_participants, sd_participants, n_trials)
    robot = _abilities(rng, (n_sim, n), p_robot, sd_robot, n_trials)
    fixed = None
    if layout_offsets is not None:
        fixed = np.asarray(layout_offsets, dtype=np.float64)
        if fixed.shape != (n_trials,):
            raise TartError(f"layout_offsets must give one value per trial ({n_trials}), "
                            f"not {fixed.shape}")
    offsets = (np.broadcast_to(fixed, (n_sim, n_trials)) if fixed is not None else
               rng.normal(0.0, layout_sd, (n_sim, n_trials)) if layout_sd > 0 else None)
    h = rng.random((n_sim, n, n_trials)) < _trial_probabilities(human, offsets)
    r = rng.random((n_sim, n, n_trials)) < _trial_probabilities(robot, offsets)
    return h, r


def pooled_mcnemar_p(h: np.ndarray, r: np.ndarray) -> np.ndarray:
    """The exact McNemar p of each study over all its pooled pairs — not a test of people.

    Kept to measure why it is not offered: it counts one participant's trials as
    independent pairs, so with participants who differ it rejects a true null far more
    often than α (the README's power section gives the rate).
    """
    b = (h & ~r).sum(axis=(1, 2))
    c = (~h & r).sum(axis=(1, 2))
    return _mcnemar_p(b, c)


def _summary(rejected: dict[str, np.ndarray], n: int, n_sim: int, **fields) -> list[dict]:
    rows = []
    for test, hits in rejected.items():
        power = float(np.mean(hits))
        rows.append({"n_participants": n, "test": test, **fields, "power": power,
                     "mc_se": math.sqrt(power * (1 - power) / n_sim), "n_sim": n_sim})
    return rows


def power_accuracy(n_participants: Sequence[int] = tuple(range(4, 31)),
                   p_participants: float = 0.669, p_robot: float = 0.90,
                   sd_participants: float = 0.1693, sd_robot: float = 0.0,
                   n_trials: int = 32, alpha: float = 0.05, n_sim: int = 2000,
                   seed: int = 0, tests: Sequence[str] = FAST_TESTS,
                   layout_sd: float = 0.0, layout_offsets: Sequence[float] | None = None,
                   workers: int = 1) -> pd.DataFrame:
    """Power to detect an accuracy difference between participants and a matched strategy.

    Parameters
    ----------
    n_participants : sequence of int
        Study sizes to evaluate (each ≥ 2).
    p_participants, p_robot : float
        Mean accuracy of the participants and of the strategy.
    sd_participants, sd_robot : float
        SD across agents of the observed accuracies (see the module docstring).
    n_trials : int
        Trials per participant (the robot repeats each).
    alpha : float
        Significance level (two-sided tests).
    n_sim : int
        Simulated studies per study size.
    seed : int
        Seed of the simulation.
    tests : sequence of str
        Any of :data:`POWER_TESTS` (``mixed``, ``ttest``, ``wilcoxon``, ``mcnemar``).
    layout_sd : float
        SD of the layouts' logit difficulty, drawn anew for each simulated study (0:
        layouts alike).
    layout_offsets : sequence of float, optional
        The layouts' logit difficulties ``o_t`` (``n_trials`` values), the same in every
        study (e.g. the simulator's ``difficulty_slope · z_t`` of a design and a
        similarity matrix); overrides ``layout_sd``.
    workers : int
        Processes fitting the mixed model (the other tests are vectorised).

    Returns
    -------
    pandas.DataFrame
        One row per study size and test (in the order of ``tests``):
        ``n_participants``, ``test``, ``comparison`` (``accuracy``), ``power``,
        ``mc_se`` (Monte-Carlo SE), ``n_sim``.

    Examples
    --------
    >>> r = power_accuracy([10], n_sim=200, tests=["ttest"])
    >>> r[["n_participants", "test"]].values.tolist(), float(r["power"].iloc[0]) > 0.9
    ([[10, 'ttest']], True)
    """
    tests = list(tests)
    bad = [t for t in tests if t not in POWER_TESTS]
    if bad:
        raise TartError(f"power test {bad[0]!r} is not one of {', '.join(POWER_TESTS)}")
    _check(n_participants, alpha, n_sim)
    if n_trials < 1:
        raise TartError(f"n_trials must be at least 1, not {n_trials}")
    fixed = None if layout_offsets is None else np.asarray(layout_offsets, dtype=np.float64)
    rows = []
    for n in n_participants:
        h, r = simulated_studies(int(n), p_participants, p_robot, sd_participants, sd_robot,
                                 n_trials, n_sim, seed, layout_sd, fixed)
        diff = h.mean(axis=2) - r.mean(axis=2)
        rejected = {}
        for test in tests:
            if test == "mixed":
                rejected[test] = _mixed_ps(h, r, workers) < alpha
            elif test == "ttest":
                rejected[test] = _ttest_p(diff) < alpha
            elif test == "wilcoxon":
                rejected[test] = _wilcoxon_p(diff) < alpha
            else:
                rejected[test] = _durkalski_p(diff) < alpha
        rows += _summary(rejected, int(n), n_sim, comparison="accuracy")
    return pd.DataFrame(rows)


def power_js(n_participants: Sequence[int] = tuple(range(4, 31)), js_difference: float = 0.05,
             js_sd: float = 0.05, alpha: float = 0.05, n_sim: int = 2000, seed: int = 0,
             tests: Sequence[str] = ("ttest", "wilcoxon")) -> pd.DataFrame:
    """Power to detect a Jensen–Shannon difference (participants vs a strategy).

    Parameters
    ----------
    n_participants : sequence of int
        Study sizes to evaluate (each ≥ 2).
    js_difference : float
        True mean of ``d_i`` (distance to the strategy − distance to the others).
    js_sd : float
        SD of ``d_i`` across participants (> 0).
    alpha : float
        Significance level (two-sided).
    n_sim : int
        Simulated studies per study size.
    seed : int
        Seed of the simulation.
    tests : sequence of str
        ``ttest`` and/or ``wilcoxon``.

    Returns
    -------
    pandas.DataFrame
        As :func:`power_accuracy`, with ``comparison`` = ``js``.

    Examples
    --------
    >>> r = power_js([10], js_difference=0.1, js_sd=0.05, n_sim=400, tests=["ttest"])
    >>> float(r["power"].iloc[0]) > 0.95
    True
    """
    _check(n_participants, alpha, n_sim)
    if js_sd <= 0:
        raise TartError(f"js_sd must be positive, not {js_sd}")
    rows = []
    for n in n_participants:
        rng = np.random.default_rng([int(seed), int(n), 0x15])
        d = rng.normal(js_difference, js_sd, size=(n_sim, n))
        rejected = {}
        if "ttest" in tests:
            rejected["ttest"] = _ttest_p(d) < alpha
        if "wilcoxon" in tests:
            rejected["wilcoxon"] = _wilcoxon_p(d) < alpha
        rows += _summary(rejected, int(n), n_sim, comparison="js")
    return pd.DataFrame(rows)


def _check(n_participants: Sequence[int], alpha: float, n_sim: int) -> None:
    if not len(n_participants) or min(n_participants) < 2:
        raise TartError("study sizes must be at least 2 participants")
    if not 0 < alpha < 1:
        raise TartError(f"alpha must be in (0, 1), not {alpha}")
    if n_sim < 10:
        raise TartError(f"n_sim must be at least 10, not {n_sim}")


def mcnemar_exact_power(n_pairs: int, p10: float, p01: float, alpha: float = 0.05) -> float:
    """Exact power of the exact McNemar test for ``n_pairs`` independent pairs.

    Parameters
    ----------
    n_pairs : int
        Number of pairs.
    p10, p01 : float
        Probabilities of the two discordant outcomes of a pair.
    alpha : float
        Significance level (two-sided).

    Returns
    -------
    float
        ``sum_D P(D) sum_b P(b | D) [p(b, D) < alpha]`` with ``D ~ Binomial(n_pairs,
        p10 + p01)`` discordant pairs and ``b | D ~ Binomial(D, p10 / (p10 + p01))``.

    Examples
    --------
    >>> round(mcnemar_exact_power(0, 0.1, 0.2), 3)
    0.0
    """
    pd_ = p10 + p01
    if n_pairs == 0 or pd_ == 0:
        return 0.0
    total = 0.0
    share = p10 / pd_
    for d in range(1, n_pairs + 1):
        weight = stats.binom.pmf(d, n_pairs, pd_)
        if weight < 1e-15:
            continue
        b = np.arange(d + 1)
        p = _mcnemar_p(b, d - b)
        total += weight * float(stats.binom.pmf(b, d, share)[p < alpha].sum())
    return total


def power_table(power: pd.DataFrame) -> pd.DataFrame:
    """Wide table: one row per study size; per comparison and test, power and type I error.

    Parameters
    ----------
    power : pandas.DataFrame
        Rows of :func:`power_study` (with ``type_i``), or of :func:`power_accuracy` /
        :func:`power_js` (power alone).

    Returns
    -------
    pandas.DataFrame
        Index ``n_participants``; columns like ``accuracy: mixed`` (power ± MC SE) and,
        with ``type_i``, ``accuracy: mixed, α`` (the rejection rate at the null ± MC SE),
        in the order of the rows (the primary test first).

    Examples
    --------
    >>> import pandas as pd
    >>> p = pd.DataFrame({"n_participants": [4], "test": ["ttest"], "comparison": ["js"],
    ...                   "power": [0.5], "mc_se": [0.0112], "type_i": [0.048],
    ...                   "type_i_se": [0.0048]})
    >>> power_table(p).iloc[0].tolist()
    ['0.500 ± 0.011', '0.048 ± 0.005']
    """
    name = power["comparison"] + ": " + power["test"]
    parts = [power.assign(column=name, cell=[f"{p:.3f} ± {s:.3f}" for p, s in
                                            zip(power["power"], power["mc_se"], strict=True)])]
    if "type_i" in power:
        parts.append(power.assign(column=name + ", α", cell=[
            f"{p:.3f} ± {s:.3f}" for p, s in zip(power["type_i"], power["type_i_se"],
                                                 strict=True)]))
    cells = pd.concat(parts, ignore_index=True)
    table = cells.pivot(index="n_participants", columns="column", values="cell")
    order = [c for pair in zip(*(dict.fromkeys(p["column"]) for p in parts), strict=True)
             for c in pair]
    table = table[order]
    table.columns.name = None
    return table
