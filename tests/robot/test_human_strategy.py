"""The ``human`` strategy: a fitted participant's next-visit rule played by the robot, with its
prediction as the chosen comparison; registered like any strategy, so it runs in ``tart robot
run`` (matched or not), sweeps and the Gymnasium environment."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from protocols import TartError, read_table, write_table
from protocols.exploration import EXPLORATION, PARAMETERS, next_visit_probabilities
from protocols.paths import robot_derivative, robot_path
from robot.runs.plan import plan_matched, plan_protocol, random_layouts
from robot.runs.run_protocol import RobotRunProtocol
from robot.strategies import STRATEGIES, default_strategies, make_strategy, strategy_names
from tests.robot.sweep_helpers import TWO_CELLS, write_base, write_gratings, write_sweep
from tests.robot.test_trial import FABRICS, TINY, GratingSensor, execute, human_trials

PARTICIPANTS = {"07": {"revisit_reference": 0.3, "revisit_chosen": 0.6,
                       "preference": (0.1, 0.2, 0.3, 0.4)},
                "08": {"revisit_reference": 0.0, "revisit_chosen": 1.0,
                       "preference": (0.25, 0.25, 0.25, 0.25)}}


@pytest.fixture
def fit_file(tmp_path):
    rows = []
    for agent, p in PARTICIPANTS.items():
        values = {"revisit_reference": p["revisit_reference"],
                  "revisit_chosen": p["revisit_chosen"],
                  **{f"preference_{i}": w for i, w in enumerate(p["preference"], start=1)}}
        rows += [{"agent": agent, "agent_kind": "human", "parameter": name,
                  "estimate": values.get(name), "ci_low": None, "ci_high": None,
                  "identified": 1, "n_trials": 32, "n_events": 60} for name in PARAMETERS]
    path = tmp_path / "fit_exploration.tsv"
    write_table(path, rows, EXPLORATION)
    return path


def probs_for(prediction: int, n_mc: int = 3) -> np.ndarray:
    p = np.full(4, 0.1)
    p[prediction - 1] = 0.7
    return np.broadcast_to(p, (n_mc, 2, 4)).copy()


def test_registered_like_any_strategy_but_not_run_by_default():
    assert "human" in strategy_names() and STRATEGIES["human"].touches
    assert "human" not in default_strategies()


def test_it_draws_the_participants_rule_with_its_prediction_as_the_chosen_one(fit_file):
    strategy = make_strategy({"name": "human", "fit": str(fit_file), "participant": "07"})
    assert strategy.chooses_reference
    strategy.reset(seed=3)
    n, draws, last = 6000, {}, 4
    for _ in range(n):
        strategy.last = last
        choice = strategy.select(probs_for(prediction=2))
        draws[choice] = draws.get(choice, 0) + 1
    assert 4 not in draws  # never the object touched last
    expected = next_visit_probabilities(0.3, 0.6, (0.1, 0.2, 0.3, 0.4), chosen=2, last=4)
    counts = np.array([draws.get(o, 0) for o in range(5)])
    assert np.all(np.abs(counts - n * expected) <= 4.5 * np.sqrt(n * expected * (1 - expected)))
    assert strategy.score(probs_for(2)) == pytest.approx(
        next_visit_probabilities(0.3, 0.6, (0.1, 0.2, 0.3, 0.4), chosen=2, last=strategy.last))


def test_a_leader_only_participant_goes_to_the_prediction(fit_file):
    # r = 0, s = 1: every proposal is the leader, so from object 4 the rule goes to it; from
    # the leader itself it could only repeat it, and shares the others alike instead
    strategy = make_strategy({"name": "human", "fit": str(fit_file), "participant": "08"})
    strategy.reset(seed=0)
    assert strategy.select(probs_for(3)) == 3
    assert strategy.score(probs_for(3)) == pytest.approx([0.25, 0.25, 0.25, 0.0, 0.25])
    assert strategy.select(probs_for(3)) != 3


def test_the_same_seed_plays_the_same_touches(fit_file):
    def play(seed):
        strategy = make_strategy({"name": "human", "fit": str(fit_file), "participant": "07"})
        strategy.reset(seed=seed)
        return [strategy.select(probs_for(1 + k % 4)) for k in range(30)]

    assert play(5) == play(5) and play(5) != play(6)


@pytest.mark.parametrize(("spec", "message"), [
    ({"name": "human"}, "give the fit file"),
    ({"name": "human", "fit": "no/such_exploration.tsv"}, "no fit file 'no/such_exploration.tsv'"),
    ({"name": "human", "fit": "{fit}", "participant": "99"},
     "no fitted next-visit parameters for participant '99' (participants: 07, 08)"),
    ({"name": "human", "fit": "{fit}", "beta": 1}, "beta"),
])
def test_bad_parameters_are_one_line(fit_file, spec, message):
    spec = {k: (v.format(fit=fit_file) if isinstance(v, str) else v) for k, v in spec.items()}
    with pytest.raises(TartError) as error:
        make_strategy(spec)
    assert message in str(error.value) and len(str(error.value).splitlines()) == 1


def test_a_run_that_is_not_matched_must_name_the_participant(fit_file):
    spec = RobotRunProtocol(kind="robot-run", name="h", layouts={"random": {"trials": 1}},
                            strategies=[{"name": "human", "fit": str(fit_file)}], budgets=[7])
    with pytest.raises(TartError, match="name the participant"):
        plan_protocol(spec, layouts=random_layouts(FABRICS, 1, 0))


def test_a_matched_run_plays_each_participants_own_fit(tmp_path, fit_file):
    human_trials(tmp_path / "data", [7, 8])  # participant 07
    spec = RobotRunProtocol(kind="robot-run", name="m", layouts={"random": {"trials": 1}},
                            strategies=[{"name": "human", "fit": str(fit_file)}, "variance"])
    plan = plan_matched(spec, tmp_path / "data")
    humans = [t for t in plan.trials if t.strategy.name == "human"]
    assert {t.strategy.params["participant"] for t in humans} == {"07"}
    summary = execute(plan, TINY, GratingSensor(), tmp_path / "out")
    (label,) = [r for r in summary.runs if r.startswith("human")]
    assert label.endswith("m07s0")
    trials = read_table(robot_path(tmp_path / "out", label, "beh"))
    assert trials["n_touches"].tolist() == [7, 8] and set(trials["strategy"]) == {"human"}
    touches = read_table(robot_path(tmp_path / "out", label, "events"))
    for _, trial in touches.groupby("trial"):
        objects = trial["object"].tolist()
        assert objects[:5] == [0, 1, 2, 3, 4]  # the robot's own initial phase
        assert all(a != b for a, b in itertools.pairwise(objects))
    # variance, with the same seeds, opened the same way: the runs are paired
    variance = read_table(robot_path(tmp_path / "out", "variancem07s0", "events"))
    assert variance.groupby("trial").head(5)["object"].tolist() == \
        touches.groupby("trial").head(5)["object"].tolist()


def test_a_matched_participant_missing_from_the_fit_is_refused_before_any_trial(tmp_path,
                                                                              fit_file):
    from protocols import TRIALS, human_path

    human_trials(tmp_path / "data", [7])
    rows = read_table(human_path(tmp_path / "data", "07", "01", "beh"), TRIALS)
    write_table(human_path(tmp_path / "data", "09", "01", "beh"), rows.assign(agent="09"),
                TRIALS)
    spec = RobotRunProtocol(kind="robot-run", name="m", layouts={"random": {"trials": 1}},
                            strategies=[{"name": "human", "fit": str(fit_file)}])
    with pytest.raises(TartError, match=r"matched to participant 09: .*participant '09'"):
        plan_matched(spec, tmp_path / "data")


def test_through_the_environment_it_writes_tart_robot_runs_records(tmp_path, fit_file):
    pytest.importorskip("gymnasium", reason="the rl extra is not installed")
    from robot.execution.driver import run_protocol
    from robot.gym import FabricMatchEnv
    from robot.gym.policies import StrategyPolicy, play_run
    from tests.robot.test_gym import digests
    from tests.robot.test_records_unchanged import TINY_SET

    data = write_gratings(tmp_path / "ds")
    protocol = tmp_path / "p.yaml"
    protocol.write_text(f"""kind: robot-run
