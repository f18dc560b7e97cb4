"""YOTO, You Only Touch Once (the paper, section III-C): decide right after the initial
touches; its only budget is the initial five (:func:`robot.core.budget.strategy_budgets`)."""

from __future__ import annotations

import numpy as np

from protocols.errors import TartError
from robot.strategies.base import Strategy, check_probs, register_strategy

__all__ = ["YOTO"]


@register_strategy
class YOTO(Strategy):
    """You Only Touch Once: decide right after the initial five touches."""

    name = "yoto"
    touches = False
    order = 4
    in_paper = True

    def score(self, probs: np.ndarray) -> np.ndarray:
        return np.zeros(check_probs(probs).shape[-1])

    def select(self, probs: np.ndarray) -> int:
        raise TartError("YOTO never touches after the initial phase")
