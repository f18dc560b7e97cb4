"""PLDA whose spreads each trial sets by its touches' likelihood, its evidence tempered by a
learning rate the trial's own comparison touches choose (``model: plda-tempered``).

:mod:`robot.model.plda_adaptive` sets one thing per trial: how far touches of one fabric
spread, by how well each spread sorts the trial's own comparison touches. On the five
families the catalogue lacks it stays over-confident where a comparison was touched less
than the others (docs/robot-plda.md, "counts"), and two causes were measured there
("spread"): its between-fabric spread is the catalogue's, whatever the family, and it
treats the ``d`` prior coordinates as ``d`` independent pieces of evidence, where a
fabric's touches vary along about two of them. This learner mends each in its own step.

**The model**, per prior coordinate (:mod:`robot.model.plda`'s coordinates, Gaussian):
a fabric's mean ``mu_f ~ N(0, rho psi)``, a touch ``y ~ N(mu_f, tau kappa)``, with the
catalogue's ``psi`` and ``kappa`` (:class:`~robot.model.plda.FabricPrior`) scaled by the
trial's ``rho`` (between) and ``tau`` (within).

1. **The spreads, by their likelihood** (empirical Bayes): ``(tau, rho)`` is the point of
   the grid :data:`WITHIN_SCALES` x :data:`BETWEEN_SCALES` where the marginal likelihood
   of every touch of the trial, ``p(D) = mean_h p(D | h)``, is largest
   (:func:`gaussian_log_evidence` gives ``log p(D | h)`` in closed form).
2. **The evidence's learning rate** (a tempered, "generalised" posterior, as SafeBayes
   tempers a misspecified model's likelihood, Grünwald & van Ommen 2017):
   ``P_lambda(h | D) = softmax_h(lambda log p(D | h))``. Each ``lambda`` of
   :data:`LEARNING_RATES` (1/50 to 2, log-uniform) is weighed by how well it predicts the
   platforms of the trial's own comparison touches, the pseudo-likelihood of
   plda-adaptive's sub-trials (:func:`~robot.model.plda_adaptive.sub_trials`), and the
   match posterior is the mixture ``sum_lambda w_lambda P_lambda(h | D)``
   (:func:`tempered_match_posterior`). With no comparison touched twice there is no
   sub-trial and the weights stay uniform.

**The draws** (:func:`tempered_posterior_draws`) are read by the strategies as plda's are:
draw ``m`` takes ``lambda_m`` from the weights and the match ``h_m`` from
``P_lambda_m(h | D)`` (both by systematic sampling), the four fabric means from their
Gaussian posterior given ``h_m``, and ``probs[m, 0, i] = softmax_i(lambda_m log p(reference |
mu_i))``. For ``lambda = 1`` their mean is the posterior (the tower property); for other
rates the draws are rescaled so that it is (:func:`scale_to_mean`).

Examples
--------
Four fabrics in 8 coordinates whose touches spread a quarter as much as the prior says,
their means as much:

>>> from robot.model.plda import FabricPrior
>>> rng = np.random.default_rng(1)
>>> prior = FabricPrior(centre=np.zeros(8), projection=np.eye(8), between=np.full(8, 4.0))
>>> means = rng.normal(0, 2, (4, 8))
>>> touches = [m + rng.normal(0, 0.5, (3, 8)) for m in means]
>>> fit = fit_tempered(prior, touches, means[1] + rng.normal(0, 0.5, (2, 8)))
>>> int(fit.posterior.argmax()), bool(1 / 8 <= fit.within <= 1 / 2)
(1, True)
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from robot.model.plda import FabricPrior, PldaLearner, _softmax, _stats, systematic_sample
from robot.model.plda_adaptive import sub_trials

__all__ = ["BETWEEN_SCALES", "LEARNING_RATES", "WITHIN_SCALES", "TemperedFit",
           "TemperedPldaLearner", "fit_tempered", "gaussian_log_evidence", "scale_to_mean",
           "tempered_match_posterior", "tempered_posterior_draws"]

WITHIN_SCALES = np.exp(np.linspace(np.log(1 / 256), np.log(64), 25))
"""``tau``: the prior's within-fabric spread times 1/256 to 64 (a factor of 1.59 apart): on each
of the five unseen families the likelihood's median choice sits well inside it (a trial of
one touch a comparison, which shows no within-fabric spread, can choose its lower end)."""
BETWEEN_SCALES = np.exp(np.linspace(np.log(1 / 16), np.log(16), 13))
"""``rho``: the prior's between-fabric spread times 1/16 to 16 (a factor of 1.59 apart): on each
unseen family the likelihood's choices sit inside it."""
LEARNING_RATES = np.exp(np.linspace(np.log(1 / 50), np.log(2), 21))
"""``lambda``: the evidence's power, 1/50 to 2 evenly in log (1: the model's own evidence)."""


