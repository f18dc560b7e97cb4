"""Robot runs: execute a run plan (:mod:`robot.runs.plan`) and write its records.

:func:`execute_plan` is the one way trials are run: ``tart robot run``
(:func:`run_protocol`), ``tart demo`` and the sweeps all plan first and then
call it. It runs every planned trial not yet on disk, writes each finished
trial's records atomically before the next starts, and skips finished trials
on a rerun (a killed run loses at most the trial in progress).

Records go to ``OUT/derivatives/tart-robot/sub-<run label>/beh/`` (labels:
:func:`robot.runs.plan.run_label`, e.g. ``variance09s0``, or ``variancem07s0`` matched
to participant 07).

Matched runs (``tart robot run PROTOCOL --matched-to DATA_DIR``): every
participant trial under ``DATA_DIR`` gets a robot trial with the same layout
and that trial's ``n_touches`` as budget (:func:`robot.runs.plan.plan_matched`); a
budget raised to 5 is recorded in the run's sidecar (``raised_budgets``) and
counted in the summary.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from robot.arm.interface import Arm, mark_aborted
from robot.core.errors import TouchAbortedError
from robot.execution.in_process import InProcessExecutor
from robot.execution.tasks import (
    TRIAL_THREADS,
    Executor,
    PlanJob,
    TrialTask,
    make_protocol_arm,
    make_protocol_sensor,
    trial_threads,
)
from robot.model.learner import LearnerSettings
from robot.runs.plan import RunPlan, plan_matched, plan_protocol
from robot.runs.run_protocol import RobotRunProtocol, load_robot_protocol
from robot.runs.trial import RunRecords, TrialOutcome
from robot.sensors.interface import Sensor

__all__ = [
    "TRIAL_THREADS",
    "Executor",
    "InProcessExecutor",
    "PlanJob",
    "RunSummary",
    "TrialTask",
    "execute_plan",
    "execute_plans",
    "make_protocol_arm",
    "make_protocol_sensor",
    "protocol_path",
    "protocol_provenance",
    "resolve_settings",
    "run_protocol",
    "trial_compute_s",
    "trial_threads",
]


@dataclass
class RunSummary:
    """What a call of :func:`execute_plan` did."""

    runs: list[str] = field(default_factory=list)
    trials_run: int = 0
    trials_skipped: int = 0
    raised_budgets: int = 0
    out: Path | None = None
    compute_s: list[float] = field(default_factory=list)  # per trial run, in finishing order


def trial_compute_s(outcomes: Sequence[TrialOutcome]) -> float:
    """A trial's compute: the summed ``compute_s`` of its rounds (at its largest budget).

    Examples
    --------
    >>> trial_compute_s([])
    0.0
    """
    if not outcomes:
        return 0.0
    largest = max(outcomes, key=lambda o: o.budget)
    return float(sum(r.compute_s or 0.0 for r in largest.rounds))


def execute_plans(jobs: Sequence[PlanJob], executor: Executor, *, progress: bool = True,
                  description: str = "robot") -> list[RunSummary]:
    """Run every planned trial of every job not yet on disk; commit each as it finishes.

    The one execution path of robot runs: :func:`execute_plan` (one plan,
    in-process) and the sweeps (:mod:`robot.execution.sweep`, several plans, in-process
    or on Ray) both come here. For each job it opens the run records under
    ``job.out``, skips the trials finished in all their runs, hands the others
    to ``executor`` and writes each result atomically as it arrives
    (:meth:`robot.runs.trial.RunRecords.commit`). A trial is committed only here,
    once, so a retried or resumed trial is never written twice, and a kill
    loses at most the trials in flight.

    Parameters
    ----------
    jobs
        The plans, their settings and output folders.
    executor
        Runs the tasks (:class:`InProcessExecutor` or a Ray executor).
    progress
        Show a progress bar (trials done / left, ETA, jobs done).
    description
        The progress bar's title.

    Returns
    -------
    list of RunSummary
        One per job, in order; ``compute_s`` holds each trial run's compute.

    Notes
    -----
    If the arm aborts a touch (:class:`~robot.core.errors.TouchAbortedError`), the
    trial is marked aborted (:func:`robot.arm.interface.mark_aborted`), its records are
    not written and the error is raised: the run stops there. Any other error
    of a trial stops the run too, after the trials already finished are
    committed.
    """
    summaries = []
    records: list[dict[str, RunRecords]] = []
    tasks: list[TrialTask] = []
    left: list[int] = []
    for index, job in enumerate(jobs):
        out = Path(job.out)
        summary = RunSummary(out=out, runs=list(job.plan.runs),
                             raised_budgets=job.plan.raised_budgets)
        mine = {label: RunRecords(out, label, {**job.provenance, **run.provenance()})
                for label, run in job.plan.runs.items()}
        finished = {label: r.finished for label, r in mine.items()}
        work = []
        for planned in job.plan.trials:
            if all(planned.layout.trial in finished[label] for label in planned.labels):
                summary.trials_skipped += 1
            else:
                work.append(planned)
        # a trial on disk for some of its runs only (killed between two commits) is run again
        for planned in work:
            for label in planned.labels:
                mine[label].keep_only(mine[label].finished - {planned.layout.trial})
        tasks.extend(TrialTask(index, planned) for planned in work)
        summaries.append(summary)
        records.append(mine)
        left.append(len(work))
    bar = tqdm(total=len(tasks), desc=description, unit="trial", disable=not progress,
               dynamic_ncols=True)
    done_jobs = sum(1 for n in left if n == 0)
    results = executor(jobs, tasks)
    try:
        for task, result in results:
            planned = task.planned
            if isinstance(result, BaseException):
                if isinstance(result, TouchAbortedError):
                    out = Path(jobs[task.job].out)
                    for label in planned.labels:
                        mark_aborted(out, label, planned.layout.trial, str(result),
                                     planned.layout.design_trial)
                    raise TouchAbortedError(
                        f"trial {planned.layout.trial} of {', '.join(planned.labels)} aborted "
                        f"and marked so; the run stopped: {result}", result.platform) from None
                raise result
            for label, outcome in zip(planned.labels, result, strict=True):
                outcome.budget_raised = planned.budget_raised
                records[task.job][label].commit(outcome)
            summary = summaries[task.job]
            summary.trials_run += 1
            summary.compute_s.append(trial_compute_s(result))
            left[task.job] -= 1
            done_jobs += left[task.job] == 0
            bar.update(1)
            postfix = f"{planned.strategy} trial {planned.layout.trial}"
            if len(jobs) > 1:
                postfix = f"cells {done_jobs}/{len(jobs)} done; {jobs[task.job].name}: " + postfix
            bar.set_postfix_str(postfix)
    finally:
        close = getattr(results, "close", None)
        if close is not None:  # a generator: let it cancel what is still in flight, now
            close()
        bar.close()
    return summaries


def execute_plan(plan: RunPlan, settings: LearnerSettings, sensor: Sensor, out: str | Path,
                 provenance: dict[str, Any] | None = None, *, arm: Arm | None = None,
                 progress: bool = True, description: str = "robot",
                 executor: Executor | None = None) -> RunSummary:
    """Run every planned trial not yet on disk under ``out``; write records after each trial.

    Parameters
    ----------
    plan
        From :func:`robot.runs.plan.plan_protocol` or :func:`robot.runs.plan.plan_matched`.
    settings
        The learner's settings (the protocol's ``model:`` block).
    sensor
        The tactile data source.
    out
        Data folder; records go to its robot derivative (:func:`protocols.robot_path`).
    provenance
        Merged into every sidecar (protocol, configuration, settings).
    arm
        Moves and presses (default: none).
    progress
        Show a progress bar.
    description
        The progress bar's title.
    executor
        Runs the trials (default: :class:`InProcessExecutor` with ``sensor``
        and ``arm``, one after another in this process).

    Returns
    -------
    RunSummary

    Notes
    -----
    This is :func:`execute_plans` with one job: see there for resuming,
    committing and what an aborted touch does.
    """
    job = PlanJob(plan, settings, Path(out), dict(provenance or {}), description)
    return execute_plans([job], executor or InProcessExecutor(sensor, arm), progress=progress,
                         description=description)[0]


def resolve_settings(spec: RobotRunProtocol, base: Path) -> LearnerSettings:
    """The protocol's model settings with a relative ``weights`` path made absolute.

    Relative paths are resolved against ``base``, the protocol file's folder; the
    name of a packaged trunk (``tactile-v1``, :mod:`robot.model.trunks`) is kept as it is.

    Examples
    --------
    >>> from robot.runs.run_protocol import RobotRunProtocol
    >>> spec = RobotRunProtocol(kind="robot-run", name="x", layouts={"random": {"trials": 1}},
    ...                         model={"name": "inception-pt", "weights": "w.pth",
    ...                                "input_size": [96, 128]})
    >>> resolve_settings(spec, Path("/data")).weights
    '/data/w.pth'
    """
    settings = spec.model
    from robot.model.trunks import is_packaged_trunk

    if (settings.weights and not Path(settings.weights).is_absolute()
            and not is_packaged_trunk(settings.weights)):
        settings = settings.model_copy(update={"weights": str(base / settings.weights)})
    return settings


def protocol_provenance(path: str | Path, spec: RobotRunProtocol,
                        overrides: Sequence[str] | None = None,
                        matched_to: str | Path | None = None) -> dict[str, Any]:
    """The sidecar keys of a protocol's runs: file, name (= configuration), overrides, settings.

    Examples
    --------
    >>> from robot.runs.run_protocol import RobotRunProtocol
    >>> spec = RobotRunProtocol(kind="robot-run", name="x", layouts={"random": {"trials": 1}})
    >>> protocol_provenance("x.yaml", spec, ["seed=1"])["configuration"]
    'x'
    """
    return {"protocol": str(path), "protocol_name": spec.name,
            "configuration": spec.name, "overrides": list(overrides or []),
            "model": spec.model.model_dump(mode="json"),
            "sensor": spec.sensor.model_dump(mode="json"),
            "arm": spec.arm.model_dump(mode="json"),
            "matched_to": str(matched_to) if matched_to else None}


def protocol_path(name: str | Path) -> Path:
    """A protocol file's path: as given, or the shipped protocol of that name."""
    path = Path(name)
    if path.suffix in (".yaml", ".yml") or path.exists():
        return path
    from protocols import packaged_protocol

    return packaged_protocol(str(name))


