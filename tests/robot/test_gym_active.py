"""The ap_gym face, ``tart/ActiveFabricMatch-v0``: ap_gym's own wrappers, vector API and
metrics on it, the same trials as ``tart/FabricMatch-v0``, and records equal to
``tart robot run``'s for a strategy played through it.

Expected losses and metrics are computed here from the actions and the layout (the
cross-entropy by hand, over log 4), not read from ap_gym. Skipped without the ``rl``
extra (gymnasium, ap-gym).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium", reason="the rl extra (pip install -e '.[rl]') is not "
                                              "installed")
ap_gym = pytest.importorskip("ap_gym", reason="the rl extra (ap-gym) is not installed")

from protocols import TartError  # noqa: E402
from robot.gym import ACTIVE_ENV_ID, FabricMatchEnv  # noqa: E402
from robot.gym.active import FabricMatchActiveEnv, FabricMatchActiveVectorEnv  # noqa: E402
from robot.gym.policies import PosteriorPrediction, StrategyPolicy, play_run  # noqa: E402
from tests.robot.test_gym import PROTOCOL, TINY, checkerboard_set, digests  # noqa: E402
from tests.robot.test_records_unchanged import TINY_SET  # noqa: E402


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    return checkerboard_set(tmp_path_factory.mktemp("active") / "ds")


def make(dataset: Path, **kwargs) -> FabricMatchActiveEnv:
    options = {"sensor": {"kind": "replay", "path": str(dataset)}, "model": TINY,
               "layouts": {"random": {"trials": 3}}, "budget": 7, "observation": "posterior"}
    return FabricMatchActiveEnv(**{**options, **kwargs})


def cross_entropy(logits: np.ndarray, target: int) -> float:
    """-log softmax(logits)[target] over log 4, ap_gym's normalised loss, by hand."""
    shifted = logits - logits.max()
    return float(-(shifted[target] - math.log(np.exp(shifted).sum())) / math.log(4))


def softmax(logits: np.ndarray) -> np.ndarray:
    e = np.exp(logits - logits.max())
    return e / e.sum()


# ap_gym's prediction space is unbounded logits, which the checker only warns about
@pytest.mark.filterwarnings("ignore:.*Box action space:UserWarning")
def test_the_active_environment_passes_gymnasiums_checker(dataset):
    from gymnasium.utils.env_checker import check_env

    env = make(dataset, observation=("image", "posterior"), budget=(5, 7))
    check_env(env, skip_render_check=True)
    assert isinstance(env.action_space, ap_gym.ActivePerceptionActionSpace)
    assert env.inner_action_space == gym.spaces.Discrete(5)
    assert env.prediction_space.shape == (4,) and env.prediction_target_space.n == 4
    assert isinstance(env.observation_space["image"], ap_gym.ImageSpace)
    assert env.max_episode_steps == 3  # budget 7: two touches, then the answer's step
    # ap_gym's normalised cross-entropy: a uniform guess costs 1
    assert env.loss_fn(np.zeros(4), np.asarray(2)) == pytest.approx(1.0)


def test_a_random_agent_gets_ap_gyms_metrics_under_its_log_wrapper(dataset):
    env = ap_gym.ActiveClassificationLogWrapper(make(dataset, budget=8, touch_cost=0.125))
    env.action_space.seed(4)
    _, info = env.reset(seed=2)
    target = info_target = env.unwrapped.trial.layout.match_position - 1
    steps, done = [], False
    while not done:
        action = env.action_space.sample()
        _, reward, terminated, truncated, info = env.step(action)
        steps.append((action, reward, info))
        done = terminated or truncated
    assert len(steps) == 8 - 4  # three touches, then the answer at 8 touches
    for k, (action, reward, info) in enumerate(steps):
        loss = cross_entropy(action["prediction"], target)
        assert info["prediction"]["target"] == info_target
        assert info["prediction"]["loss"] == pytest.approx(loss)
        base = 0.0 if k == len(steps) - 1 else -0.125  # the answer's step touches nothing
        assert info["base_reward"] == base and reward == pytest.approx(base - loss)
        assert info["touches"] == min(6 + k, 8)
    last = steps[-1][0]["prediction"]
    assert info["response"] == int(np.argmax(last)) + 1
    assert info["correct"] == int(np.argmax(last) == target)
    scalar = info["stats"]["scalar"]
    hits = [float(np.argmax(a["prediction"]) == target) for a, _, _ in steps]
    probs = [softmax(a["prediction"])[target] for a, _, _ in steps]
    assert scalar["final_accuracy"] == hits[-1]
    assert scalar["avg_accuracy"] == pytest.approx(np.mean(hits))
    assert scalar["final_correct_label_prob"] == pytest.approx(probs[-1])
    assert scalar["avg_correct_label_prob"] == pytest.approx(np.mean(probs))
    assert info["stats"]["vector"]["accuracy"] == pytest.approx(hits)


