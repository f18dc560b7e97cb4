"""Acquisition strategies: which comparison platform to touch next.

Each strategy is a small class with one scoring method, as baal's heuristics
are. The input everywhere is the MC-dropout prediction for the reference:

``probs``: array ``[n_mc, n_ref, 4]``: ``probs[m, k, i - 1] = p(i | o_k, m)``,
the probability of platform ``i`` for reference copy ``k`` under dropout
mask ``m``.

The paper's strategies (section III-C):

- :class:`Variance`: ``argmax_i mean_k Var_m[p(i | o_k, m)]``;
- :class:`Entropy`: ``argmax_i mean_k E_m[-p_i^k ln p_i^k]``;
- :class:`RandomChoice`: uniform over 1-4;
- :class:`YOTO`: no touch after the initial five.

And one of this suite's own, :class:`TopTwo`: top-two Thompson sampling (Russo
2016, "Simple Bayesian algorithms for best-arm identification"). The task is
to identify the one platform that matches; each MC sample is a posterior
sample of the model, whose argmax is that sample's guess. TTTS touches the
sample's guess (the *leader*) with probability ``beta``, otherwise a
*challenger*: the guess of another sample that disagrees. Its touches go to
the contenders, not to a platform whose probability is merely noisy.

Examples
--------
>>> import numpy as np
>>> probs = np.array([[[0.7, 0.1, 0.1, 0.1]], [[0.1, 0.1, 0.7, 0.1]]])  # 2 masks, 1 copy
>>> Variance().score(probs).round(2).tolist()
[0.09, 0.0, 0.09, 0.0]
"""

from __future__ import annotations

from abc import ABC, abstractmethod

import numpy as np

from protocols.errors import TartError

__all__ = [
    "STRATEGIES",
    "YOTO",
    "Entropy",
    "RandomChoice",
    "Strategy",
    "TopTwo",
    "Variance",
    "make_strategy",
    "mean_entropy",
]


def _check(probs: np.ndarray) -> np.ndarray:
    probs = np.asarray(probs, dtype=np.float64)
    if probs.ndim != 3:
        raise ValueError(f"probs must be [n_mc, n_ref, n_platforms], got shape {probs.shape}")
    if not np.all(np.isfinite(probs)):
        raise ValueError("probs holds non-finite values")
    return probs


def mean_entropy(probs: np.ndarray) -> float:
    """Entropy (nats) of the mean prediction ``mean_{m,k} p``; ``probs`` ``[n_mc, n_ref, C]``."""
    p = _check(probs).mean(axis=(0, 1))
    p = p[p > 0]
    return float(-(p * np.log(p)).sum())


class Strategy(ABC):
    """Choose the next comparison platform (1-4) from MC-dropout predictions.

    Subclasses override :meth:`score`; :meth:`select` takes its argmax (ties
    go to the lowest platform). A strategy with ``touches = False`` (YOTO)
    never touches after the initial phase.
    """

    name: str = "strategy"
    touches: bool = True

    def __init__(self) -> None:
        self.np_random = np.random.default_rng()

    def reset(self, *, seed: int | None = None) -> None:
        """Start a trial; reseed the strategy's own generator."""
        self.np_random = np.random.default_rng(seed)

    @abstractmethod
    def score(self, probs: np.ndarray) -> np.ndarray:
        """Scores of platforms 1-4: ``[n_mc, n_ref, 4]`` → ``[4]`` (higher = touch)."""

    def select(self, probs: np.ndarray) -> int:
        """The platform (1-4) to touch next."""
        return int(np.argmax(self.score(probs))) + 1


class Variance(Strategy):
    """``score_i = mean_k Var_m[p(i | o_k, m)]`` (population variance over masks)."""

    name = "variance"

    def score(self, probs: np.ndarray) -> np.ndarray:
        return _check(probs).var(axis=0).mean(axis=0)


class Entropy(Strategy):
    """``score_i = mean_k E_m[-p_i^k ln p_i^k]`` (``0 ln 0 = 0``)."""

    name = "entropy"

    def score(self, probs: np.ndarray) -> np.ndarray:
        p = _check(probs)
        with np.errstate(divide="ignore", invalid="ignore"):
            terms = np.where(p > 0, -p * np.log(p), 0.0)
        return terms.mean(axis=0).mean(axis=0)


class RandomChoice(Strategy):
    """Uniform over the four platforms, from the strategy's own generator."""

    name = "random"

    def score(self, probs: np.ndarray) -> np.ndarray:
        _check(probs)
        return self.np_random.random(probs.shape[-1])


class YOTO(Strategy):
    """You Only Touch Once: decide right after the initial five touches."""

    name = "yoto"
    touches = False

    def score(self, probs: np.ndarray) -> np.ndarray:
        return np.zeros(_check(probs).shape[-1])

    def select(self, probs: np.ndarray) -> int:
        raise TartError("YOTO never touches after the initial phase")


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
    """

    name = "toptwo"

    def __init__(self, beta: float = 0.5) -> None:
        super().__init__()
        if not 0.0 <= beta <= 1.0:
            raise ValueError(f"beta must be in [0, 1], got {beta}")
        self.beta = float(beta)

    def score(self, probs: np.ndarray) -> np.ndarray:
        p = _check(probs)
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


STRATEGIES: dict[str, type[Strategy]] = {
    cls.name: cls for cls in (Variance, Entropy, RandomChoice, YOTO, TopTwo)
}


def make_strategy(name: str) -> Strategy:
    """A fresh strategy by name (``variance``, ``entropy``, ``random``, ``yoto``, ``toptwo``)."""
    try:
        return STRATEGIES[name]()
    except KeyError:
        raise TartError(f"unknown strategy {name!r} (one of {', '.join(STRATEGIES)})") from None
