"""Random (the paper, section III-C): a platform uniform over 1-4, from the strategy's own
seeded generator."""

from __future__ import annotations

import numpy as np

from robot.strategies.base import Strategy, check_probs, register_strategy

__all__ = ["RandomChoice"]


@register_strategy
class RandomChoice(Strategy):
    """Uniform over the four platforms, from the strategy's own generator."""

    name = "random"
    order = 3
    in_paper = True

    def score(self, probs: np.ndarray) -> np.ndarray:
        check_probs(probs)
        return self.np_random.random(probs.shape[-1])
