"""TopTwo: top-two Thompson sampling over the MC-dropout samples (this suite's own).

Russo 2016, "Simple Bayesian algorithms for best-arm identification". The task
is to identify the one platform that matches; each MC sample is a posterior
sample of the model, whose argmax is that sample's guess. TTTS touches the
sample's guess (the *leader*) with probability ``beta``, otherwise a
*challenger*: the guess of another sample that disagrees. Its touches go to
the contenders, not to a platform whose probability is merely noisy.

A protocol sets ``beta``: ``strategies: [{name: toptwo, beta: 0.6}]``.

Examples
--------
>>> import numpy as np
>>> probs = np.array([[[0.7, 0.1, 0.1, 0.1]], [[0.1, 0.1, 0.7, 0.1]]])  # 2 masks, 1 copy
>>> TopTwo().score(probs).tolist(), TopTwo(beta=1.0).score(probs).tolist()
([0.5, 0.0, 0.5, 0.0], [0.5, 0.0, 0.5, 0.0])
"""

from __future__ import annotations

import numpy as np
from pydantic import Field

from robot.strategies.base import Strategy, StrategyParams, check_probs, register_strategy

__all__ = ["TopTwo", "TopTwoParams"]


class TopTwoParams(StrategyParams):
    """TopTwo's parameter."""

    beta: float = Field(0.5, ge=0.0, le=1.0,
                        description="Probability of touching the leader rather than a "
                                    "challenger")


@register_strategy
class TopTwo(Strategy):
    """Top-two Thompson sampling over the MC-dropout samples.

    ``leader_i`` = fraction of masks ``m`` whose reference prediction
    (``mean_k p(· | o_k, m)``) has its argmax at ``i``. A leader ``j`` is
    drawn from it; with probability ``beta`` it is touched, else a challenger
    drawn from the leader distribution without ``j`` (``leader_i / (1 - leader_j)``).
    :meth:`score` is the resulting probability of touching each platform:

    ``P(i) = beta * leader_i + (1 - beta) * sum_{j != i} leader_j * leader_i / (1 - leader_j)``.

    When every mask agrees on ``j`` the challenger is the platform with the
    next-highest mean probability. :meth:`select` draws from ``P``.

    Parameters
    ----------
    beta : float
        In [0, 1] (:class:`TopTwoParams`, default 0.5).
    """

    name = "toptwo"
    Params = TopTwoParams
    order = 5

    @property
    def beta(self) -> float:
        """The probability of touching the leader."""
        return float(self.params.beta)  # type: ignore[attr-defined]

    def score(self, probs: np.ndarray) -> np.ndarray:
        p = check_probs(probs)
        per_mask = p.mean(axis=1)  # [n_mc, C]
        n_classes = per_mask.shape[1]
        leader = np.bincount(per_mask.argmax(axis=1), minlength=n_classes) / per_mask.shape[0]
        mean = per_mask.mean(axis=0)
        challenger = np.zeros(n_classes)
        for j in range(n_classes):
            if leader[j] == 0:
                continue
            rest = 1.0 - leader[j]
            if rest > 1e-12:
                given_j = leader / rest
                given_j[j] = 0.0
            else:  # all masks agree on j: the runner-up by mean probability
                given_j = np.zeros(n_classes)
                order = np.argsort(-mean, kind="stable")
                given_j[next(i for i in order if i != j)] = 1.0
            challenger += leader[j] * given_j
        return self.beta * leader + (1.0 - self.beta) * challenger

    def select(self, probs: np.ndarray) -> int:
        chance = self.score(probs)
        return int(self.np_random.choice(len(chance), p=chance / chance.sum())) + 1
