"""The exploration model's likelihood, in three independent parts, and profile-likelihood intervals.

The model of ``study/simulate.py`` makes a trial's visits in three steps that share no
parameter, so its likelihood is a product of three parts, each maximised on its own:

1. **The opening** (:class:`OpeningLikelihood`): a sweep right to left with probability
   ``right_to_left`` among the trials opening with a sweep, and (this suite's extension,
   for people who do not sweep) an opening that is no sweep with probability
   ``other_opening``. Two binomials.
2. **The later visits** (:class:`RevisitLikelihood`): each a choice of the next object
   by :mod:`protocols.exploration`'s rule, given the object visited last and the comparison
   finally chosen — a categorical likelihood over counts ``N[chosen, last, next]`` with
   parameters ``r`` (``revisit_reference``), ``s`` (``revisit_chosen``) and the positional
   preference ``w_1..w_4`` (on the simplex; only its ratios among the comparisons not chosen
   enter, and every comparison is "not chosen" in some trials, so all four are identified
   when the answers vary).
3. **The touch count** (:class:`CountLikelihood`): ``n = clip(round(Normal(m + b z, σ)),
   5, 9)``, an interval-censored normal (``P(n) = Φ((n + ½ − μ)/σ) − Φ((n − ½ − μ)/σ)``,
   the end bins open), ``z`` the layout's standardised difficulty. A count outside 5-9 (a
   person, not the model) falls in the end bin.

Intervals are profile likelihood (Venzon & Moolgavkar 1988): the values ``v`` of a
parameter whose profile ``min_{others} NLL(v, others)`` is within ``χ²₁(0.95) / 2 = 1.92``
of the minimum, found by root finding on each side of the estimate and cut at the
parameter's range — so an estimate at a bound (no reference revisit: ``r = 0``) has a
one-sided interval, as a Wald interval could not.

Examples
--------
>>> part = OpeningLikelihood(right_to_left=0, sweeps=8, other=0, trials=8)
>>> [round(v, 3) for v in part.fit()["right_to_left"][:3]]  # 0 of 8: [0, 0.213]
[0.0, 0.0, 0.213]
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq, minimize
from scipy.special import ndtr, xlogy
from scipy.stats import chi2

from protocols.exploration import proposal_table
from protocols.records import N_COMPARISONS, OBJECTS

__all__ = ["COUNT_RANGE", "CRITICAL", "CountLikelihood", "OpeningLikelihood",
           "RevisitLikelihood", "profile_interval", "softmax_weights"]

CRITICAL = float(chi2.ppf(0.95, 1) / 2)
"""Half the 95 % point of χ²₁: how far above its minimum a profile NLL may rise in the interval."""

COUNT_RANGE = (5, 9)
"""The touch counts the model makes (``study/simulate.py``, step 4: ``clip(..., 5, 9)``)."""

_TINY = 1e-300
_ETA = (-30.0, 30.0)
_UNIT = (0.0, 1.0)
_EDGE = 1e-9
_OPEN = (_EDGE, 1.0 - _EDGE)
"""Where a probability is searched: ``[0, 1]`` less 1e-9 at each end, so that no visit the
records hold is given probability 0 (an exact 0 or 1 makes the rule degenerate); an
interval reaching an end is reported as reaching 0 or 1."""


def _inside(v: float) -> float:
    return min(max(float(v), _OPEN[0]), _OPEN[1])


def _snap(v: float) -> float:
    """A probability within 1e-8 of 0 or 1 (where the search stops) as 0 or 1."""
    return 0.0 if v < 1e-8 else 1.0 if v > 1.0 - 1e-8 else float(v)
Estimate = tuple[float, float, float, bool]
"""``(estimate, ci_low, ci_high, identified)``."""


def softmax_weights(eta: Sequence[float]) -> np.ndarray:
    """``softmax([0, eta])``: weights on the simplex from free parameters (the first fixed).

    >>> softmax_weights([0.0, 0.0, 0.0]).tolist()
    [0.25, 0.25, 0.25, 0.25]
    """
    x = np.concatenate([[0.0], np.asarray(eta, dtype=np.float64)])
    x = np.exp(x - x.max())
    return x / x.sum()


def profile_interval(profile: Callable[[], Callable[[float], float]], estimate: float,
                     minimum: float, bounds: tuple[float, float],
                     step: float | None = None) -> tuple[float, float]:
    """The 95 % profile-likelihood interval of one parameter.

    From the estimate outwards on each side, the profile is evaluated at steps that double
    (each optimisation starting where the last one ended, so the path stays on one ridge)
    until it rises :data:`CRITICAL` above the minimum or the range ends; the crossing is
    then found by Brent's method within the last step.

    Parameters
    ----------
    profile : callable
        Makes a fresh ``v -> min NLL`` with the parameter held at ``v`` (one per side: its
        warm start begins at the maximum).
    estimate : float
        The maximum-likelihood estimate.
    minimum : float
        The NLL there.
    bounds : (float, float)
        The parameter's range; an end is returned when the profile stays within
        :data:`CRITICAL` of the minimum up to it.
    step : float, optional
        The first step (default: 2 % of the range).

    Returns
    -------
    (float, float)

    Examples
    --------
    >>> nll = lambda v: 50 * (v - 0.5) ** 2  # a normal likelihood, SE = 0.1
    >>> [round(v, 3) for v in profile_interval(lambda: nll, 0.5, 0.0, (0.0, 1.0))]
    [0.304, 0.696]
    """
    low_bound, high_bound = bounds
    span = high_bound - low_bound
    first = step if step is not None else 0.02 * span
    ends = []
    for bound in (low_bound, high_bound):
        if abs(bound - estimate) < 1e-6 * span:
            ends.append(bound)
            continue
        along = profile()

        def excess(v: float, along: Callable[[float], float] = along) -> float:
            return float(min(along(v), 1e12)) - minimum - CRITICAL

        direction = 1.0 if bound > estimate else -1.0
        previous, h = estimate, first
        while True:
            current = estimate + direction * h
            if direction * (current - bound) >= 0:
                current = bound
            if excess(current) > 0:
                ends.append(float(brentq(excess, min(previous, current),
                                         max(previous, current), xtol=1e-4 * span)))
                break
            if current == bound:
                ends.append(bound)
                break
            previous, h = current, 2.0 * h
    return ends[0], ends[1]


def _identified(low: float, high: float, bounds: tuple[float, float]) -> bool:
    """Whether the interval leaves out some of the range (within 0.1 % of each end)."""
    span = bounds[1] - bounds[0]
    return not (low <= bounds[0] + 1e-3 * span and high >= bounds[1] - 1e-3 * span)


_CONTROLLER: list = []


def _one_blas_thread():
    """A context in which BLAS runs one thread: L-BFGS-B's steps on 5 numbers are 50 times
    slower when OpenBLAS wakes its threads for each (measured on a loaded 2-core machine)."""
    if not _CONTROLLER:
        from threadpoolctl import ThreadpoolController

        _CONTROLLER.append(ThreadpoolController())
    return _CONTROLLER[0].limit(limits=1, user_api="blas")


def _minimise(fun: Callable, starts: Sequence[Sequence[float]],
              bounds: Sequence[tuple[float, float]], jac: bool = True
              ) -> tuple[np.ndarray, float]:
    """L-BFGS-B from each start (``fun`` returns the value and gradient unless ``jac`` is
    False); the lowest minimum."""
    with _one_blas_thread():
        return _minimise_from(fun, starts, bounds, jac)


def _minimise_from(fun: Callable, starts: Sequence[Sequence[float]],
                   bounds: Sequence[tuple[float, float]], jac: bool
                   ) -> tuple[np.ndarray, float]:
    best: tuple[np.ndarray, float] | None = None
    for x0 in starts:
        x0 = np.clip(np.asarray(x0, dtype=np.float64), [b[0] for b in bounds],
                     [b[1] for b in bounds])
        result = minimize(fun, x0, method="L-BFGS-B", bounds=bounds, jac=jac,
                          options={"ftol": 1e-12, "gtol": 1e-8, "maxiter": 200})
        if best is None or result.fun < best[1]:
            best = (np.asarray(result.x), float(result.fun))
    if best is None:
        raise ValueError("no starting point")
    return best


# --------------------------------------------------------------------------- 1. opening

@dataclass(frozen=True)
class OpeningLikelihood:
    """The openings of a participant's trials: two binomials.

    Parameters
    ----------
    right_to_left : int
        Trials opening with the right-to-left sweep.
    sweeps : int
        Trials opening with either sweep.
    other : int
        Trials opening otherwise.
    trials : int
        Trials with visits (``sweeps + other``).
    """

    right_to_left: int
    sweeps: int
    other: int
    trials: int

    @staticmethod
    def _binomial(k: int, n: int) -> Estimate:
        if n == 0:
            return (np.nan, np.nan, np.nan, False)

        def nll(p: float) -> float:
            return -float(xlogy(k, max(p, _TINY)) + xlogy(n - k, max(1.0 - p, _TINY)))

        estimate = k / n
        low, high = profile_interval(lambda: nll, estimate, nll(estimate), _UNIT)
        return (estimate, low, high, _identified(low, high, _UNIT))

    def fit(self) -> dict[str, Estimate]:
        """``right_to_left`` and ``other_opening``: estimate, interval, identified."""
        return {"right_to_left": self._binomial(self.right_to_left, self.sweeps),
                "other_opening": self._binomial(self.other, self.trials)}


# --------------------------------------------------------------------------- 2. later visits

REVISIT_NAMES = ("revisit_reference", "revisit_chosen",
                 *(f"preference_{i}" for i in range(1, N_COMPARISONS + 1)))


class RevisitLikelihood:
    """The later visits' likelihood under :mod:`protocols.exploration`'s rule.

    With ``q_c`` the rule's proposal when ``c`` is the chosen comparison
    (:func:`protocols.exploration.proposal_table`), a later visit to ``o`` right after
    ``l`` has probability ``q_c(o) / (1 - q_c(l))`` (:func:`~protocols.exploration.
    transition_table`), so the log-likelihood is ``sum_{c,o} A[c,o] ln q_c(o) -
    sum_{c,l} B[c,l] ln(1 - q_c(l))`` with ``A`` the visits *to* each object and ``B`` the
    departures *from* it: two ``[4, 5]`` tables are all the records say about the rule.
    Its gradient is analytic (the chain rule through ``q``), so a fit and its profiles take
    milliseconds.

    Parameters
    ----------
    counts : numpy.ndarray
        ``[4, 5, 5]``: ``counts[c - 1, l, o]`` later visits to ``o`` right after ``l`` in
        trials whose chosen comparison is ``c``.

    Examples
    --------
    >>> counts = np.zeros((4, 5, 5))
    >>> counts[0, 1, 0], counts[0, 0, 1], counts[0, 0, 3] = 4, 4, 1  # chosen 1
    >>> counts[2, 3, 0], counts[2, 0, 3], counts[2, 0, 2] = 4, 3, 1  # chosen 3
    >>> fit = RevisitLikelihood(counts).fit()
    >>> [round(v, 3) for v in fit["revisit_chosen"][:3]]  # 7 of 9 departures from 0: s = 7/9
    [0.778, 0.458, 0.959]
    >>> [round(v, 3) for v in fit["revisit_reference"][:3]]  # each departure from c went to 0
    [1.0, 0.353, 1.0]

    After the reference only the proposal of the reference is redrawn, so ``P(c | 0) = s``:
    the departures from the reference alone give ``s``; every departure from a chosen
    comparison went to the reference, so ``r`` is at its bound, with a one-sided interval.
    """

    def __init__(self, counts: np.ndarray) -> None:
        self.counts = np.asarray(counts, dtype=np.float64)
        if self.counts.shape != (N_COMPARISONS, len(OBJECTS), len(OBJECTS)):
            raise ValueError(f"counts must be [4, 5, 5], got {self.counts.shape}")
        self.to = self.counts.sum(axis=1)      # A[c, o]
        self.away = self.counts.sum(axis=2)    # B[c, l]
        self._not_chosen = 1.0 - np.eye(N_COMPARISONS)

    @property
    def n_visits(self) -> int:
        """Later visits counted."""
        return int(self.counts.sum())

    # --- value and gradient in q --------------------------------------------------

    def _of_q(self, q: np.ndarray) -> tuple[float, np.ndarray]:
        """``(NLL, dNLL/dq)`` for proposals ``q`` ``[4, 5]``."""
        a, b = self.to, self.away
        q_safe = np.maximum(q, _TINY)
        rest = np.maximum(1.0 - q, _TINY)
        value = -float((a * np.log(q_safe)).sum() - (b * np.log(rest)).sum())
        grad = -a / q_safe - b / rest
        return value, grad

    def nll_of_proposal(self, proposal: np.ndarray) -> float:
        """NLL for proposals ``[4, 5]`` (one row per chosen comparison) or ``[5]`` (shared)."""
        q = np.broadcast_to(np.asarray(proposal, dtype=np.float64),
                            (N_COMPARISONS, len(OBJECTS)))
        return self._of_q(np.array(q))[0]

    def nll(self, revisit_reference: float, revisit_chosen: float,
            preference: Sequence[float]) -> float:
        """NLL of the model with these parameters."""
        return self._of_q(proposal_table(revisit_reference, revisit_chosen, preference))[0]

    def nll_grad(self, revisit_reference: float, revisit_chosen: float,
                 preference: Sequence[float]) -> tuple[float, float, float, np.ndarray]:
        """``(NLL, dNLL/dr, dNLL/ds, dNLL/dw [4])`` of the model at these parameters."""
        r, s = float(revisit_reference), float(revisit_chosen)
        w = np.asarray(preference, dtype=np.float64)
        value, g = self._of_q(proposal_table(r, s, w))
        others = w[None, :] * self._not_chosen                    # [c, j], 0 at j = c
        total = np.maximum(others.sum(axis=1, keepdims=True), 1e-12)
        u = others / total                                        # u[c, j]
        g_cmp = g[:, 1:]
        g_chosen = np.diag(g_cmp)                                 # G[c, c]
        g_other = (g_cmp * u).sum(axis=1)                         # sum_j G[c, j] u[c, j]
        d_r = g[:, 0].sum() - s * g_chosen.sum() - (1.0 - s) * g_other.sum()
        d_s = (1.0 - r) * (g_chosen.sum() - g_other.sum())
        # d u[c, j] / d w_k = (delta_jk - u[c, j]) / W_c for k != c
        d_w = (1.0 - r) * (1.0 - s) * (
            (g_cmp * self._not_chosen / total).sum(axis=0)
            - ((g_other[:, None] / total) * self._not_chosen).sum(axis=0))
        return value, float(d_r), float(d_s), d_w

    # --- the full model's MLE and profiles, over x = (r, s, eta_1..3) ----------------

    def _full(self, x: np.ndarray, penalty: float = 0.0) -> tuple[float, np.ndarray]:
        w = softmax_weights(x[2:])
        value, d_r, d_s, d_w = self.nll_grad(x[0], x[1], w)
        if penalty:  # Beta(1 + penalty) on r and s, Dirichlet(1 + penalty) on w
            value, d_r, d_s, d_w = _with_prior(penalty, x[0], x[1], w, value, d_r, d_s, d_w)
        return value, np.concatenate([[d_r, d_s], _softmax_backward(w, d_w)])

    _STARTS = ([0.2, 0.7, 0.0, 0.0, 0.0], [0.5, 0.4, 0.0, 0.0, 0.0],
               [0.05, 0.95, 0.0, 0.0, 0.0])

    def maximum(self, penalty: float = 0.0) -> tuple[np.ndarray, float]:
        """``(x, NLL)`` at the maximum likelihood, ``x = (r, s, eta_1..3)``.

        ``penalty > 0``: the maximum a posteriori under Beta(1 + penalty, 1 + penalty)
        priors on ``r`` and ``s`` and a Dirichlet(1 + penalty) on ``w`` (the held-out scores
        of :mod:`study.exploration.models` use 1: Laplace's add-one rule).
        """
        return _minimise(lambda x: self._full(x, penalty), self._STARTS,
                         [_OPEN, _OPEN, _ETA, _ETA, _ETA])

    def _profile(self, name: str, best: np.ndarray) -> Callable[[float], float]:
        weights = softmax_weights(best[2:])
        if name in ("revisit_reference", "revisit_chosen"):
            fixed = 0 if name == "revisit_reference" else 1
            start = [np.delete(best, fixed)]  # the last value's optimum: a warm start

            def profile(v: float) -> float:
                v = _inside(v)

                def fun(y: np.ndarray) -> tuple[float, np.ndarray]:
                    value, grad = self._full(np.insert(y, fixed, v))
                    return value, np.delete(grad, fixed)
                x, value = _minimise(fun, start, [_OPEN, _ETA, _ETA, _ETA])
                start[0] = x
                return value
            return profile
        j = int(name.rsplit("_", 1)[1]) - 1
        rest = np.delete(weights, j)
        rest = rest / rest.sum() if rest.sum() > 0 else np.full(3, 1 / 3)
        eta_rest = np.log(np.maximum(rest[1:], 1e-12) / max(rest[0], 1e-12))
        start = [np.concatenate([best[:2], np.clip(eta_rest, *_ETA)])]

        def profile(v: float) -> float:
            v = _inside(v)

            def fun(y: np.ndarray) -> tuple[float, np.ndarray]:
                share = softmax_weights(y[2:])
                w = np.insert((1.0 - v) * share, j, v)
                value, d_r, d_s, d_w = self.nll_grad(y[0], y[1], w)
                d_eta = _softmax_backward(share, (1.0 - v) * np.delete(d_w, j))
                return value, np.concatenate([[d_r, d_s], d_eta])
            x, value = _minimise(fun, start, [_OPEN, _OPEN, _ETA, _ETA])
            start[0] = x
            return value
        return profile

    def fit(self, intervals: bool = True) -> dict[str, Estimate]:
        """Every parameter's estimate, 95 % profile interval and whether it is identified.

        Without later visits every value is NaN.
        """
        if self.n_visits == 0:
            return {name: (np.nan, np.nan, np.nan, False) for name in REVISIT_NAMES}
        best, minimum = self.maximum()
        values = dict(zip(REVISIT_NAMES, [best[0], best[1], *softmax_weights(best[2:])],
                          strict=True))
        out: dict[str, Estimate] = {}
        for name in REVISIT_NAMES:
            estimate = _snap(values[name])
            if not intervals:
                out[name] = (estimate, np.nan, np.nan, False)
                continue
            low, high = profile_interval(lambda name=name: self._profile(name, best),
                                         estimate, minimum, _UNIT)
            out[name] = (estimate, low, high, _identified(low, high, _UNIT))
        return out


def _softmax_backward(w: np.ndarray, grad_w: np.ndarray) -> np.ndarray:
    """Gradient in ``eta`` of ``w = softmax([0, eta])`` from the gradient in ``w``."""
    return (w * (grad_w - float(grad_w @ w)))[1:]


def _with_prior(penalty: float, r: float, s: float, w: np.ndarray, value: float, d_r: float,
                d_s: float, d_w: np.ndarray) -> tuple[float, float, float, np.ndarray]:
    """Add ``-ln`` of Beta(1 + k) priors on r, s and a Dirichlet(1 + k) on w (k = penalty)."""
    r_, s_ = min(max(r, _TINY), 1 - 1e-15), min(max(s, _TINY), 1 - 1e-15)
    w_ = np.maximum(w, _TINY)
    value -= penalty * (np.log(r_) + np.log1p(-r_) + np.log(s_) + np.log1p(-s_)
                        + np.log(w_).sum())
    d_r -= penalty * (1 / r_ - 1 / (1 - r_))
    d_s -= penalty * (1 / s_ - 1 / (1 - s_))
    return float(value), float(d_r), float(d_s), d_w - penalty / w_


# --------------------------------------------------------------------------- 3. touch count

COUNT_NAMES = ("touches_mean", "touches_slope", "touches_noise_sd")
COUNT_BOUNDS = {"touches_mean": (0.0, 20.0), "touches_slope": (-10.0, 10.0),
                "touches_noise_sd": (0.05, 10.0)}
"""The ranges searched (touches per trial, touches per SD of difficulty, touches)."""
_COUNT_STEP = {"touches_mean": 0.1, "touches_slope": 0.1, "touches_noise_sd": 0.05}


class CountLikelihood:
    """The touch counts' likelihood: a rounded, clipped normal around ``m + b z``.

    Parameters
    ----------
    counts : sequence of int
        Each trial's touches (outside 5-9: counted in the end bin).
    difficulty : sequence of float
        Each trial's standardised layout difficulty ``z`` (all 0: ``b`` is not estimable
        and left out).

    Examples
    --------
    >>> fit = CountLikelihood([6, 7, 7, 8, 6, 7, 7, 8], [0.0] * 8).fit()
    >>> round(fit["touches_mean"][0], 2), fit["touches_slope"][0]
    (7.0, nan)
    """

    def __init__(self, counts: Sequence[int], difficulty: Sequence[float]) -> None:
        low, high = COUNT_RANGE
        n = np.clip(np.asarray(counts, dtype=np.float64), low, high)
        self.n_trials = len(n)
        self.z = np.asarray(difficulty, dtype=np.float64)
        self.upper = np.where(n >= high, np.inf, n + 0.5)
        self.lower = np.where(n <= low, -np.inf, n - 0.5)
        self.has_slope = bool(np.any(np.abs(self.z) > 1e-12))

    def nll(self, mean: float, slope: float, sd: float) -> float:
        """NLL at ``m``, ``b``, ``σ``."""
        mu = mean + slope * self.z
        p = ndtr((self.upper - mu) / sd) - ndtr((self.lower - mu) / sd)
        return -float(np.log(np.maximum(p, _TINY)).sum())

    def _names(self) -> list[str]:
        return list(COUNT_NAMES) if self.has_slope else ["touches_mean", "touches_noise_sd"]

    def _fun(self, names: Sequence[str], fixed: dict[str, float]) -> Callable:
        def fun(x: np.ndarray) -> float:
            values = {"touches_slope": 0.0, **dict(zip(names, x, strict=True)), **fixed}
            return self.nll(values["touches_mean"], values["touches_slope"],
                            values["touches_noise_sd"])
        return fun

    def fit(self, intervals: bool = True) -> dict[str, Estimate]:
        """Every parameter's estimate, 95 % profile interval and whether it is identified."""
        none: Estimate = (np.nan, np.nan, np.nan, False)
        if self.n_trials == 0:
            return dict.fromkeys(COUNT_NAMES, none)
        names = self._names()
        middle = float(np.mean(np.clip(np.where(np.isfinite(self.upper), self.upper - 0.5,
                                                self.lower + 0.5), *COUNT_RANGE)))
        start = {"touches_mean": middle, "touches_slope": 0.0, "touches_noise_sd": 1.0}
        bounds = [COUNT_BOUNDS[n] for n in names]
        best, minimum = _minimise(self._fun(names, {}), [[start[n] for n in names]], bounds,
                                  jac=False)
        out: dict[str, Estimate] = {"touches_slope": none}
        for i, name in enumerate(names):
            estimate = float(best[i])
            if not intervals:
                out[name] = (estimate, np.nan, np.nan, False)
                continue
            rest = [n for n in names if n != name]

            def along(name: str = name, rest: list[str] = rest, i: int = i
                      ) -> Callable[[float], float]:
                warm = [np.delete(best, i)]  # the last value's optimum: a warm start

                def profile(v: float) -> float:
                    x, value = _minimise(self._fun(rest, {name: v}), warm,
                                         [COUNT_BOUNDS[n] for n in rest], jac=False)
                    warm[0] = x
                    return value
                return profile

            low, high = profile_interval(along, estimate, minimum, COUNT_BOUNDS[name],
                                         step=_COUNT_STEP[name])
            out[name] = (estimate, low, high, _identified(low, high, COUNT_BOUNDS[name]))
        return {name: out[name] for name in COUNT_NAMES}
