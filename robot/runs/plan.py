"""The run plan: a ``robot-run`` protocol (and, matched, a participant data folder) → trials.

Everything a robot experiment will do is decided here, before anything runs:
which layouts, which strategy touches each, which runs (records folders) each
trajectory feeds at which budget, the trial's seeds, the participant it copies,
and whether its budget was raised. :func:`robot.execution.driver.execute_plan` runs a plan;
the hardware dry run (:func:`robot.cli.hardware.dry_run`) checks the poses of
the same plan; ``tart demo`` plans and executes the same way.

A *run* is one robot agent, ``sub-<label>`` of ``OUT/derivatives/tart-robot/``: one
strategy at one
budget (or, matched, at the budgets of one participant's trials), one
repetition. Its label is :func:`run_label`.

A *planned trial* is one trajectory. Runs of one strategy that differ only in
the budget share it: the trial is run once to the largest budget and each
smaller budget's records are its prefix (:func:`robot.runs.trial.run_trial`).

Seeds (:func:`robot.core.seeds.trial_seeds`): the key is (protocol seed,
repetition, participant or none, design trial). Strategies and budgets of
one agent share a trajectory's seeds (paired); two participants' matched runs
and two repetitions are independent draws.

Examples
--------
>>> from robot.runs.run_protocol import RobotRunProtocol
>>> spec = RobotRunProtocol(kind="robot-run", name="x", strategies=["variance", "yoto"],
...                         budgets=[7, 9], layouts={"random": {"trials": 2}})
>>> plan = plan_protocol(spec, fabrics=["A", "B", "C", "D"])
>>> [(str(t.strategy), t.runs) for t in plan.trials if t.layout.trial == 1]
[('variance', (('variance07s0', 7), ('variance09s0', 9))), ('yoto', (('yoto05s0', 5),))]

A strategy with parameters other than its defaults gets a suffix in its run labels
(:attr:`robot.strategies.StrategySpec.label`), so two settings never share a folder:

>>> spec = RobotRunProtocol(kind="robot-run", name="x", budgets=[7],
...                         layouts={"random": {"trials": 1}},
...                         strategies=["toptwo", {"name": "toptwo", "beta": 0.6}])
>>> sorted(plan_protocol(spec, fabrics=["A", "B", "C", "D"]).runs)
['toptwo07s0', 'toptwop44e96207s0']
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from protocols import DESIGN, TRIALS, TartError, find_records, read_table
from robot.core.budget import matched_budget, strategy_budgets
from robot.core.seeds import TrialSeeds, trial_seeds
from robot.runs.run_protocol import RobotRunProtocol
from robot.runs.trial import Layout
from robot.sensors.interface import PoseLimits, TouchPose, sample_pose
from robot.strategies import StrategySpec, make_strategy

__all__ = ["PARTICIPANT_KINDS", "PlannedRun", "PlannedTrial", "RunPlan", "design_layouts",
           "initial_poses", "plan_matched", "plan_protocol", "random_layouts", "run_label"]

PARTICIPANT_KINDS = ("human", "simulated")
"""Agent kinds a matched run can copy: participants, real or simulated."""


def run_label(strategy: str, *, budget: int | None = None, participant: str | None = None,
              seed: int = 0, repetition: int | None = None, prefix: str = "") -> str:
    """``<prefix><strategy><budget:02d>s<seed>`` or ``<prefix><strategy>m<participant>s<seed>``.

    ``strategy`` is the strategy's label (its name, with a suffix when its parameters
    are not the defaults). ``r<repetition>`` is appended when the protocol repeats its
    runs (``seeds > 1``).

    Examples
    --------
    >>> run_label("variance", budget=9), run_label("entropy", participant="07", seed=2)
    ('variance09s0', 'entropym07s2')
    >>> run_label("random", budget=9, repetition=1)
    'random09s0r1'
    """
    core = f"{strategy}m{participant}" if participant is not None else f"{strategy}{budget:02d}"
    label = f"{prefix}{core}s{seed}"
    return label if repetition is None else f"{label}r{repetition}"


@dataclass(frozen=True)
class PlannedRun:
    """One run (one records folder) and what its sidecar says about it."""

    label: str
    strategy: str  # the name, as the records' strategy column has it
    seed: int
    repetition: int
    budget: int | None = None  # fixed-budget runs; matched runs vary per trial
    matched_to: str | None = None
    strategy_params: dict[str, Any] = field(default_factory=dict)  # those not at the default

    def provenance(self) -> dict[str, Any]:
        """The run's keys for its records' JSON sidecars."""
        info: dict[str, Any] = {"strategy": self.strategy, "seed": self.seed,
                                "repetition": self.repetition}
        if self.strategy_params:
            info["strategy_params"] = dict(self.strategy_params)
        if self.budget is not None:
            info["budget"] = self.budget
        if self.matched_to is not None:
            info["matched_to"] = self.matched_to
        return info


@dataclass(frozen=True)
class PlannedTrial:
    """One trajectory: a layout touched by one strategy, feeding one or more runs."""

    layout: Layout
    strategy: StrategySpec  # its name and parameters (make_strategy builds it)
    runs: tuple[tuple[str, int], ...]  # (run label, budget), smallest budget first
    seeds: TrialSeeds
    repetition: int = 0
    matched_to: str | None = None
    budget_raised: bool = False  # matched: the participant used fewer than 5 touches

    @property
    def labels(self) -> list[str]:
        return [label for label, _ in self.runs]

    @property
    def budgets(self) -> list[int]:
        return [budget for _, budget in self.runs]


@dataclass
class RunPlan:
    """Every planned trial of an experiment and every run they feed."""

    trials: list[PlannedTrial] = field(default_factory=list)
    runs: dict[str, PlannedRun] = field(default_factory=dict)

    @property
    def raised_budgets(self) -> int:
        """Participant trials whose budget was raised to 5 (each counted once)."""
        return len({(t.matched_to, t.layout.trial) for t in self.trials if t.budget_raised})

    def add(self, run: PlannedRun) -> None:
        if run.label in self.runs and self.runs[run.label] != run:
            raise TartError(f"two runs would share the label {run.label!r}")
        self.runs[run.label] = run


def initial_poses(seeds: TrialSeeds, limits: PoseLimits | None = None) -> list[TouchPose]:
    """The poses of a trial's initial touches of objects 0-4, as the trial loop draws them.

    Examples
    --------
    >>> from robot.core.seeds import trial_seeds
    >>> [p.platform for p in initial_poses(trial_seeds(0, 0, None, 1))]
    [0, 1, 2, 3, 4]
    """
    rng = seeds.pose_rng()
    return [sample_pose(rng, limits, platform=platform) for platform in range(5)]


# ----------------------------------------------------------------------------- layouts

def design_layouts(path: str | Path, participant: str | None = None) -> list[Layout]:
    """Layouts of a design.tsv: one participant's rows (the first participant by default)."""
    frame = read_table(path, DESIGN)
    if frame.empty:
        raise TartError(f"{path}: the design has no trials")
    chosen = participant if participant is not None else str(frame["participant"].iloc[0])
    rows = frame[frame["participant"].astype(str) == chosen]
    if rows.empty:
        raise TartError(f"{path}: no rows for participant {chosen!r}")
    return [Layout(int(r.trial), str(r.reference),
                   (str(r.comparison_1), str(r.comparison_2), str(r.comparison_3),
                    str(r.comparison_4)), int(r.match_position), int(r.design_trial))
            for r in rows.itertuples(index=False)]