name: gym-human
seed: 5
layouts: {{random: {{trials: 2}}}}
strategies: [{{name: human, fit: {fit_file}, participant: '07'}}]
budgets: [8]
sensor: {{kind: replay, path: {data}}}
model: {{weights: null}}
""", encoding="utf-8")
    summary = run_protocol(protocol, tmp_path / "cli", overrides=TINY_SET, progress=False)
    (label,) = summary.runs
    env = FabricMatchEnv(protocol=protocol, overrides=TINY_SET, budget=8,
                         observation="posterior")
    policy = StrategyPolicy({"name": "human", "fit": str(fit_file), "participant": "07"})
    assert label == f"{policy.label}08s5"
    play_run(env, policy, label=label, out=tmp_path / "env")
    assert digests(tmp_path / "env") == digests(tmp_path / "cli")


def test_a_sweep_runs_it_in_every_cell(tmp_path, fit_file):
    from robot.execution.sweep import run_sweep

    data = write_gratings(tmp_path / "gratings", samples=8)
    write_base(tmp_path, data, trials=1, budgets="[7]", strategies=(
        f"[{{name: human, fit: {fit_file}, participant: '07'}}, random]"))
    sweep = write_sweep(tmp_path, TWO_CELLS)
    summary = run_sweep(sweep, tmp_path / "out", workers=1, progress=False)
    assert sum(s.trials_run for s in summary.summaries) == 4  # 2 cells x 2 strategies
    for cell in ("da", "noda"):
        (path,) = robot_derivative(tmp_path / "out" / cell).glob("*human*/beh/*_beh.tsv")
        assert set(read_table(path)["strategy"]) == {"human"}