def gaussian_log_evidence(n: np.ndarray, mean: np.ndarray, scatter: np.ndarray,
                          ref_n: np.ndarray, ref_mean: np.ndarray, ref_scatter: np.ndarray,
                          within: np.ndarray, between: np.ndarray) -> np.ndarray:
    """``log p(D | h)`` of every hypothesis at every grid point: ``[..., C, G]``.

    The comparisons' touch counts ``n [..., C]``, means and within-group scatters
    ``[..., C, d]``; the reference's ``[...]``, ``[..., d]``; per grid point the touch
    variance ``within [G]`` and the fabric means' variance ``between [G, d]``. Under ``h``
    the reference touches join comparison ``h``'s. A group of ``n`` touches with mean ``m``
    and scatter ``W`` has, per coordinate, covariance ``s I + b 11^T``, so
    ``log p = -((n - 1) log s + log(s + n b) + W / s + n m^2 / (s + n b)) / 2`` up to
    ``-n/2 log 2 pi``, which every grid point and hypothesis share.
    """
    s = np.asarray(within, dtype=np.float64)[:, None]                   # [G, 1]
    b = np.asarray(between, dtype=np.float64)                           # [G, d]

    def group(count: np.ndarray, centre: np.ndarray, spread: np.ndarray) -> np.ndarray:
        k = count[..., None, None]                                      # [..., C, 1, 1]
        v = s + k * b
        log_p = -0.5 * (np.maximum(k - 1, 0) * np.log(s) + np.log(v)
                        + spread[..., None, :] / s + k * centre[..., None, :] ** 2 / v)
        return np.where(count[..., None] > 0, log_p.sum(axis=-1), 0.0)  # [..., C, G]

    r_n = np.asarray(ref_n, dtype=np.float64)[..., None]
    joined_n = n + r_n
    joined_mean = (n[..., None] * mean + r_n[..., None] * ref_mean[..., None, :]) \
        / joined_n[..., None]
    joined_scatter = (scatter + ref_scatter[..., None, :]
                      + (n * r_n / joined_n)[..., None] * (mean - ref_mean[..., None, :]) ** 2)
    alone = group(n, mean, scatter)
    return alone.sum(axis=-2, keepdims=True) - alone + group(joined_n, joined_mean,
                                                            joined_scatter)


@dataclass(frozen=True)
class TemperedFit:
    """One trial's fit: the spreads chosen, the learning rates' weights, the posterior.

    Attributes
    ----------
    within, between : float
        ``tau`` and ``rho``, the grid point of the largest marginal likelihood.
    log_evidence : numpy.ndarray
        ``log p(D | h)`` there (``[C]``, untempered).
    rate_weights : numpy.ndarray
        ``w_lambda`` over :data:`LEARNING_RATES`.
    posterior : numpy.ndarray
        ``sum_lambda w_lambda softmax(lambda log p(D | h))`` (``[C]``).
    """

    within: float
    between: float
    log_evidence: np.ndarray
    rate_weights: np.ndarray
    posterior: np.ndarray


def _grid(prior: FabricPrior) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    tau, rho = (a.ravel() for a in np.meshgrid(WITHIN_SCALES, BETWEEN_SCALES, indexing="ij"))
    return tau, rho, prior.spread * tau, prior.between[None, :] * rho[:, None]


def fit_tempered(prior: FabricPrior, comparisons: Sequence[np.ndarray],
                 reference: np.ndarray) -> TemperedFit:
    """Fit one trial (the module docstring's steps 1 and 2).

    Parameters
    ----------
    prior : FabricPrior
    comparisons : sequence of numpy.ndarray
        Per comparison its touches in prior coordinates (``[n_i, d]``, ``n_i >= 0``).
    reference : numpy.ndarray
        The reference touches in prior coordinates (``[K, d]``, ``K >= 1``).
    """
    d = prior.dims
    groups = [np.asarray(c, dtype=np.float64).reshape(-1, d) for c in comparisons]
    ref = np.asarray(reference, dtype=np.float64).reshape(-1, d)
    if len(ref) < 1:
        raise ValueError("no reference touch")
    n, mean, scatter = (np.stack(part) for part in zip(*(_stats(g, d) for g in groups),
                                                        strict=True))
    tau, rho, within, between = _grid(prior)
    evidence = gaussian_log_evidence(n, mean, scatter, *_stats(ref, d), within, between)
    best = int(np.argmax(np.logaddexp.reduce(evidence, axis=0)))
    log_evidence = evidence[:, best]
    weights = np.full(len(LEARNING_RATES), 1.0 / len(LEARNING_RATES))
    subs = sub_trials(groups, d)
    if subs is not None:
        (s_n, s_mean, s_scatter), references, truth = subs
        sub = gaussian_log_evidence(s_n, s_mean, s_scatter, np.ones(len(truth)), references,
                                    np.zeros_like(references), within[best:best + 1],
                                    between[best:best + 1])[..., 0]   # [S, C]
        rows = np.arange(len(truth))
        scaled = LEARNING_RATES[:, None, None] * sub[None]               # [L, S, C]
        score = (scaled[:, rows, truth] - np.logaddexp.reduce(scaled, axis=2)).sum(axis=1)
        weights = _softmax(score)
    posterior = weights @ _softmax(LEARNING_RATES[:, None] * log_evidence[None, :])
    return TemperedFit(float(tau[best]), float(rho[best]), log_evidence, weights, posterior)


