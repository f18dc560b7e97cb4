"""Which next-visit model explains a participant: held-out log-likelihood per touch.

Four models of the later visits (:data:`protocols.exploration.MODELS`), simplest first:

``uniform``
    the next object uniform over the four not visited last (no parameter);
``position``
    a fixed preference ``v`` over the five places, the reference included (4 parameters):
    the proposal is ``v`` whatever was chosen;
``leader``
    "revisit the leader": the reference with ``r``, the comparison finally chosen with
    ``s``, the others alike (2 parameters);
``full``
    the model of ``study/simulate.py``: ``r``, ``s`` and a positional preference among the
    comparisons not chosen (5 parameters).

Every model keeps the rule's "never twice in a row" (:func:`protocols.exploration.
transition_table`), so they differ only in the proposal. Each is scored by
leave-one-trial-out cross-validation: every trial's later visits are scored by the model
fitted to the participant's other trials, and the log-likelihoods are summed and divided
by the visits scored (nats per touch; ``ln(1/4) = −1.386`` is the uniform model's). A
model with more parameters wins only when they predict trials it did not see. The fits
for scoring are maximum a posteriori under add-one priors (Beta(2, 2) on ``r`` and ``s``,
Dirichlet(2) on a preference): a visit the other trials never showed must not score
``−∞``. The openings and the touch counts are the same in every model and left out.

Examples
--------
>>> import numpy as np
>>> trial = np.zeros((4, 5, 5)); trial[0, 1, 0] = trial[0, 0, 1] = 1  # 1 -> 0 -> 1
>>> scores = held_out_scores([trial] * 6)
>>> round(scores["uniform"][0] / scores["uniform"][1], 3)
-1.386
>>> scores["leader"][0] > scores["uniform"][0]
True
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from protocols.exploration import MODELS, proposal_table, transition_table
from protocols.records import N_COMPARISONS, OBJECTS
from study.exploration.likelihood import (
    _ETA,
    _OPEN,
    _TINY,
    RevisitLikelihood,
    _minimise,
    _softmax_backward,
    _with_prior,
    softmax_weights,
)

__all__ = ["N_PARAMETERS", "fitted_proposal", "held_out_scores", "score"]

N_PARAMETERS = {"uniform": 0, "position": 4, "leader": 2, "full": 5}
"""Free parameters of each model of :data:`protocols.exploration.MODELS`."""

_PRIOR = 1.0
_EVEN = np.full(N_COMPARISONS, 1.0 / N_COMPARISONS)


def _position(likelihood: RevisitLikelihood, x: np.ndarray) -> tuple[float, np.ndarray]:
    v = softmax_weights(x)
    q = np.broadcast_to(v, (N_COMPARISONS, len(OBJECTS))).copy()
    value, g = likelihood._of_q(q)
    v_ = np.maximum(v, _TINY)
    value -= _PRIOR * float(np.log(v_).sum())
    grad_v = g.sum(axis=0) - _PRIOR / v_
    return value, _softmax_backward(v, grad_v)


def _leader(likelihood: RevisitLikelihood, x: np.ndarray) -> tuple[float, np.ndarray]:
    value, d_r, d_s, _ = likelihood.nll_grad(x[0], x[1], _EVEN)
    value, d_r, d_s, _ = _with_prior(_PRIOR, x[0], x[1], _EVEN, value, d_r, d_s,
                                     np.zeros(N_COMPARISONS))
    value += _PRIOR * float(np.log(_EVEN).sum())  # no preference here: no prior on it
    return value, np.array([d_r, d_s])


def fitted_proposal(model: str, counts: np.ndarray) -> np.ndarray:
    """A model's proposal ``[4, 5]`` fitted (add-one MAP) to later-visit counts ``[4, 5, 5]``.

    Parameters
    ----------
    model : str
        One of :data:`protocols.exploration.MODELS`.
    counts : numpy.ndarray
        ``[4, 5, 5]`` later visits (:class:`~study.exploration.likelihood.RevisitLikelihood`).

    Returns
    -------
    numpy.ndarray
        ``q[c - 1, o]`` for every chosen comparison ``c``.
    """
    likelihood = RevisitLikelihood(counts)
    if model == "uniform":
        return np.full((N_COMPARISONS, len(OBJECTS)), 1.0 / len(OBJECTS))
    if model == "position":
        x, _ = _minimise(lambda x: _position(likelihood, x), [np.zeros(4)], [_ETA] * 4)
        return np.broadcast_to(softmax_weights(x), (N_COMPARISONS, len(OBJECTS))).copy()
    if model == "leader":
        x, _ = _minimise(lambda x: _leader(likelihood, x), [[0.2, 0.7], [0.5, 0.4]],
                         [_OPEN, _OPEN])
        return proposal_table(x[0], x[1], _EVEN)
    if model == "full":
        x, _ = likelihood.maximum(penalty=_PRIOR)
        return proposal_table(x[0], x[1], softmax_weights(x[2:]))
    raise ValueError(f"unknown model {model!r} (one of {', '.join(MODELS)})")


def score(proposal: np.ndarray, counts: np.ndarray) -> float:
    """Log-likelihood (nats) of later-visit counts ``[4, 5, 5]`` under a proposal ``[4, 5]``."""
    p = transition_table(np.asarray(proposal, dtype=np.float64))
    counts = np.asarray(counts, dtype=np.float64)
    mask = counts > 0
    return float((counts[mask] * np.log(np.maximum(p[mask], _TINY))).sum())


def held_out_scores(per_trial: Sequence[np.ndarray],
                    models: Sequence[str] = tuple(MODELS)) -> dict[str, tuple[float, int]]:
    """Leave-one-trial-out log-likelihood of every model.

    Parameters
    ----------
    per_trial : sequence of numpy.ndarray
        One ``[4, 5, 5]`` count table of later visits per trial (trials without later
        visits may be given; they score nothing).
    models : sequence of str
        Which models (default: all of :data:`protocols.exploration.MODELS`).

    Returns
    -------
    dict
        Model → ``(held-out log-likelihood, visits scored)``; ``(nan, 0)`` without later
        visits, or with a single trial holding them (nothing to fit the held-out trial on).
    """
    tables = [np.asarray(t, dtype=np.float64) for t in per_trial]
    total = np.sum(tables, axis=0) if tables else np.zeros((N_COMPARISONS, 5, 5))
    scored = [t for t in tables if t.sum() > 0]
    n = int(sum(t.sum() for t in scored))
    if len(scored) < 2:
        return {m: (float("nan"), 0) for m in models}
    out = {}
    for model in models:
        loglik = sum(score(fitted_proposal(model, total - held), held) for held in scored)
        out[model] = (float(loglik), n)
    return out
