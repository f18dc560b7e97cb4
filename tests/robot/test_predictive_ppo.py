"""The explore-and-predict baseline learns a task whose ceiling is known, by exploring.

The task (an ap_gym active classification, built here): four classes, five actions;
the observation names which action reveals the class this episode (a new one each
episode), and the step after that action shows the class. Two steps: the first
prediction is blind, the second is scored on what the first action revealed. An agent
that explores right and predicts right scores 1.0 at the last step; any agent that
does not choose by the hint reveals the class 1 time in 5, so at best
0.2 + 0.8 x 0.25 = 0.4. Skipped without the ``rl`` extra (ap-gym).
"""

from __future__ import annotations

import numpy as np
import pytest

ap_gym = pytest.importorskip("ap_gym", reason="the rl extra (ap-gym) is not installed")
import gymnasium as gym  # noqa: E402
from gymnasium import spaces  # noqa: E402

from protocols import TartError  # noqa: E402
from robot.gym.predictive_ppo import FlatObservation, PredictivePPO  # noqa: E402


class HintEnv(ap_gym.ActiveClassificationEnv):
    metadata = {"render_modes": []}  # noqa: RUF012

    def __init__(self) -> None:
        super().__init__(4, spaces.Discrete(5))
        self.observation_space = spaces.Dict({"hint": spaces.Discrete(5),
                                              "reading": spaces.Box(0, 1, (4,), np.float32)})

    def _obs(self, reading: np.ndarray) -> dict:
        return {"hint": self.hint, "reading": reading}

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.label = int(self.np_random.integers(4))
        self.hint = int(self.np_random.integers(5))
        self.t = 0
        return self._obs(np.zeros(4, np.float32)), {}

    def _step(self, action, prediction):
        self.t += 1
        shown = np.eye(4, dtype=np.float32)[self.label] if int(action) == self.hint \
            else np.zeros(4, np.float32)
        return self._obs(shown), 0.0, self.t >= 2, False, {}, np.asarray(self.label)


def vector(n: int):
    return ap_gym.ensure_active_perception_vector_env(gym.vector.SyncVectorEnv(
        [HintEnv] * n, autoreset_mode=gym.vector.AutoresetMode.NEXT_STEP))


def last_step_accuracy(agent: PredictivePPO, episodes: int = 200) -> float:
    env, hits = HintEnv(), []
    for episode in range(episodes):
        obs, _ = env.reset(seed=10_000 + episode)
        done = False
        while not done:
            action = agent.act(obs)
            obs, _, done, _, info = env.step(action)
        hits.append(int(np.argmax(action["prediction"])) == int(info["prediction"]["target"]))
    return float(np.mean(hits))


@pytest.fixture(scope="module")
def trained() -> PredictivePPO:
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        return PredictivePPO(seed=0, n_steps=16, n_epochs=4, learning_rate=3e-3).fit(
            vector(16), total_steps=8_000)
    finally:
        torch.set_num_threads(threads)


def test_it_learns_to_explore_and_predict_to_the_tasks_ceiling(trained):
    assert trained.num_timesteps >= 8_000 and trained.history
    accuracy = last_step_accuracy(trained)
    assert accuracy >= 0.9  # ceiling 1.0; not choosing by the hint caps it at 0.4
    # it chose by the hint: the action it takes is the hinted one
    for hint in range(5):
        assert trained.act({"hint": hint, "reading": np.zeros(4, np.float32)})["action"] == hint


def test_a_saved_agent_acts_as_the_trained_one(trained, tmp_path):
    trained.save(tmp_path / "agent.pt")
    loaded = PredictivePPO.load(tmp_path / "agent.pt")
    observation = {"hint": np.array([0, 3]), "reading": np.eye(4, dtype=np.float32)[[1, 2]]}
    a, b = trained.act(observation, batch=2), loaded.act(observation, batch=2)
    np.testing.assert_array_equal(a["action"], b["action"])
    np.testing.assert_allclose(a["prediction"], b["prediction"], rtol=1e-6)
    assert loaded.num_timesteps == trained.num_timesteps


def test_the_flat_observation_one_hots_discretes_and_refuses_images():
    flat = FlatObservation(HintEnv().observation_space)
    row = flat({"hint": 2, "reading": np.array([0, 1, 0, 0], np.float32)})
    assert row.tolist() == [[0, 0, 1, 0, 0, 0, 1, 0, 0]]
    with pytest.raises(TartError, match="an image needs an encoder"):
        FlatObservation(spaces.Dict({"image": ap_gym.ImageSpace(32, 24, 3)}))
    with pytest.raises(TartError, match="no such agent file"):
        PredictivePPO.load("nowhere.pt")
