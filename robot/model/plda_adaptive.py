"""PLDA whose within-fabric spread each trial sets from its own comparison touches
(``model: plda-adaptive``).

:mod:`robot.model.plda` learns how far touches of one fabric spread from the catalogue's
families. A family the catalogue lacks spreads differently, and not all in one direction:
on the five leave-one-family-out families, a temperature fitted on the other four helps
some families and spoils the rest (docs/robot-plda.md, "calibration").

A trial itself shows how this family spreads: every comparison touch has a known
platform. This learner scales the prior's spread ``kappa`` by ``tau`` from a fixed grid,
log-uniform over :data:`SPREAD_SCALES` (1/16 to 64), and weighs each ``tau`` by how well
it predicts the platforms of the trial's own comparison touches
(:func:`spread_weights`): in the sub-trial ``(i, t)`` comparison ``i``'s ``t``-th touch is
the reference, and every comparison is seen with one touch fewer (its ``t``-th, cyclically;
a comparison with one touch keeps it), so the sub-trials look like the trial one touch
earlier. The weights are ``softmax_tau sum_(i, t) log P_tau(i | sub-trial)``: a pseudo-
likelihood (Besag 1975) of the touches whose answer is known. The match posterior is the
mixture ``sum_tau w_tau P_tau(h | D)`` (:func:`adaptive_match_posterior`). Each ``tau`` is
a whole PLDA model, so a posterior draw first draws ``tau`` (systematic sampling of the
weights), then the rest as :func:`~robot.model.plda.posterior_draws` does under it: the
draws' mean is the mixture (:func:`adaptive_posterior_draws`), and the strategies read the
draws as they read plda's.

With no comparison touched twice there is no sub-trial, the weights stay the grid's
(uniform), and the posterior is the plain average over the grid.

Examples
--------
>>> from robot.model.plda import FabricPrior
>>> rng = np.random.default_rng(0)
>>> prior = FabricPrior(centre=np.zeros(3), projection=np.eye(3), between=np.full(3, 9.0))
>>> means = rng.normal(0, 3, (4, 3))
>>> touches = [means[i] + rng.normal(0, 1, (2, 3)) for i in range(4)]
>>> reference = means[2] + rng.normal(0, 1, (1, 3))  # comparison 3 is the match
>>> int(adaptive_match_posterior(prior, touches, reference).argmax())
2
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from robot.model.plda import (
    FabricPrior,
    PldaLearner,
    _hypotheses,
    _softmax,
    _stats,
    log_evidence,
    posterior_draws,
    systematic_sample,
)

__all__ = ["SPREAD_SCALES", "AdaptivePldaLearner", "adaptive_match_posterior",
           "adaptive_posterior_draws", "spread_weights", "sub_trials"]

SPREAD_SCALES = np.exp(np.linspace(np.log(1 / 16), np.log(64), 19))
"""``tau``: the prior's spread times 1/16 to 64, evenly in log (a factor of 1.41 apart): wide
enough that no family measured sits at its end."""


def _scaled(prior: FabricPrior, tau: float) -> FabricPrior:
    return replace(prior, spread=float(prior.spread * tau))


def sub_trials(groups: Sequence[np.ndarray], dims: int
               ) -> tuple[tuple[np.ndarray, np.ndarray, np.ndarray], np.ndarray, np.ndarray] | None:
    """The module docstring's sub-trials of comparison touches ``groups`` (``[n_i, d]`` each):
    per sub-trial ``(i, t)`` the groups' statistics with one touch fewer (count ``[S, C]``,
    mean and scatter ``[S, C, d]``), the reference ``groups[i][t]`` (``[S, d]``) and the
    truth ``i`` (``[S]``); ``None`` where no comparison was touched twice.

    >>> (n, _, _), references, truth = sub_trials([np.zeros((2, 1)), np.ones((1, 1))], 1)
    >>> n.tolist(), truth.tolist()
    ([[1.0, 1.0], [1.0, 1.0]], [0, 0])
    """
    if max((len(g) for g in groups), default=0) < 2:
        return None
    stats, references, truth = [], [], []
    for t in range(max(len(g) for g in groups)):
        kept = [_stats(np.delete(g, t % len(g), axis=0) if len(g) >= 2 else g, dims)
                for g in groups]
        for i, g in enumerate(groups):
            if len(g) >= 2 and t < len(g):
                stats.append(kept)
                references.append(g[t])
                truth.append(i)
    n, mean, scatter = (np.array([[group[part] for group in kept] for kept in stats])
                        for part in range(3))                       # [S, C], [S, C, d]
    return (n, mean, scatter), np.array(references), np.array(truth)


def spread_weights(prior: FabricPrior, comparisons: Sequence[np.ndarray],
                   scales: np.ndarray = SPREAD_SCALES) -> np.ndarray:
    """The weight of each spread scale ``tau``: how well it predicts the platforms of the
    trial's own comparison touches (the module docstring's sub-trials): ``[len(scales)]``.

    Parameters
    ----------
    prior : FabricPrior
    comparisons : sequence of numpy.ndarray
        Per comparison its touches in prior coordinates (``[n_i, d]``).
    scales : numpy.ndarray
        The grid of ``tau``.

    Examples
    --------
    >>> from robot.model.plda import FabricPrior
    >>> prior = FabricPrior(np.zeros(2), np.eye(2), np.full(2, 9.0))
    >>> spread_weights(prior, [np.zeros((1, 2))] * 4, np.array([1.0, 2.0])).tolist()
    [0.5, 0.5]
    """
    d = prior.dims
    subs = sub_trials([np.asarray(c, dtype=np.float64).reshape(-1, d) for c in comparisons], d)
    if subs is None:
        return np.full(len(scales), 1.0 / len(scales))
    (n, mean, scatter), references, truth = subs
    rows = np.arange(len(truth))
    score = np.empty(len(scales))
    for k, tau in enumerate(scales):
        evidence = _hypotheses(_scaled(prior, tau), n, mean, scatter, np.ones(len(rows)),
                               references, np.zeros_like(references)).log_evidence
        score[k] = np.sum(evidence[rows, truth] - np.logaddexp.reduce(evidence, axis=1))
    return _softmax(score)


def adaptive_match_posterior(prior: FabricPrior, comparisons: Sequence[np.ndarray],
                             reference: np.ndarray,
                             scales: np.ndarray = SPREAD_SCALES) -> np.ndarray:
    """``sum_tau w_tau P_tau(h | D)``: the match posterior, the spread set by the trial's own
    comparison touches (:func:`spread_weights`): ``[C]``."""
    weights = spread_weights(prior, comparisons, scales)
    posteriors = np.stack([_softmax(log_evidence(_scaled(prior, tau), comparisons, reference))
                           for tau in scales])
    return weights @ posteriors


def adaptive_posterior_draws(prior: FabricPrior, comparisons: Sequence[np.ndarray],
                             reference: np.ndarray, draws: int, rng: np.random.Generator,
                             scales: np.ndarray = SPREAD_SCALES) -> np.ndarray:
    """Draws of the match posterior given a drawn model: ``[draws, C]``.

    Each draw's ``tau`` comes from :func:`spread_weights` (systematic sampling), the rest
    from :func:`~robot.model.plda.posterior_draws` under the prior with that spread; the
    draws are returned in random order."""
    chosen = systematic_sample(spread_weights(prior, comparisons, scales), draws, rng)
    out = np.empty((draws, len(comparisons)))
    for k in np.unique(chosen):
        rows = np.flatnonzero(chosen == k)
        out[rows] = posterior_draws(_scaled(prior, scales[k]), comparisons, reference,
                                    len(rows), rng)
    return out


class AdaptivePldaLearner(PldaLearner):
    """:class:`~robot.model.plda.PldaLearner` with the spread set per trial
    (:func:`adaptive_match_posterior`, :func:`adaptive_posterior_draws`); the same prior
    file, settings and interface."""

    posterior_rule = staticmethod(adaptive_match_posterior)
    draws_rule = staticmethod(adaptive_posterior_draws)