def random_layouts(fabrics: Iterable[str], trials: int, seed: int) -> list[Layout]:
    """``trials`` random layouts: 4 distinct comparisons, the match at a uniform position."""
    fabrics = list(fabrics)
    if len(fabrics) < 4:
        raise TartError(f"random layouts need at least 4 fabrics, got {len(fabrics)} (list them "
                        "in layouts.random.fabrics; a live sensor does not know its fabrics)")
    rng = np.random.default_rng(np.random.SeedSequence([int(seed), 0x1A7]))
    out = []
    for t in range(1, trials + 1):
        comparisons = tuple(str(f) for f in rng.choice(fabrics, 4, replace=False))
        match = int(rng.integers(1, 5))
        out.append(Layout(t, comparisons[match - 1], comparisons, match, t))  # type: ignore[arg-type]
    return out


def protocol_layouts(protocol: RobotRunProtocol, base: Path | None = None,
                     fabrics: Sequence[str] | None = None) -> list[Layout]:
    """The layouts a protocol names (a design file is relative to ``base``, the YAML's folder).

    ``fabrics`` (the sensor's) are drawn from when the protocol lists none.
    """
    source = protocol.layouts
    if source.design is not None:
        path = Path(source.design)
        if not path.is_absolute() and base is not None:
            path = base / path
        return design_layouts(path, source.participant)
    if source.random is None:  # pragma: no cover - the protocol model guarantees one source
        raise TartError("the protocol names no layouts")
    chosen = source.random.fabrics or list(fabrics or ())
    return random_layouts(chosen, source.random.trials, protocol.seed)


