"""Entropy (the paper, section III-C): touch where the expected entropy term is largest.

``score_i = mean_k E_m[-p_i^k ln p_i^k]`` with ``0 ln 0 = 0``.
"""

from __future__ import annotations

import numpy as np

from robot.strategies.base import Strategy, check_probs, register_strategy

__all__ = ["Entropy"]


@register_strategy
class Entropy(Strategy):
    """``score_i = mean_k E_m[-p_i^k ln p_i^k]`` (``0 ln 0 = 0``)."""

    name = "entropy"
    order = 2
    in_paper = True

    def score(self, probs: np.ndarray) -> np.ndarray:
        p = check_probs(probs)
        with np.errstate(divide="ignore", invalid="ignore"):
            terms = np.where(p > 0, -p * np.log(p), 0.0)
        return terms.mean(axis=0).mean(axis=0)