def test_a_random_agent_gets_ap_gyms_metrics_from_the_vector_env(dataset):
    env = ap_gym.ActiveClassificationVectorLogWrapper(FabricMatchActiveVectorEnv(
        2, sensor={"kind": "replay", "path": str(dataset)}, model=TINY,
        layouts={"random": {"trials": 3}}, budget=(5, 7), observation="posterior"))
    assert isinstance(env, ap_gym.BaseActivePerceptionVectorEnv)
    assert env.single_inner_action_space == gym.spaces.Discrete(5)
    assert env.single_prediction_space.shape == (4,)
    env.action_space.seed(0)
    env.reset(seed=7)
    episodes = [[], []]  # the finished episodes' (final accuracy, length) per copy
    lengths = np.zeros(2, dtype=int)
    ended = np.zeros(2, dtype=bool)
    while min(len(e) for e in episodes) < 2:
        action = env.action_space.sample()
        _, reward, terminated, _, info = env.step(action)
        assert reward.shape == (2,)
        lengths += ~ended
        for i in np.flatnonzero(terminated):
            assert info["stats"]["_scalar"][i]  # this copy's episode is reported
            hit = float(np.argmax(action["prediction"][i]) == info["prediction"]["target"][i])
            assert info["stats"]["scalar"]["final_accuracy"][i] == hit
            assert len(info["stats"]["vector"]["accuracy"][i]) == lengths[i]
            episodes[i].append((hit, lengths[i]))
            assert 1 <= lengths[i] <= 3  # budgets 5-7
        lengths[ended] = 0
        lengths[terminated] = 0
        ended = terminated
    env.close()


def test_copy_i_of_the_vector_env_is_the_single_env_reset_with_seed_plus_i(dataset):
    vector = FabricMatchActiveVectorEnv(2, sensor={"kind": "replay", "path": str(dataset)},
                                        model=TINY, layouts={"random": {"trials": 3}},
                                        budget=7, observation="posterior")
    obs, info = vector.reset(seed=10)
    logits = np.zeros((2, 4))
    # copy 0 touches the reference (its probs grow by 2 copies), copy 1 a comparison
    obs, _, _, _, info = vector.step({"action": np.array([0, 3]), "prediction": logits})
    assert info["probs"].dtype == object
    assert [p.shape for p in info["probs"]] == [(3, 4, 4), (3, 2, 4)]
    for i, touch in enumerate((0, 3)):
        single = make(dataset)
        single.reset(seed=10 + i)
        single_obs, _, _, _, single_info = single.step({"action": touch, "prediction": logits[i]})
        np.testing.assert_array_equal(obs["posterior"][i], single_obs["posterior"])
        np.testing.assert_array_equal(info["probs"][i], single_info["probs"])
    vector.close()


def test_both_faces_play_the_same_trial(dataset):
    plain = FabricMatchEnv(sensor={"kind": "replay", "path": str(dataset)}, model=TINY,
                           layouts={"random": {"trials": 3}}, budget=7,
                           observation="posterior", answers=False)
    active = make(dataset)
    a_obs, a_info = plain.reset(options={"trial": 2})
    b_obs, b_info = active.reset(options={"trial": 2})
    np.testing.assert_array_equal(a_obs["posterior"], b_obs["posterior"])
    for touch in (0, 4):
        a_obs, _, _, _, a_info = plain.step(touch)
        b_obs, _, _, _, b_info = active.step({"action": touch, "prediction": np.zeros(4)})
        np.testing.assert_array_equal(a_obs["posterior"], b_obs["posterior"])
        np.testing.assert_array_equal(a_info["probs"], b_info["probs"])
        assert a_info["prediction"] == b_info["model_prediction"]
    assert a_info["response"] == a_info["prediction"]  # the plain face ended at 7 touches
    # the active face's answer is its own last prediction, made on all 7 touches
    wrong = (a_info["match_position"] % 4)  # a class index that is not the match's
    _, _, terminated, _, b_info = active.step({"action": 1, "prediction": np.eye(4)[wrong] * 5})
    assert terminated and b_info["touches"] == 7
    assert b_info["response"] == wrong + 1 and b_info["correct"] == 0


