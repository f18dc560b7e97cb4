"""The robot's trial loop, and the resumable writing of its records.

One trial (ARCHITECTURE.md, "Robot method"): touch objects 0-4 once each, train
the learner, predict (round 0); then, round by round, let the strategy pick a
comparison, touch it, train 10 more epochs and predict again, until the budget
is spent. The trial's response is the last prediction. The steps themselves are
:class:`robot.runs.loop.TrialLoop`'s (which the Gymnasium environment drives too);
:func:`run_trial` lets a strategy choose each one, and :func:`trial_outcome` turns
a loop into records.

A trial's trajectory up to round ``r`` does not depend on the budget (the
same seed draws the same poses, weights, batches and masks in the same order),
so :func:`run_trial` runs once to the largest of several budgets and cuts the
records for each smaller one: a budget-7 run is exactly the first two rounds
of the budget-9 run with the same seed (tested).

:class:`RunRecords` keeps a run's three tables on disk. After every finished
trial it rewrites rounds, touches and then trials, each atomically; the trials
table is the commit record. On a rerun, trials already in every run's trials
table are skipped, and rows of any trial that is not are dropped, so a killed
run loses at most the trial in progress.
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from protocols import (
    ROUNDS,
    TOUCHES,
    TRIALS,
    RecordError,
    RoundRecord,
    TouchRecord,
    TrialRecord,
    read_sidecar,
    read_table,
    records_from_frame,
    robot_path,
    write_table,
)
from protocols.dataset import ensure_dataset, ensure_robot_derivative
from protocols.paths import robot_derivative
from protocols.tsv import sidecar_path
from robot.arm.interface import Arm
from robot.core.budget import INITIAL_TOUCHES, check_budgets
from robot.core.seeds import TrialSeeds
from robot.model.learner import LearnerSettings
from robot.runs.loop import Layout, TrialLoop, round_record
from robot.sensors.interface import PoseLimits, Sensor
from robot.strategies import Strategy

__all__ = ["Layout", "RunRecords", "TrialOutcome", "run_trial", "trajectory_id",
           "trial_outcome"]


@dataclass
class TrialOutcome:
    """The records of one trial at one budget."""

    budget: int
    trial: TrialRecord
    touches: list[TouchRecord] = field(default_factory=list)
    rounds: list[RoundRecord] = field(default_factory=list)
    trajectory: str = ""
    budget_raised: bool = False


def trajectory_id(layout: Layout, strategy: str, seeds: TrialSeeds) -> str:
    """A short hash naming one trajectory: two trials with the same id replay each other.

    The analysis counts independent evidence by it (two runs that replay one
    trajectory are one sample). Budgets are left out: a smaller budget is a
    prefix of the same trajectory.

    Examples
    --------
    >>> from robot.core.seeds import trial_seeds
    >>> lay = Layout(1, "A", ("A", "B", "C", "D"), 1)
    >>> trajectory_id(lay, "variance", trial_seeds(0, 0, None, 1)) == trajectory_id(
    ...     lay, "variance", trial_seeds(0, 0, "01", 1))
    False
    """
    from robot.core.cache import touch_key

    return touch_key(reference=layout.reference, comparisons=list(layout.comparisons),
                     strategy=strategy, seeds=[seeds.pose, seeds.learner, seeds.strategy,
                                               seeds.sensor])[:16]


def trial_outcome(loop: TrialLoop, *, agent: str, budget: int, strategy: str,
                  strategy_label: str, matched_to: str | None = None) -> TrialOutcome:
    """The records of a trial in progress (or done), cut at ``budget`` touches.

    Parameters
    ----------
    loop : TrialLoop
        The trial, started and stepped to at least ``budget`` touches.
    agent : str
        Run agent label (also the session label of the records).
    budget : int
        Touches kept, 5 .. ``loop.n_touches``; the response is that round's prediction.
    strategy : str
        The records' ``strategy`` column (the strategy's name).
    strategy_label : str
        What names the trajectory (:func:`trajectory_id`: the strategy's label).
    matched_to : str, optional
        Participant a matched run copies.

    Returns
    -------
    TrialOutcome
    """
    if not INITIAL_TOUCHES <= budget <= loop.n_touches:
        raise ValueError(f"budget {budget}: the trial has {loop.n_touches} touches "
                         f"(at least {INITIAL_TOUCHES})")
    layout = loop.layout
    round_records = [round_record(agent, layout, r, loop.rounds[r])
                     for r in range(budget - INITIAL_TOUCHES + 1)]
    final = round_records[-1]
    touch_records = [TouchRecord(agent=agent, session=agent, trial=layout.trial,
                                 onset=t.onset, duration=t.duration, object=t.platform,
                                 source="robot", force_n=t.force_n, peak_force_n=t.peak_force_n,
                                 force_threshold_n=t.force_threshold_n, depth_mm=t.depth_mm)
                     for t in loop.touches[:budget]]
    last = loop.touches[budget - 1]
    trial = TrialRecord(
        agent=agent, agent_kind="robot", strategy=strategy, matched_to=matched_to,
        session=agent, trial=layout.trial, design_trial=layout.design_trial,
        reference=layout.reference, comparison_1=layout.comparisons[0],
        comparison_2=layout.comparisons[1], comparison_3=layout.comparisons[2],
        comparison_4=layout.comparisons[3], match_position=layout.match_position,
        response=final.prediction, correct=final.correct, n_touches=budget,
        response_time=last.onset + last.duration,
    )
    return TrialOutcome(budget, trial, touch_records, round_records,
                        trajectory_id(layout, strategy_label, loop.seeds))


def run_trial(
    layout: Layout,
    *,
    strategy: Strategy,
    budgets: Sequence[int],
    settings: LearnerSettings,
    sensor: Sensor,
    seeds: TrialSeeds,
    agents: Sequence[str],
    matched_to: str | None = None,
    arm: Arm | None = None,
    pose_limits: PoseLimits | None = None,
) -> list[TrialOutcome]:
    """Run one trial to ``max(budgets)`` and return its records for each budget.

    Parameters
    ----------
    layout
        The trial's fabrics.
    strategy
        The acquisition strategy. YOTO never touches after the initial five,
        so its only budget is 5 (:func:`robot.core.budget.strategy_budgets`).
    budgets
        Total touches, the initial five included (each >= 5).
    settings
        The learner's settings.
    sensor
        The tactile data source.
    seeds
        The trial's seeds (:func:`robot.core.seeds.trial_seeds`): poses, learner,
        strategy, sensor noise.
    agents
        Run agent label for each budget (also the session label of its records).
    matched_to
        Participant a matched run copies (``matched_to`` column).
    arm
        Moves and presses (default :class:`~robot.arm.interface.NoArm`).
    pose_limits
        Ranges of the touch poses.

    Returns
    -------
    list of TrialOutcome
        In the order of ``budgets``. Each round record's ``compute_s`` is that
        round's decision latency: the strategy's choice, the model update and
        the prediction (round 0: the initial update and prediction).
    """
    if len(agents) != len(budgets):
        raise ValueError("one agent label per budget")
    check_budgets(budgets)
    strategy.reset(seed=seeds.strategy)
    loop = TrialLoop(layout, settings=settings, sensor=sensor, seeds=seeds, arm=arm,
                     pose_limits=pose_limits)
    probs = loop.start()
    for _ in range(INITIAL_TOUCHES, max(budgets)):
        started = time.perf_counter()
        choice = strategy.select(probs)
        probs = loop.step(choice, decision_s=time.perf_counter() - started)
    return [trial_outcome(loop, agent=agent, budget=budget, strategy=strategy.name,
                          strategy_label=strategy.label, matched_to=matched_to)
            for agent, budget in zip(agents, budgets, strict=True)]


class RunRecords:
    """The trials, touches and rounds tables of one robot run, kept on disk.

    Parameters
    ----------
    root
        Data folder; files go to its robot derivative,
        ``root/derivatives/tart-robot/sub-<run>/beh/sub-<run>_task-fabric4afc_<suffix>.tsv``
        (a run begun by an earlier version in ``root/robot/<run>/`` continues there:
        :func:`protocols.robot_path`), which the first commit makes a BIDS dataset.
    run
        The run label (letters and digits), also the agent and session label.
    provenance
        Merged into every sidecar (seed, protocol, settings).

    Besides the provenance, the sidecars hold two keys per finished trial:
    ``trajectories`` (trial → :func:`trajectory_id`, so the analysis can count
    independent trajectories) and ``raised_budgets`` (the matched trials whose
    participant used fewer than five touches).
    """

    def __init__(self, root: str | Path, run: str, provenance: dict[str, Any] | None = None):
        self.root = Path(root)
        self.run = run
        self.provenance = provenance or {}
        self.paths = {name: robot_path(self.root, run, schema.suffix)
                      for name, schema in (("trials", TRIALS), ("touches", TOUCHES),
                                           ("rounds", ROUNDS))}
        self.trials: list[TrialRecord] = []
        self.touches: list[TouchRecord] = []
        self.rounds: list[RoundRecord] = []
        self.trajectories: dict[int, str] = {}
        self.raised: set[int] = set()
        self._dataset_made = False
        if self.paths["trials"].exists():
            self.trials = records_from_frame(read_table(self.paths["trials"], TRIALS), TRIALS)
            sidecar = read_sidecar(self.paths["trials"]).get("Provenance", {})
            try:
                self.trajectories = {int(k): str(v)
                                     for k, v in sidecar.get("trajectories", {}).items()}
                self.raised = {int(t) for t in sidecar.get("raised_budgets", [])}
            except (AttributeError, TypeError, ValueError):
                raise RecordError([f"{sidecar_path(self.paths['trials'])}: Provenance "
                                   "'trajectories' / 'raised_budgets' are not what this tool "
                                   "writes; the run's records are left as they are"]) from None
            for name, schema in (("touches", TOUCHES), ("rounds", ROUNDS)):
                if self.paths[name].exists():
                    rows = records_from_frame(read_table(self.paths[name], schema), schema)
                    setattr(self, name, rows)

    @property
    def finished(self) -> set[int]:
        """Trial numbers whose trial record is on disk."""
        return {t.trial for t in self.trials}

    def keep_only(self, trials: set[int]) -> None:
        """Forget the rows of every trial not in ``trials`` (an interrupted trial)."""
        self.trials = [t for t in self.trials if t.trial in trials]
        self.touches = [t for t in self.touches if t.trial in trials]
        self.rounds = [r for r in self.rounds if r.trial in trials]
        self.trajectories = {t: v for t, v in self.trajectories.items() if t in trials}
        self.raised &= trials

    def commit(self, outcome: TrialOutcome) -> None:
        """Add one finished trial and rewrite the tables (rounds, touches, then trials)."""
        trial = outcome.trial.trial
        self.keep_only(self.finished - {trial})
        self.trials.append(outcome.trial)
        self.touches.extend(outcome.touches)
        self.rounds.extend(outcome.rounds)
        self.trajectories[trial] = outcome.trajectory
        if outcome.budget_raised:
            self.raised.add(trial)
        order = sorted(range(len(self.trials)), key=lambda i: self.trials[i].trial)
        self.trials = [self.trials[i] for i in order]
        self.touches.sort(key=lambda t: (t.trial, t.onset))
        self.rounds.sort(key=lambda r: (r.trial, r.round))
        provenance = {**self.provenance,
                      "trajectories": {str(t): self.trajectories[t]
                                       for t in sorted(self.trajectories)},
                      "raised_budgets": sorted(self.raised)}
        if not self._dataset_made:
            if self.paths["trials"].is_relative_to(robot_derivative(self.root)):
                ensure_robot_derivative(self.root)
            else:  # the layout of earlier versions, which the raw dataset's .bidsignore lists
                ensure_dataset(self.root)
            self._dataset_made = True
        write_table(self.paths["rounds"], self.rounds, ROUNDS, provenance)
        write_table(self.paths["touches"], self.touches, TOUCHES, provenance)
        write_table(self.paths["trials"], self.trials, TRIALS, provenance)
