"""One benchmark trial, played the way every benchmark plays it and summarised alike."""

from __future__ import annotations

import time

from robot.core.seeds import trial_seeds
from robot.model.learner import LearnerSettings
from robot.runs.trial import Layout, run_trial
from robot.sensors.interface import Sensor
from robot.strategies import make_strategy


def play(layout: Layout, strategy: str, budgets: list[int], settings: LearnerSettings,
         sensor: Sensor, seed: int) -> dict:
    """Run one trial to ``max(budgets)`` with the benchmark seeds of ``layout``.

    Returns ``correct`` (one 0/1 per budget), ``round0_s`` (round 0's decision latency),
    ``later_s`` (every later round's) and ``seconds`` (the trial's wall time).
    """
    started = time.perf_counter()
    outcomes = run_trial(layout, strategy=make_strategy(strategy), budgets=budgets,
                         settings=settings, sensor=sensor,
                         seeds=trial_seeds(seed, 0, None, layout.trial),
                         agents=[f"b{b}" for b in budgets])
    rounds = outcomes[-1].rounds
    return {"correct": [int(o.trial.correct) for o in outcomes],
            "round0_s": rounds[0].compute_s,
            "later_s": [r.compute_s for r in rounds[1:]],
            "seconds": time.perf_counter() - started}
