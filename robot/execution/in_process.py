"""The executor that runs trial tasks one after another in this process."""

from __future__ import annotations

from collections.abc import Iterator, Sequence

from robot.arm.interface import Arm
from robot.execution.tasks import TRIAL_THREADS, PlanJob, TrialResult, TrialTask, trial_threads
from robot.runs.trial import run_trial
from robot.sensors.interface import Sensor
from robot.strategies import make_strategy

__all__ = ["InProcessExecutor"]


class InProcessExecutor:
    """Run the tasks one after another in this process (``tart robot run``, ``--workers 1``).

    Parameters
    ----------
    sensors
        One sensor for every job, or one per job (indexed like the jobs).
    arm
        Moves and presses (default: none).
    threads
        Torch threads per trial (default :data:`TRIAL_THREADS`, as the Ray
        tasks use: see there why it is fixed).
    """

    def __init__(self, sensors: Sensor | Sequence[Sensor], arm: Arm | None = None,
                 threads: int = TRIAL_THREADS):
        self.sensors = sensors
        self.arm = arm
        self.threads = threads

    def _sensor(self, job: int) -> Sensor:
        if isinstance(self.sensors, Sensor):
            return self.sensors
        return self.sensors[job]

    def __call__(self, jobs: Sequence[PlanJob], tasks: Sequence[TrialTask]
                 ) -> Iterator[tuple[TrialTask, TrialResult]]:
        for task in tasks:
            planned = task.planned
            try:
                with trial_threads(self.threads):
                    outcomes = run_trial(planned.layout,
                                         strategy=make_strategy(planned.strategy),
                                         budgets=planned.budgets,
                                         settings=jobs[task.job].settings,
                                         sensor=self._sensor(task.job), seeds=planned.seeds,
                                         agents=planned.labels, matched_to=planned.matched_to,
                                         arm=self.arm)
            except Exception as exc:  # handed to the driver, which stops the run
                yield task, exc
                return
            yield task, outcomes
