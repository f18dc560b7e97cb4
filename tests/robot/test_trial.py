"""The trial loop: determinism, budget prefixes, resumability and matched budgets.

A tiny in-memory sensor (gratings whose frequency depends on the fabric) keeps
these tests fast; the synthetic GelSight sensor is exercised by its own tests.
"""

from __future__ import annotations

import numpy as np
import pytest

from protocols import (
    ROUNDS,
    TOUCHES,
    TRIALS,
    human_path,
    read_sidecar,
    read_table,
    robot_path,
    write_table,
)
from robot.arm.interface import NoArm
from robot.core.seeds import trial_seeds
from robot.execution.driver import execute_plan
from robot.model.learner import LearnerSettings
from robot.runs.plan import plan_matched, plan_protocol, random_layouts
from robot.runs.run_protocol import RobotRunProtocol
from robot.runs.trial import Layout, run_trial
from robot.sensors.interface import Sensor, TactileReading, TouchPose
from robot.strategies import make_strategy

TINY = LearnerSettings(weights=None,  # the random trunk: these tests are of the mechanics
                       input_size=(48, 64), rotations=2, reference_copies=3, mc_samples=5,
                       epochs_initial=2, epochs_per_round=1)
FABRICS = ("A1", "B2", "C3", "D4", "E5")


class GratingSensor(Sensor):
    name = "grating"

    def __init__(self, fail_after: int | None = None):
        self.calls = 0
        self.fail_after = fail_after

    @property
    def fabrics(self):
        return FABRICS

    def touch(self, fabric: str, pose: TouchPose) -> TactileReading:
        self.calls += 1
        if self.fail_after is not None and self.calls > self.fail_after:
            raise KeyboardInterrupt  # a kill in the middle of a trial
        freq = 0.05 + 0.03 * FABRICS.index(fabric)
        rows, cols = np.mgrid[0:240, 0:320]
        angle = np.radians(pose.yaw_deg)
        wave = np.sin(freq * (np.cos(angle) * cols + np.sin(angle) * rows))
        noise = self.np_random.normal(0, 0.2, (240, 320))
        grey = np.clip(127 + 100 * (wave + noise), 0, 255).astype(np.uint8)
        return TactileReading(np.repeat(grey[:, :, None], 3, axis=2), 1.5,
                              {"fabric": fabric, "pose": pose.as_dict(), "source": self.name})


LAYOUT = Layout(1, "C3", ("A1", "C3", "D4", "E5"), 2, 1)


def run(strategy="variance", budgets=(7,), seed=4, agents=None):
    agents = agents or [f"r{b}" for b in budgets]
    return run_trial(LAYOUT, strategy=make_strategy(strategy), budgets=list(budgets),
                     settings=TINY, sensor=GratingSensor(), seeds=trial_seeds(seed, 0, None, 1),
                     agents=agents)


def without_timing(rounds):
    """Round records less their decision latency, which no two runs share."""
    return [r.__class__(**{**r.__dict__, "compute_s": None}) for r in rounds]


def test_a_trial_is_determined_by_its_seed():
    first, second = run(seed=4)[0], run(seed=4)[0]
    assert without_timing(first.rounds) == without_timing(second.rounds)
    assert first.touches == second.touches
    assert all(r.compute_s is not None and r.compute_s > 0 for r in first.rounds)
    assert first.trial == second.trial
    assert [r.round for r in first.rounds] == [0, 1, 2]
    assert [t.object for t in first.touches][:5] == [0, 1, 2, 3, 4]
    assert first.trial.n_touches == 7 and len(first.touches) == 7
    # onsets follow the simulated durations (1.5 s a touch)
    assert [t.onset for t in first.touches] == pytest.approx([1.5 * i for i in range(7)])


def test_a_smaller_budget_is_the_prefix_of_a_larger_one():
    small, large = run(budgets=(6, 8), agents=["a", "b"])
    alone = run(budgets=(6,), agents=["a"])[0]
    assert without_timing(small.rounds) == without_timing(alone.rounds)
    assert small.trial == alone.trial
    assert [r.p_1 for r in large.rounds[:2]] == [r.p_1 for r in small.rounds]


