"""Run planned trials in a few local worker processes: all of one machine's cores, no Ray.

A trial runs on one torch thread (:data:`robot.execution.driver.TRIAL_THREADS`, which keeps
its records bit-identical wherever it runs), so ``tart robot run`` and ``tart
demo`` on a 2-core machine would leave a core idle. :class:`LocalPoolExecutor`
is an :class:`robot.execution.driver.Executor` that runs the trials side by side in
``workers`` processes of this machine; the driver still commits every result
itself as it comes back (:func:`robot.execution.driver.execute_plans`), so the records are
the same as those of a sequential run (tested byte for byte, timing aside).

Each worker builds its own sensor from the protocol, exactly as a Ray worker
does (the task body is shared: :func:`robot.execution.ray_cluster.trial_task`).
Workers are started with ``spawn`` (a fresh interpreter; forking a process
that holds torch's thread pools is not safe). A worker that dies takes its
trial with it: the run stops with one line, and a rerun resumes (the Ray
executor retries instead).
"""

from __future__ import annotations

import multiprocessing
import warnings
from collections.abc import Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass
from pathlib import Path

from protocols import TartError
from robot.execution.tasks import PlanJob, TrialResult, TrialTask, trial_task
from robot.runs.run_protocol import RobotRunProtocol

__all__ = ["LocalPoolExecutor"]


@dataclass
class LocalPoolExecutor:
    """Run trial tasks in ``workers`` local processes; yield each result as it finishes.

    Parameters
    ----------
    cells
        For every job (same order as the jobs handed to
        :func:`robot.execution.driver.execute_plans`): its protocol and the folder its
        relative paths are resolved against.
    workers
        Worker processes (at least 1).
    max_in_flight
        Most tasks submitted at once (default: twice ``workers``), so a killed
        driver loses at most those.

    Examples
    --------
    >>> LocalPoolExecutor([], workers=2).max_in_flight
    4
    """

    cells: Sequence[tuple[RobotRunProtocol, Path]]
    workers: int = 2
    max_in_flight: int = 0

    def __post_init__(self) -> None:
        if self.workers < 1:
            raise TartError(f"workers must be at least 1, got {self.workers}")
        self.max_in_flight = self.max_in_flight or 2 * self.workers

    def __call__(self, jobs: Sequence[PlanJob], tasks: Sequence[TrialTask]
                 ) -> Iterator[tuple[TrialTask, TrialResult]]:
        if not tasks:
            return
        pending = list(tasks)[::-1]
        context = multiprocessing.get_context("spawn")
        # spawn starts each worker with fork + exec at once, which is safe; JAX's fork
        # hook warns about any fork all the same
        warnings.filterwarnings("ignore", message=r"os\.fork\(\) was called",
                                category=RuntimeWarning)
        pool = ProcessPoolExecutor(min(self.workers, len(tasks)), mp_context=context)
        running: dict[Future, TrialTask] = {}
        try:
            while pending or running:
                while pending and len(running) < self.max_in_flight:
                    task = pending.pop()
                    spec, base = self.cells[task.job]
                    running[pool.submit(trial_task, spec, str(base), jobs[task.job].settings,
                                        task.planned)] = task
                finished, _ = wait(running, return_when=FIRST_COMPLETED)
                for future in finished:
                    task = running.pop(future)
                    try:
                        outcomes, _placement = future.result()
                    except BrokenProcessPool:
                        yield task, TartError(
                            f"a worker process died running trial {task.planned.layout.trial} "
                            f"of {', '.join(task.planned.labels)}; rerun to resume")
                        return
                    except Exception as exc:  # the trial's own error: stop the run
                        yield task, exc
                        return
                    yield task, outcomes
        finally:
            for future in running:
                future.cancel()
            pool.shutdown(wait=True, cancel_futures=True)