def tempered_match_posterior(prior: FabricPrior, comparisons: Sequence[np.ndarray],
                             reference: np.ndarray) -> np.ndarray:
    """The match posterior (:func:`fit_tempered`'s ``posterior``): ``[C]``."""
    return fit_tempered(prior, comparisons, reference).posterior


def scale_to_mean(draws: np.ndarray, mean: np.ndarray, *, tolerance: float = 1e-10,
                  iterations: int = 1000) -> np.ndarray:
    """``draws`` ``[M, C]`` (rows sum to 1) rescaled per column, each row renormalised, until
    the rows' mean is ``mean``: iterative proportional fitting (Sinkhorn & Knopp 1967),
    which keeps each row's odds between two columns up to one factor per column.

    >>> draws = np.array([[0.9, 0.1], [0.5, 0.5]])
    >>> scale_to_mean(draws, np.array([0.5, 0.5])).mean(axis=0).round(6).tolist()
    [0.5, 0.5]
    """
    x = np.asarray(draws, dtype=np.float64).copy()
    target = np.asarray(mean, dtype=np.float64)
    for _ in range(iterations):
        x *= target / np.maximum(x.mean(axis=0), 1e-300)
        x /= x.sum(axis=1, keepdims=True)
        if np.max(np.abs(x.mean(axis=0) - target)) < tolerance:
            break
    return x


def tempered_posterior_draws(prior: FabricPrior, comparisons: Sequence[np.ndarray],
                             reference: np.ndarray, draws: int,
                             rng: np.random.Generator) -> np.ndarray:
    """Draws of the match posterior given a drawn model: ``[draws, C]`` (rows sum to 1, their
    mean the posterior; see the module docstring)."""
    d = prior.dims
    fit = fit_tempered(prior, comparisons, reference)
    groups = [np.asarray(c, dtype=np.float64).reshape(-1, d) for c in comparisons]
    ref = np.asarray(reference, dtype=np.float64).reshape(-1, d)
    n = np.array([len(g) for g in groups], dtype=np.float64)
    mean = np.array([g.mean(axis=0) if len(g) else np.zeros(d) for g in groups])
    ref_mean = ref.mean(axis=0)
    s = prior.spread * fit.within
    b = prior.between * fit.between
    rate = LEARNING_RATES[systematic_sample(fit.rate_weights, draws, rng)]
    match = np.empty(draws, dtype=np.int64)
    for value in np.unique(rate):
        rows = np.flatnonzero(rate == value)
        match[rows] = systematic_sample(_softmax(value * fit.log_evidence), len(rows), rng)
    own = np.arange(len(groups))[None, :] == match[:, None]          # [draws, C]
    count = n[None, :] + own * len(ref)
    centre = np.where(own[..., None],
                      (n[:, None] * mean + len(ref) * ref_mean)[None] / count[..., None],
                      mean[None])
    shrink = s + count[..., None] * b                                 # [draws, C, d]
    mu = (count[..., None] * b * centre / shrink
          + np.sqrt(s * b / shrink) * rng.standard_normal(shrink.shape))
    logits = -0.5 * len(ref) * ((ref_mean - mu) ** 2).sum(axis=2) / s
    return scale_to_mean(_softmax(rate[:, None] * logits, axis=1), fit.posterior)


class TemperedPldaLearner(PldaLearner):
    """:class:`~robot.model.plda.PldaLearner` with the spreads and the learning rate set per
    trial (:func:`tempered_match_posterior`, :func:`tempered_posterior_draws`); the same
    prior file, settings and interface (the prior's ``nu`` is not used: the model is
    Gaussian, its spreads the trial's)."""

    posterior_rule = staticmethod(tempered_match_posterior)
    draws_rule = staticmethod(tempered_posterior_draws)