def test_a_strategy_through_the_active_face_writes_tart_robot_runs_records(dataset, tmp_path):
    from robot.execution.driver import run_protocol

    (tmp_path / "ds").symlink_to(dataset)
    protocol = tmp_path / "p.yaml"
    protocol.write_text(PROTOCOL, encoding="utf-8")
    run_protocol(protocol, tmp_path / "cli", overrides=TINY_SET, progress=False)
    for strategy, label, budget in (("variance", "variance07s5", 7),
                                    ("random", "random07s5", 7), ("yoto", "yoto05s5", 5)):
        env = FabricMatchActiveEnv(protocol=protocol, overrides=TINY_SET, budget=budget,
                                   observation="posterior")
        play_run(env, PosteriorPrediction(StrategyPolicy(strategy)), label=label,
                 out=tmp_path / "env")
    assert digests(tmp_path / "env") == digests(tmp_path / "cli")


def test_gymnasium_and_ap_gym_make_the_registered_active_id(dataset):
    kwargs = {"sensor": {"kind": "replay", "path": str(dataset)}, "model": TINY,
              "layouts": {"random": {"trials": 2}}, "budget": 6, "observation": "posterior"}
    env = ap_gym.make(ACTIVE_ENV_ID, **kwargs)
    assert isinstance(env.unwrapped, FabricMatchActiveEnv)
    assert env.spec.max_episode_steps == 2 and env.loss_fn is not None
    env.reset(seed=1)
    done = False
    while not done:
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        done = terminated or truncated
    assert "final_accuracy" in info["stats"]["scalar"]  # registered with the log wrapper
    vector = ap_gym.make_vec(ACTIVE_ENV_ID, num_envs=2, **kwargs)
    assert isinstance(vector.unwrapped, FabricMatchActiveVectorEnv)
    assert vector.num_envs == 2 and vector.spec.max_episode_steps == 2
    vector.close()
    # Gymnasium's own sync vectorisation of the logged single envs, without probs
    synced = ap_gym.make_vec(ACTIVE_ENV_ID, num_envs=2, vectorization_mode="sync",
                             probs_info=False, **kwargs)
    assert isinstance(synced, ap_gym.BaseActivePerceptionVectorEnv)
    synced.reset(seed=0)
    synced.step({"action": np.array([0, 3]), "prediction": np.zeros((2, 4))})
    _, _, terminated, _, info = synced.step(synced.action_space.sample())
    assert terminated.tolist() == [True, True]
    assert info["stats"]["_scalar"].tolist() == [True, True]  # each copy's log wrapper
    synced.close()


def test_ap_gyms_time_limit_cuts_an_episode_short(dataset):
    env = ap_gym.ActivePerceptionRestoreWrapper(
        ap_gym.TimeLimit(make(dataset, budget=9), max_episode_steps=2, issue_termination=True))
    assert env.loss_fn is not None
    obs, _ = env.reset(seed=0)
    assert obs["time_step"] == -1.0
    _, _, terminated, _, _ = env.step({"action": 1, "prediction": np.zeros(4)})
    assert not terminated
    obs, _, terminated, _, info = env.step({"action": 2, "prediction": np.zeros(4)})
    assert terminated and obs["time_step"] == 1.0 and info["touches"] == 7


def test_bad_actions_and_settings_are_refused(dataset):
    env = make(dataset, budget=6)
    with pytest.raises(RuntimeError, match="reset"):
        env.step({"action": 1, "prediction": np.zeros(4)})
    env.reset(seed=0)
    with pytest.raises(ValueError, match="4 finite logits"):
        env.step({"action": 1, "prediction": np.array([0.0, np.nan, 0.0, 0.0])})
    with pytest.raises(ValueError, match="not in Discrete"):
        env.step({"action": 7, "prediction": np.zeros(4)})
    with pytest.raises(ValueError, match="never touches: play it at budget 5"):
        PosteriorPrediction(StrategyPolicy("yoto")).act(None, {"touches": 5, "budget": 6,
                                                               "posterior": np.ones(4) / 4})
    with pytest.raises(TartError, match="touch_cost must be >= 0"):
        make(dataset, touch_cost=-1)