def test_yoto_is_planned_at_budget_five_and_refuses_to_touch_more():
    spec = RobotRunProtocol(kind="robot-run", name="y", layouts={"random": {"trials": 1}},
                            strategies=["yoto"], budgets=[9])
    (planned,) = plan_protocol(spec, fabrics=FABRICS).trials
    assert planned.runs == (("yoto05s0", 5),)
    outcome = run("yoto", budgets=(5,))[0]
    assert outcome.trial.n_touches == 5 and len(outcome.rounds) == 1
    with pytest.raises(Exception, match="YOTO never touches"):
        run("yoto", budgets=(9,))


def groups(tmp_path, trials=3):
    spec = RobotRunProtocol(kind="robot-run", name="t", layouts={"random": {"trials": trials}},
                            strategies=["random"], budgets=[6])
    return plan_protocol(spec, layouts=random_layouts(FABRICS, trials, 0))


def execute(plan, settings, sensor, out, progress=False):
    return execute_plan(plan, settings, sensor, out, progress=progress)


def test_a_killed_run_resumes_and_loses_only_the_trial_in_progress(tmp_path):
    # each trial has 6 touches; the sensor dies in the 2nd touch of trial 3
    with pytest.raises(KeyboardInterrupt):
        execute(groups(tmp_path), TINY, GratingSensor(fail_after=14), tmp_path, progress=False)
    path = robot_path(tmp_path, "random06s0", "beh")
    assert read_table(path, TRIALS)["trial"].tolist() == [1, 2]
    summary = execute(groups(tmp_path), TINY, GratingSensor(), tmp_path, progress=False)
    assert (summary.trials_run, summary.trials_skipped) == (1, 2)
    resumed = read_table(path, TRIALS)
    # same result as an uninterrupted run
    fresh = tmp_path / "fresh"
    execute(groups(fresh), TINY, GratingSensor(), fresh, progress=False)
    expected = read_table(robot_path(fresh, "random06s0", "beh"), TRIALS)
    assert resumed["response"].tolist() == expected["response"].tolist()
    assert resumed["trial"].tolist() == [1, 2, 3]
    again = execute(groups(tmp_path), TINY, GratingSensor(), tmp_path, progress=False)
    assert again.trials_run == 0


def human_trials(tmp_path, touches):
    rows = []
    for trial, n in enumerate(touches, start=1):
        rows.append(dict(agent="07", agent_kind="human", strategy=None, matched_to=None,
                         session="01", trial=trial, design_trial=10 + trial, reference="C3",
                         comparison_1="A1", comparison_2="C3", comparison_3="D4",
                         comparison_4="E5", match_position=2, response=2, correct=1,
                         n_touches=n, response_time=20.0))
    write_table(human_path(tmp_path, "07", "01", "beh"), rows, TRIALS)


def test_matched_budgets_copy_the_human_touches_and_raise_those_under_five(tmp_path):
    human_trials(tmp_path / "data", [3, 7, 5])
    spec = RobotRunProtocol(kind="robot-run", name="m", layouts={"random": {"trials": 1}},
                            strategies=["entropy", "yoto"])
    found = plan_matched(spec, tmp_path / "data")
    assert found.raised_budgets == 1
    summary = execute(found, TINY, GratingSensor(), tmp_path / "out", progress=False)
    assert sorted(summary.runs) == ["entropym07s0", "yotom07s0"]
    assert summary.raised_budgets == 1
    path = robot_path(tmp_path / "out", "entropym07s0", "beh")
    table = read_table(path, TRIALS)
    assert table["n_touches"].tolist() == [5, 7, 5]
    assert table["design_trial"].tolist() == [11, 12, 13]
    assert set(table["matched_to"]) == {"07"}
    # the raise is on disk, not only printed: trial 1 (3 touches) in the sidecar
    assert read_sidecar(path)["Provenance"]["raised_budgets"] == [1]
    yoto = read_table(robot_path(tmp_path / "out", "yotom07s0", "beh"), TRIALS)
    assert yoto["n_touches"].tolist() == [5, 5, 5]


def test_seeds_pair_strategies_on_the_design_trial_and_separate_agents():
    # the same design trial met at another position: same seeds (paired)
    assert trial_seeds(0, 0, "07", 17) == trial_seeds(0, 0, "07", 17)
    distinct = {trial_seeds(0, 0, "07", 17), trial_seeds(1, 0, "07", 17),
                trial_seeds(0, 1, "07", 17), trial_seeds(0, 0, "08", 17),
                trial_seeds(0, 0, None, 17), trial_seeds(0, 0, "07", 18)}
    assert len(distinct) == 6