def run_protocol(protocol: str | Path, out: str | Path, *, matched_to: str | Path | None = None,
                 overrides: list[str] | None = None, progress: bool = True,
                 workers: int = 1) -> RunSummary:
    """Load a robot-run protocol and run it (or its matched version) into ``out``.

    Parameters
    ----------
    protocol
        Path of a ``robot-run`` YAML file, or the name of a shipped one.
    out
        Data folder; records go to its robot derivative (:func:`protocols.robot_path`).
    matched_to
        A data folder with participant trial records: run every participant
        trial with the same layout and its touch budget instead of the
        protocol's layouts.
    overrides
        ``key=value`` settings applied to the file before validation (e.g.
        ``model.dropout=0.15``), recorded in the provenance.
    progress
        Show a progress bar.
    workers
        Trials run side by side in this many local processes
        (:class:`robot.execution.pool.LocalPoolExecutor`; the records are the
        same as with 1). A protocol that moves an arm always runs one trial at
        a time.
    """
    path = protocol_path(protocol)
    spec = load_robot_protocol(path, overrides)
    base = path.resolve().parent
    settings = resolve_settings(spec, base)
    sensor = make_protocol_sensor(spec, base)
    try:
        if matched_to is not None:
            plan = plan_matched(spec, matched_to)
        else:
            plan = plan_protocol(spec, base, fabrics=sensor.fabrics)
        provenance = protocol_provenance(path, spec, overrides, matched_to)
        arm = make_protocol_arm(spec, base)
        executor: Executor | None = None
        if workers > 1 and spec.arm.kind == "none":
            from robot.execution.pool import LocalPoolExecutor

            executor = LocalPoolExecutor([(spec, base)], workers=workers)
        try:
            return execute_plan(plan, settings, sensor, out, provenance, arm=arm,
                                progress=progress, description=spec.name, executor=executor)
        finally:
            arm.close()
    finally:
        sensor.close()
