"""Touch budgets: the "at least five" rule and the YOTO rule, each stated once.

A budget is the total number of touches of a trial, the initial five (one of
every object) included, so rounds = budget − 5. Every other module asks here:
the protocol's validation (:class:`robot.runs.run_protocol.RobotRunProtocol`), the run
plan (:mod:`robot.runs.plan`) and the trial loop (:func:`robot.runs.trial.run_trial`).
"""

from __future__ import annotations

from collections.abc import Iterable

from protocols.records import OBJECTS

__all__ = ["INITIAL_TOUCHES", "check_budgets", "matched_budget", "strategy_budgets"]

INITIAL_TOUCHES = len(OBJECTS)
"""The initial phase: one touch of each object 0-4; the smallest budget."""


def check_budgets(budgets: Iterable[int]) -> list[int]:
    """Refuse an empty list or a budget under :data:`INITIAL_TOUCHES`; return them sorted.

    Raises ``ValueError`` (the protocol loader turns it into a located error).

    Examples
    --------
    >>> check_budgets([9, 5, 9])
    [5, 9]
    """
    budgets = [int(b) for b in budgets]
    if not budgets:
        raise ValueError("at least one budget")
    low = [b for b in budgets if b < INITIAL_TOUCHES]
    if low:
        raise ValueError(f"budget {low[0]} is under {INITIAL_TOUCHES} (the initial touches of "
                         "all five objects)")
    return sorted(set(budgets))


def matched_budget(n_touches: int) -> tuple[int, bool]:
    """The robot budget for a human trial of ``n_touches`` touches, and whether it was raised.

    A participant may answer before touching every object; the robot's initial
    phase still touches all five, so such a budget is raised to five (and the
    raise is recorded, see :mod:`robot.runs.plan`).

    Examples
    --------
    >>> matched_budget(7), matched_budget(3)
    ((7, False), (5, True))
    """
    raised = n_touches < INITIAL_TOUCHES
    return (INITIAL_TOUCHES if raised else int(n_touches)), raised


def strategy_budgets(touches_after_initial: bool, budgets: Iterable[int]) -> list[int]:
    """The budgets a strategy is run at: YOTO (no touch after the initial phase) gets only 5.

    Examples
    --------
    >>> strategy_budgets(True, [7, 9]), strategy_budgets(False, [7, 9])
    ([7, 9], [5])
    """
    return sorted(set(budgets)) if touches_after_initial else [INITIAL_TOUCHES]