def two_participants(tmp_path):
    for participant in ("07", "08"):
        rows = [dict(agent=participant, agent_kind="human", strategy=None, matched_to=None,
                     session="01", trial=t, design_trial=t, reference="C3",
                     comparison_1="A1", comparison_2="C3", comparison_3="D4",
                     comparison_4="E5", match_position=2, response=2, correct=1,
                     n_touches=7, response_time=20.0) for t in (1, 2)]
        write_table(human_path(tmp_path, participant, "01", "beh"), rows, TRIALS)


def rounds_of(out, label):
    path = robot_path(out, label, "rounds")
    return read_table(path, ROUNDS).drop(columns=["agent", "compute_s"])


class RecordingArm(NoArm):
    """The no-arm, noting every pose the trial loop sends it."""

    def __init__(self):
        self.poses = []

    def touch(self, platform, pose, capture):
        self.poses.append(pose)
        return super().touch(platform, pose, capture)


def test_matched_runs_of_two_participants_are_independent_and_reproducible(tmp_path):
    two_participants(tmp_path / "data")
    spec = RobotRunProtocol(kind="robot-run", name="m", layouts={"random": {"trials": 1}},
                            strategies=["variance"])
    plan = plan_matched(spec, tmp_path / "data")
    arm = RecordingArm()
    execute_plan(plan, TINY, GratingSensor(), tmp_path / "a", arm=arm, progress=False)
    execute(plan_matched(spec, tmp_path / "data"), TINY, GratingSensor(), tmp_path / "b")
    # same layouts, same budgets, different participants: different draws
    first, second = rounds_of(tmp_path / "a", "variancem07s0"), rounds_of(tmp_path / "a",
                                                                          "variancem08s0")
    assert not np.allclose(first[["p_1", "p_2", "p_3", "p_4"]],
                           second[["p_1", "p_2", "p_3", "p_4"]])
    poses_07, poses_08 = arm.poses[:14], arm.poses[14:]  # 2 trials x 7 touches each
    assert all(a.yaw_deg != b.yaw_deg for a, b in zip(poses_07, poses_08, strict=True))
    # rerun with the same seed: the same records
    again = rounds_of(tmp_path / "b", "variancem07s0")
    assert first.equals(again)
    # the sidecars name two distinct trajectories per trial
    def ids(label):
        path = robot_path(tmp_path / "a", label, "beh")
        return read_sidecar(path)["Provenance"]["trajectories"]
    assert set(ids("variancem07s0").values()).isdisjoint(ids("variancem08s0").values())


def test_seeds_repeat_a_matched_run_independently(tmp_path):
    two_participants(tmp_path / "data")
    spec = RobotRunProtocol(kind="robot-run", name="m", layouts={"random": {"trials": 1}},
                            strategies=["yoto"], seeds=2)
    plan = plan_matched(spec, tmp_path / "data")
    assert sorted(plan.runs) == ["yotom07s0r0", "yotom07s0r1", "yotom08s0r0", "yotom08s0r1"]
    assert len({t.seeds for t in plan.trials}) == 8  # 2 participants x 2 repetitions x 2 trials


def test_a_matched_robot_that_retouches_the_reference_spends_the_humans_touch_count(tmp_path):
    # EIG with reference: choose may spend touches on the reference; a matched trial still
    # gets exactly the participant's touch count, every touch (reference ones too) recorded
    human_trials(tmp_path / "data", [7, 12, 9])
    spec = RobotRunProtocol(kind="robot-run", name="m", layouts={"random": {"trials": 1}},
                            strategies=[{"name": "eig", "reference": "choose"}])
    found = plan_matched(spec, tmp_path / "data")
    execute(found, TINY, GratingSensor(), tmp_path / "out", progress=False)
    (folder,) = (tmp_path / "out" / "derivatives" / "tart-robot").glob("sub-*")
    label = folder.name.removeprefix("sub-")
    trials = read_table(robot_path(tmp_path / "out", label, "beh"), TRIALS)
    touches = read_table(robot_path(tmp_path / "out", label, "events"), TOUCHES)
    assert trials["n_touches"].tolist() == [7, 12, 9]
    assert touches.groupby("trial").size().tolist() == [7, 12, 9]
    # the initial phase touches the reference once; later reference touches are choices
    later = touches.groupby("trial").apply(lambda t: (t["object"].iloc[5:] == 0).sum())
    assert later.sum() > 0
    assert set(touches["object"]) <= {0, 1, 2, 3, 4}
