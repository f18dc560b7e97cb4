"""Run planned trials as Ray tasks: on this machine, or on a cluster a lab already runs.

:class:`RayExecutor` is an :class:`robot.execution.driver.Executor`:
:func:`robot.execution.driver.execute_plans`
hands it the pending trials and commits each result as it comes back, so the
records are written by the driver alone, exactly as ``tart robot run`` writes
them. Each trial is one task:

- ``num_cpus=1`` and one torch thread inside (:data:`robot.execution.driver.TRIAL_THREADS`),
  so a node with N CPUs runs N trials at once without oversubscription;
- the worker builds the trial's sensor itself from the cell's (picklable)
  protocol and the folder its relative paths are resolved against
  (:func:`robot.execution.driver.make_protocol_sensor`), once per worker process and
  sensor; every node must therefore see the same files at the same paths
  (the catalogue, a replay data set, weights) — a shared folder, or the same
  checkout on every node;
- a worker that dies mid-task (killed, out of memory, node lost) is retried by
  Ray (``max_retries``); an error the trial raises itself (a bad image, a
  missing file) is not retried: it stops the sweep after the finished trials
  are committed;
- at most ``max_in_flight`` tasks are submitted at a time (default: twice the
  cluster's CPUs), so a driver killed mid-sweep loses at most those, and a
  rerun skips everything committed.

Ray is optional (``pip install -e ".[sweep]"``); nothing here imports it until
a sweep runs with more than one worker.
"""

from __future__ import annotations

import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from protocols import TartError
from robot.execution.tasks import Placement, PlanJob, TrialResult, TrialTask, trial_task
from robot.runs.run_protocol import RobotRunProtocol

__all__ = ["RAY_MISSING", "Placement", "RayExecutor", "import_ray"]

RAY_MISSING = ('a sweep with more than one worker runs on Ray, which is not installed: '
               'pip install -e ".[sweep]" (or run with --workers 1, in this process)')



def import_ray() -> Any:
    """Import Ray, or raise a one-line :class:`~protocols.TartError` saying how to install it."""
    try:
        import ray
    except ImportError:
        raise TartError(RAY_MISSING) from None
    return ray


@dataclass
class RayExecutor:
    """Run trial tasks on Ray and yield each result as it finishes.

    Parameters
    ----------
    cells
        For every job (same order as the jobs handed to
        :func:`robot.execution.driver.execute_plans`): its protocol and the folder its
        relative paths are resolved against.
    address
        ``None``: start a local Ray on this machine with ``num_cpus`` CPUs;
        ``"auto"`` or ``HOST:PORT``: join a running cluster (``ray start``).
        Ignored when Ray is already initialised in this process.
    num_cpus
        CPUs of the local Ray (default: all of this machine's).
    max_in_flight
        Most tasks submitted at once (default: twice the cluster's CPUs).
    max_retries
        Retries of a task whose worker died.

    ``placements`` collects, per finished task, its trial and :class:`Placement`.
    """

    cells: Sequence[tuple[RobotRunProtocol, Path]]
    address: str | None = None
    num_cpus: int | None = None
    max_in_flight: int | None = None
    max_retries: int = 3
    placements: list[tuple[TrialTask, Placement]] = field(default_factory=list)
    cluster_cpus: int = 0

    def _init(self, ray: Any) -> bool:
        if ray.is_initialized():
            return False
        options: dict[str, Any] = {"include_dashboard": False, "log_to_driver": False,
                                   "configure_logging": False}
        if self.address:
            options["address"] = self.address
        else:  # "local": a new Ray of our own, never one found in RAY_ADDRESS or /tmp/ray
            options["address"] = "local"
            options["num_cpus"] = self.num_cpus or os.cpu_count() or 1
        # local workers are forked by this Ray's raylet with its environment: put this
        # checkout on their path so they import the same code as the driver
        root = str(Path(__file__).resolve().parents[2])  # the folder holding robot/
        saved = os.environ.get("PYTHONPATH")
        os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (root, saved) if p)
        try:
            ray.init(**options)
        # Ray raises a bare Exception when its node does not register within its own
        # (fixed, 30 s) wait, e.g. on an overloaded machine: a user's condition, not a bug.
        # Any other exception class (a TypeError of ours, say) keeps its traceback.
        except Exception as exc:
            if (type(exc) is not Exception
                    and not isinstance(exc, (ConnectionError, RuntimeError, ValueError))):
                raise
            where = f"the Ray cluster at {self.address}" if self.address else "a local Ray"
            first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
            raise TartError(f"cannot start {where}: {first}") from None
        finally:
            if saved is None:
                os.environ.pop("PYTHONPATH", None)
            else:
                os.environ["PYTHONPATH"] = saved
        return True

    def __call__(self, jobs: Sequence[PlanJob], tasks: Sequence[TrialTask]
                 ) -> Iterator[tuple[TrialTask, TrialResult]]:
        if not tasks:
            return
        ray = import_ray()
        started_here = self._init(ray)
        try:
            yield from self._run(ray, jobs, tasks)
        finally:
            if started_here:
                ray.shutdown()

    def _run(self, ray: Any, jobs: Sequence[PlanJob], tasks: Sequence[TrialTask]
             ) -> Iterator[tuple[TrialTask, TrialResult]]:
        self.cluster_cpus = int(ray.cluster_resources().get("CPU", 1))
        limit = self.max_in_flight or max(2, 2 * self.cluster_cpus)
        remote = ray.remote(trial_task).options(num_cpus=1, max_retries=self.max_retries,
                                                retry_exceptions=False)
        specs = {}
        for index in {t.job for t in tasks}:
            spec, base = self.cells[index]
            specs[index] = (ray.put(spec), str(base), ray.put(jobs[index].settings))
        queue = list(tasks)
        queue.reverse()
        flying: dict[Any, TrialTask] = {}
        try:
            while queue or flying:
                while queue and len(flying) < limit:
                    task = queue.pop()
                    spec_ref, base, settings_ref = specs[task.job]
                    flying[remote.remote(spec_ref, base, settings_ref, task.planned)] = task
                done, _ = ray.wait(list(flying), num_returns=1)
                for ref in done:
                    task = flying.pop(ref)
                    try:
                        outcomes, placement = ray.get(ref)
                    except ray.exceptions.RayTaskError as err:  # the trial raised
                        cause = getattr(err, "cause", None)
                        yield task, cause if isinstance(cause, Exception) else TartError(
                            f"trial {task.planned.layout.trial} failed on a worker: "
                            f"{str(err).strip().splitlines()[-1]}")
                        return
                    except ray.exceptions.RayError as err:  # workers died past the retries
                        yield task, TartError(
                            f"trial {task.planned.layout.trial} of "
                            f"{', '.join(task.planned.labels)} was lost "
                            f"{self.max_retries + 1} times ({type(err).__name__}); the "
                            "finished trials are committed, rerun to go on")
                        return
                    self.placements.append((task, placement))
                    yield task, outcomes
        finally:
            for ref in flying:
                ray.cancel(ref, force=True)
