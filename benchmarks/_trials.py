"""One benchmark trial, played the way every benchmark plays it and summarised alike."""

from __future__ import annotations

import time

from robot.core.seeds import trial_seeds
from robot.model.learner import LearnerSettings
from robot.runs.trial import Layout, run_trial
from robot.sensors.interface import Sensor
from robot.strategies import make_strategy


def strategy_spec(text: str) -> str | dict:
    """A strategy named on a benchmark's command line: ``name`` or ``name:key=value;...``.

    >>> strategy_spec("eig:reference=choose"), strategy_spec("variance")
    ({'name': 'eig', 'reference': 'choose'}, 'variance')
    """
    name, _, rest = text.partition(":")
    if not rest:
        return name
    spec: dict = {"name": name}
    for item in rest.split(";"):
        key, _, value = item.partition("=")
        try:
            spec[key] = float(value) if "." in value else int(value)
        except ValueError:
            spec[key] = value
    return spec


def play(layout: Layout, strategy: str, budgets: list[int], settings: LearnerSettings,
         sensor: Sensor, seed: int) -> dict:
    """Run one trial to ``max(budgets)`` with the benchmark seeds of ``layout``.

    ``strategy`` is a name or ``name:key=value;...`` (:func:`strategy_spec`). Returns
    ``correct`` (one 0/1 per budget), ``reference_touches`` (touches of object 0 within
    each budget, the initial one included), ``comparison_touches`` (touches of objects 1-4
    within each budget), ``round0_s`` (round 0's decision latency),
    ``later_s`` (every later round's), ``posteriors`` (the recorded match posterior
    ``p_1..p_4`` at each budget) and ``seconds`` (the trial's wall time).
    """
    started = time.perf_counter()
    outcomes = run_trial(layout, strategy=make_strategy(strategy_spec(strategy)),
                         budgets=budgets,
                         settings=settings, sensor=sensor,
                         seeds=trial_seeds(seed, 0, None, layout.trial),
                         agents=[f"b{b}" for b in budgets])
    rounds = outcomes[-1].rounds
    return {"correct": [int(o.trial.correct) for o in outcomes],
            "reference_touches": [sum(t.object == 0 for t in o.touches) for o in outcomes],
            "comparison_touches": [[sum(t.object == i for t in o.touches) for i in range(1, 5)]
                                   for o in outcomes],
            "round0_s": rounds[0].compute_s,
            "later_s": [r.compute_s for r in rounds[1:]],
            "posteriors": [[o.rounds[-1].p_1, o.rounds[-1].p_2, o.rounds[-1].p_3,
                            o.rounds[-1].p_4] for o in outcomes],
            "seconds": time.perf_counter() - started}
