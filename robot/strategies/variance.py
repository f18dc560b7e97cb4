"""Variance (the paper, section III-C): touch where the dropout masks disagree most.

``score_i = mean_k Var_m[p(i | o_k, m)]``, the population variance over masks,
averaged over the reference copies.

Examples
--------
>>> import numpy as np
>>> probs = np.array([[[0.7, 0.1, 0.1, 0.1]], [[0.1, 0.1, 0.7, 0.1]]])  # 2 masks, 1 copy
>>> Variance().score(probs).round(2).tolist()
[0.09, 0.0, 0.09, 0.0]
"""

from __future__ import annotations

import numpy as np

from robot.strategies.base import Strategy, check_probs, register_strategy

__all__ = ["Variance"]


@register_strategy
class Variance(Strategy):
    """``score_i = mean_k Var_m[p(i | o_k, m)]`` (population variance over masks)."""

    name = "variance"
    order = 1
    in_paper = True

    def score(self, probs: np.ndarray) -> np.ndarray:
        return check_probs(probs).var(axis=0).mean(axis=0)