# ----------------------------------------------------------------------------- plans

def _key(layout: Layout) -> int:
    return layout.design_trial if layout.design_trial is not None else layout.trial


def plan_protocol(protocol: RobotRunProtocol, base: Path | None = None,
                  fabrics: Sequence[str] | None = None,
                  layouts: list[Layout] | None = None) -> RunPlan:
    """The robot's own runs: every strategy at every budget on the protocol's layouts.

    Parameters
    ----------
    protocol
        A ``robot-run`` protocol.
    base
        The protocol file's folder (a design path is relative to it).
    fabrics
        The sensor's fabrics, for random layouts that list none.
    layouts
        Use these instead of the protocol's.

    Returns
    -------
    RunPlan
    """
    layouts = layouts if layouts is not None else protocol_layouts(protocol, base, fabrics)
    plan = RunPlan()
    repeated = protocol.seeds > 1
    for repetition in range(protocol.seeds):
        for strategy in protocol.strategies:
            budgets = strategy_budgets(make_strategy(strategy).touches, protocol.budgets)
            runs = []
            for budget in budgets:
                label = run_label(strategy.label, budget=budget, seed=protocol.seed,
                                  repetition=repetition if repeated else None,
                                  prefix=protocol.label or "")
                plan.add(PlannedRun(label, strategy.name, protocol.seed, repetition,
                                    budget=budget, strategy_params=strategy.params))
                runs.append((label, budget))
            for layout in layouts:
                seeds = trial_seeds(protocol.seed, repetition, None, _key(layout))
                plan.trials.append(PlannedTrial(layout, strategy, tuple(runs), seeds, repetition))
    return plan


def participant_trials(data_dir: str | Path) -> pd.DataFrame:
    """Every participant trial (human or simulated) under ``data_dir``, one frame."""
    paths = find_records(data_dir)["trials"]
    frames = [read_table(p, TRIALS) for p in paths]
    frames = [f[f["agent_kind"].isin(PARTICIPANT_KINDS)] for f in frames]
    frames = [f for f in frames if not f.empty]
    if not frames:
        raise TartError(f"{data_dir}: no participant trial records (*_beh.tsv of humans or "
                        "simulated participants) found")
    return pd.concat(frames, ignore_index=True)


def plan_matched(protocol: RobotRunProtocol, data_dir: str | Path) -> RunPlan:
    """Runs that repeat every participant trial under ``data_dir`` with its touch budget.

    Each participant gets, per strategy and repetition, one run whose trials
    have the participant's layouts and the participant's ``n_touches`` as
    budget (YOTO: 5; under 5: raised to 5 and recorded). The protocol's own
    layouts and budgets are not used.
    """
    frame = participant_trials(data_dir)
    plan = RunPlan()
    repeated = protocol.seeds > 1
    for participant, rows in frame.groupby("agent", sort=True):
        participant = str(participant)
        if not re.fullmatch(r"[0-9a-zA-Z]+", participant):
            raise TartError(f"{data_dir}: participant label {participant!r} is not a BIDS label")
        trials: list[tuple[Layout, int, bool]] = []
        seen: set[int] = set()
        for r in rows.sort_values("trial").itertuples(index=False):
            design_trial = None if pd.isna(r.design_trial) else int(r.design_trial)
            layout = Layout(int(r.trial), str(r.reference),
                            (str(r.comparison_1), str(r.comparison_2), str(r.comparison_3),
                             str(r.comparison_4)), int(r.match_position), design_trial)
            if layout.trial in seen:
                raise TartError(f"{data_dir}: participant {participant} has trial "
                                f"{layout.trial} twice (several sessions?)")
            seen.add(layout.trial)
            budget, raised = matched_budget(int(r.n_touches))
            trials.append((layout, budget, raised))
        for repetition in range(protocol.seeds):
            for strategy in protocol.strategies:
                touches = make_strategy(strategy).touches
                label = run_label(strategy.label, participant=participant, seed=protocol.seed,
                                  repetition=repetition if repeated else None,
                                  prefix=protocol.label or "")
                plan.add(PlannedRun(label, strategy.name, protocol.seed, repetition,
                                    matched_to=participant, strategy_params=strategy.params))
                for layout, budget, raised in trials:
                    seeds = trial_seeds(protocol.seed, repetition, participant, _key(layout))
                    (chosen,) = strategy_budgets(touches, [budget])
                    plan.trials.append(PlannedTrial(layout, strategy, ((label, chosen),), seeds,
                                                    repetition, participant, raised))
    return plan
