"""Balanced: touch the comparison touched least so far (ties at random), so that every
comparison gets its share of the budget: at 9 touches two each, at 15 three or four.

A baseline, not one of the paper's: with Random's unequal counts the ``plda`` learners are
over-confident exactly where the match's comparison was touched least
(docs/robot-plda.md, "where its confidence goes wrong"); this strategy shows the learners
with the counts kept even. Like :class:`~robot.strategies.information.ExpectedInformation`
it counts the touches itself: the initial phase touched every comparison once, and each
:meth:`Balanced.select` since :meth:`~robot.strategies.base.Strategy.reset` was touched.

Examples
--------
>>> strategy = Balanced()
>>> strategy.reset(seed=0)
>>> probs = np.full((2, 1, 4), 0.25)
>>> first, then = ([strategy.select(probs) for _ in range(4)] for _ in range(2))
>>> sorted(first), sorted(then), strategy.counts()
([1, 2, 3, 4], [1, 2, 3, 4], [3, 3, 3, 3])
"""

from __future__ import annotations

import numpy as np

from robot.strategies.base import Strategy, check_probs, register_strategy

__all__ = ["Balanced"]


@register_strategy
class Balanced(Strategy):
    """The comparison touched least so far; among those, one at random (its own generator)."""

    name = "balanced"
    order = 7

    def reset(self, *, seed: int | None = None) -> None:
        super().reset(seed=seed)
        self._selected: list[int] = []

    def counts(self, n_platforms: int = 4) -> list[int]:
        """Touches of comparisons 1-4 so far: the initial one each, and every selection."""
        selected = getattr(self, "_selected", [])
        return [1 + selected.count(j) for j in range(1, n_platforms + 1)]

    def score(self, probs: np.ndarray) -> np.ndarray:
        """Minus each comparison's touches, plus a uniform tie-break below 1 (``[4]``)."""
        n = check_probs(probs).shape[-1]
        return -np.asarray(self.counts(n), dtype=np.float64) + self.np_random.random(n)

    def select(self, probs: np.ndarray) -> int:
        """The least-touched comparison (1-4), counted as touched."""
        choice = super().select(probs)
        if not hasattr(self, "_selected"):
            self._selected = []
        self._selected.append(choice)
        return choice
