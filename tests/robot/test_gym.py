"""The Gymnasium environment: the checker, vector envs, rewards, and records equal to
``tart robot run``'s for a strategy (and a learned policy) played through it.

Tiny learner settings and a four-fabric replay data set keep the file fast; it is
skipped when the ``rl`` extra (gymnasium, stable-baselines3) is not installed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

gym = pytest.importorskip("gymnasium", reason="the rl extra (pip install -e '.[rl]') is not "
                                              "installed")

from robot.gym import ENV_ID, FabricMatchEnv  # noqa: E402
from robot.gym.policies import ModelPolicy, StrategyPolicy, play_episode, play_run  # noqa: E402
from tests.robot.test_records_unchanged import TINY_SET, table_digest  # noqa: E402

TINY = {"input_size": [48, 64], "rotations": 2, "reference_copies": 2, "mc_samples": 3,
        "epochs_initial": 1, "epochs_per_round": 1, "weights": None}

PROTOCOL = """kind: robot-run
name: gym-records
seed: 5
layouts: {random: {trials: 2}}
strategies: [variance, random, yoto]
budgets: [7]
sensor: {kind: replay, path: ds}
model: {weights: null}
"""


def checkerboard_set(root: Path) -> Path:
    """Four fabrics, eight images each (a trial draws without replacement, and budget 9 may
    touch the reference's fabric 2 + 4 times): checkerboards of a fabric's own period."""
    from PIL import Image

    rows, cols = np.mgrid[0:240, 0:320]
    for f, fabric in enumerate(("G1", "H2", "J3", "K4")):
        (root / fabric).mkdir(parents=True)
        for k in range(8):
            period = 6 + 5 * f
            board = ((rows + 2 * k) // period + (cols + 3 * k) // period) % 2
            grey = (60 + 120 * board + 7 * k).astype(np.uint8)
            Image.fromarray(np.stack([grey, grey, grey], axis=-1)).save(
                root / fabric / f"{k:04d}.png")
    return root


@pytest.fixture(scope="module")
def dataset(tmp_path_factory) -> Path:
    return checkerboard_set(tmp_path_factory.mktemp("gym") / "ds")


def make(dataset: Path, **kwargs) -> FabricMatchEnv:
    options = {"sensor": {"kind": "replay", "path": str(dataset)}, "model": TINY,
               "layouts": {"random": {"trials": 3}}, "budget": 7, "observation": "posterior"}
    return FabricMatchEnv(**{**options, **kwargs})


def test_the_environment_passes_gymnasiums_checker(dataset):
    from gymnasium.utils.env_checker import check_env

    env = make(dataset, observation=("image", "posterior"), budget=(5, 7))
    check_env(env, skip_render_check=True)
    assert env.action_space.n == 9  # touch 0-4, answer 1-4
    assert env.observation_space["image"].shape == (240, 320, 3)
    assert env.observation_space["posterior"].shape == (13,)
    assert env.observation_space["touches"].n == 8  # 0 .. the largest budget, 7


def test_gymnasium_make_finds_the_registered_id(dataset):
    env = gym.make(ENV_ID, sensor={"kind": "replay", "path": str(dataset)}, model=TINY,
                   layouts={"random": {"trials": 2}}, budget=6, observation="features")
    obs, info = env.reset(seed=0)
    # the initial phase touched 0-4, object 4 last; the features are the trunk's (768)
    assert obs["platform"] == 4 and obs["touches"] == 5 and obs["features"].shape == (768,)
    assert info["posterior"].shape == (4,) and info["posterior"].sum() == pytest.approx(1.0)
    assert info["probs"].shape == (3, 2, 4)  # mc_samples x reference_copies x comparisons
    env.close()


def test_the_same_seed_replays_the_same_episode(dataset):
    runs = []
    for _ in range(2):
        env = make(dataset)
        obs, info = env.reset(seed=11)
        obs2, _, _, _, info2 = env.step(2)
        runs.append((info["trial"], obs["posterior"], obs2["posterior"], info2["posterior"]))
    assert runs[0][0] == runs[1][0]
    for a, b in zip(runs[0][1:], runs[1][1:], strict=True):
        np.testing.assert_array_equal(a, b)


def test_rewards_answers_touch_costs_and_the_budget(dataset):
    env = make(dataset, budget=7, touch_cost=0.25)
    _, info = env.reset(options={"trial": 1})
    match = env.layouts[0].match_position
    # answering the match at once: +1, no touch paid
    _, reward, terminated, truncated, info = env.step(5 + match - 1)
    assert (reward, terminated, truncated, info["correct"]) == (1.0, True, False, 1)
    # a wrong answer after one touch: 0 - 0.25
    env.reset(options={"trial": 1})
    _, reward, terminated, _, _ = env.step(1)
    assert (reward, terminated) == (-0.25, False)
    wrong = 1 if match != 1 else 2
    _, reward, terminated, _, info = env.step(5 + wrong - 1)
    assert (reward, terminated, info["response"], info["correct"]) == (0.0, True, wrong, 0)
    # the budget spent (7 = 5 + 2 touches): the model's answer stands
    env.reset(options={"trial": 1})
    env.step(3)
    _, reward, terminated, _, info = env.step(4)
    assert terminated and info["touches"] == 7 and info["response"] == info["prediction"]
    assert reward == pytest.approx(info["correct"] - 0.25)
    with pytest.raises(RuntimeError):
        env.step(1)
    # budget 5: nothing to touch after the reset; a touch ends it with the model's answer
    env = make(dataset, budget=5)
    env.reset(seed=0)
    _, reward, terminated, _, info = env.step(2)
    assert terminated and info["touches"] == 5 and reward == info["correct"]


@pytest.mark.parametrize("vector", ["sync", "async"])
def test_vector_environments_step(dataset, vector):
    from gymnasium.vector import AsyncVectorEnv, SyncVectorEnv

    def factory():
        # probs grows with the reference touches: Gymnasium cannot stack it once copy 0
        # has touched the reference and copy 1 has not, so it is left out here
        return make(dataset, budget=6, probs_info=False)

    cls = SyncVectorEnv if vector == "sync" else AsyncVectorEnv
    envs = cls([factory, factory])
    obs, _ = envs.reset(seed=[3, 3])
    np.testing.assert_array_equal(obs["posterior"][0], obs["posterior"][1])  # same seed
    obs, reward, terminated, _, info = envs.step(np.array([0, 2]))
    assert obs["posterior"].shape == (2, 13) and "probs" not in info
    assert info["touches"].tolist() == [6, 6]
    assert terminated.tolist() == [True, True]  # budget 6: one touch, then the model answers
    assert set(reward.tolist()) <= {0.0, 1.0}
    envs.close()


def digests(root: Path) -> dict[str, str]:
    return {str(p.relative_to(root)): table_digest(p) for p in sorted(root.rglob("*.tsv"))}


def test_a_strategy_through_the_environment_writes_tart_robot_runs_records(dataset, tmp_path):
    from robot.execution.driver import run_protocol

    (tmp_path / "ds").symlink_to(dataset)
    protocol = tmp_path / "p.yaml"
    protocol.write_text(PROTOCOL, encoding="utf-8")
    run_protocol(protocol, tmp_path / "cli", overrides=TINY_SET, progress=False)
    env = FabricMatchEnv(protocol=protocol, overrides=TINY_SET, budget=7, observation="posterior")
    for strategy, label in (("variance", "variance07s5"), ("random", "random07s5"),
                            ("yoto", "yoto05s5")):
        play_run(env, StrategyPolicy(strategy), label=label, out=tmp_path / "env")
    expected = digests(tmp_path / "cli")
    assert len(expected) == 9  # three runs x (trials, touches, rounds)
    assert digests(tmp_path / "env") == expected


def test_a_learned_policy_through_the_environment_equals_the_policy_strategy(dataset, tmp_path):
    """The ``policy`` strategy rebuilds the environment's observation from its history: an
    (untrained, random-weight) PPO model makes the same choices through either door."""
    pytest.importorskip("stable_baselines3", reason="the rl extra is not installed")
    from stable_baselines3 import PPO

    from robot.execution.driver import run_protocol

    env = FabricMatchEnv(protocol=_protocol(tmp_path, dataset), overrides=TINY_SET, budget=9,
                         observation="posterior", answers=False)
    model = PPO("MultiInputPolicy", env, n_steps=16, batch_size=8, seed=1, device="cpu",
                policy_kwargs={"net_arch": [8]})
    model.save(tmp_path / "policy.zip")
    (tmp_path / "q.yaml").write_text(PROTOCOL.replace(
        "strategies: [variance, random, yoto]",
        f"strategies: [{{name: policy, path: {tmp_path / 'policy.zip'}}}]").replace(
        "budgets: [7]", "budgets: [9]"), encoding="utf-8")
    summary = run_protocol(tmp_path / "q.yaml", tmp_path / "cli", overrides=TINY_SET,
                           progress=False)
    (label,) = summary.runs  # policyp<6 hex>09s5
    assert label.startswith("policyp") and label.endswith("09s5")
    policy = ModelPolicy(tmp_path / "policy.zip")
    play_run(env, policy, label=label, out=tmp_path / "env")
    assert digests(tmp_path / "env") == digests(tmp_path / "cli")
    _, info = play_episode(env, policy, options={"trial": 2})
    assert info["touches"] == 9


def _protocol(tmp_path: Path, dataset: Path) -> Path:
    if not (tmp_path / "ds").exists():
        (tmp_path / "ds").symlink_to(dataset)
    path = tmp_path / "p.yaml"
    path.write_text(PROTOCOL, encoding="utf-8")
    return path


def test_a_protocol_naming_a_missing_policy_file_is_one_line(tmp_path, dataset):
    from protocols import ProtocolError
    from robot.runs.run_protocol import load_robot_protocol

    path = tmp_path / "q.yaml"
    path.write_text(PROTOCOL.replace("strategies: [variance, random, yoto]",
                                     "strategies: [{name: policy, path: nowhere.zip}]"),
                    encoding="utf-8")
    with pytest.raises(ProtocolError, match=r"no policy file 'nowhere\.zip'"):
        load_robot_protocol(path)
