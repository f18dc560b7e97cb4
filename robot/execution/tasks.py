"""What an executor is handed and how a worker runs it: trial tasks, plan jobs, the
protocol's sensor and arm, the fixed torch thread count, and the body of one task.

Every executor (:mod:`robot.execution.in_process`, :mod:`robot.execution.pool`,
:mod:`robot.execution.ray_cluster`) builds on this module and on nothing of the
driver (:mod:`robot.execution.driver`), which in turn chooses among them.
"""

from __future__ import annotations

import os
import socket
import time
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

from robot.arm.interface import Arm
from robot.model.learner import LearnerSettings
from robot.runs.plan import PlannedTrial, RunPlan
from robot.runs.run_protocol import RobotRunProtocol
from robot.runs.trial import TrialOutcome, run_trial
from robot.sensors.interface import Sensor
from robot.strategies import make_strategy

__all__ = [
    "TRIAL_THREADS",
    "Executor",
    "Placement",
    "PlanJob",
    "TrialResult",
    "TrialTask",
    "make_protocol_arm",
    "make_protocol_sensor",
    "trial_task",
    "trial_threads",
]

_SENSORS: dict[tuple[str, str], Sensor] = {}  # per worker process: (sensor settings, base)


def make_protocol_sensor(protocol: RobotRunProtocol, base: Path) -> Sensor:
    """The sensor a protocol names, built by its kind's settings model (paths relative to
    ``base``, the YAML's folder; :meth:`robot.sensors.interface.SensorSettings.build`)."""
    return protocol.sensor.build(base)


def make_protocol_arm(protocol: RobotRunProtocol, base: Path, dry_run: bool = False) -> Arm:
    """The arm a protocol names, built by its kind's settings model (a calibration file
    relative to ``base``; :meth:`robot.arm.interface.ArmSettings.build`)."""
    return protocol.arm.build(base, dry_run=dry_run)


@dataclass(frozen=True)
class TrialTask:
    """One planned trial of one job, as an executor receives it."""

    job: int  # index of its PlanJob in the list given to execute_plans
    planned: PlannedTrial


@dataclass
class PlanJob:
    """One plan, the settings its trials run with and where its records go."""

    plan: RunPlan
    settings: LearnerSettings
    out: Path
    provenance: dict[str, Any] = field(default_factory=dict)
    name: str = "robot"


TrialResult = list[TrialOutcome] | BaseException
"""What an executor yields per task: the trial's outcomes (one per run it feeds), or
the exception that stopped it."""


class Executor(Protocol):
    """Runs trial tasks and yields ``(task, outcomes or exception)`` as each finishes.

    Completion order is free: the driver commits each result as it comes, and
    :class:`~robot.runs.trial.RunRecords` sorts rows by trial, so the files do not
    depend on it. :class:`InProcessExecutor` runs them one by one here; the
    Ray executor (:mod:`robot.execution.ray_cluster`) runs them on a cluster.
    """

    def __call__(self, jobs: Sequence[PlanJob], tasks: Sequence[TrialTask]
                 ) -> Iterator[tuple[TrialTask, TrialResult]]: ...


TRIAL_THREADS = 1
"""Torch threads a trial runs on, wherever it runs.

Results depend, in their last bits, on how many threads split torch's
reductions, and a last-bit difference can flip a strategy's choice and so the
trajectory. One fixed count makes a trial's records the same on any machine
and executor (a sweep's Ray tasks, ``--workers 1``, ``tart robot run``; tested
byte for byte); parallelism comes from running trials side by side
(``tart robot sweep``) instead.
"""


@contextmanager
def trial_threads(threads: int = TRIAL_THREADS) -> Iterator[None]:
    """Run the block with ``threads`` torch threads, then restore the previous count.

    Examples
    --------
    >>> import torch
    >>> before = torch.get_num_threads()
    >>> with trial_threads(1):
    ...     torch.get_num_threads()
    1
    >>> torch.get_num_threads() == before
    True
    """
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(threads)
    try:
        yield
    finally:
        torch.set_num_threads(before)


@dataclass(frozen=True)
class Placement:
    """Where one task ran: Ray node, host, worker process, and its wall time there."""

    node: str
    host: str
    pid: int
    wall_s: float


def _worker_sensor(spec: RobotRunProtocol, base: str) -> Sensor:
    key = (spec.sensor.model_dump_json(), base)
    sensor = _SENSORS.get(key)
    if sensor is None:
        sensor = _SENSORS[key] = make_protocol_sensor(spec, Path(base))
    return sensor


def trial_task(spec: RobotRunProtocol, base: str, settings: LearnerSettings,
               planned: PlannedTrial) -> tuple[list[TrialOutcome], Placement]:
    """The body of one Ray task: run one planned trial on one torch thread.

    Parameters
    ----------
    spec
        The cell's protocol (its sensor settings build the worker's sensor).
    base
        The folder the protocol's relative paths are resolved against.
    settings
        The learner's settings (weights already resolved).
    planned
        The trial.

    Returns
    -------
    tuple
        The trial's outcomes (one per run it feeds) and where it ran.
    """
    import torch

    torch.set_num_threads(TRIAL_THREADS)
    started = time.perf_counter()
    outcomes = run_trial(planned.layout, strategy=make_strategy(planned.strategy),
                         budgets=planned.budgets, settings=settings,
                         sensor=_worker_sensor(spec, base), seeds=planned.seeds,
                         agents=planned.labels, matched_to=planned.matched_to)
    node = "local"  # outside Ray: robot.execution.pool's workers, tests of the body
    try:
        import ray

        if ray.is_initialized():  # never start a Ray instance just to ask for a node id
            node = ray.get_runtime_context().get_node_id()
    except ImportError:
        pass
    return outcomes, Placement(str(node), socket.gethostname(), os.getpid(),
                               time.perf_counter() - started)
