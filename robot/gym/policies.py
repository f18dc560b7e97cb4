"""The suite's strategies as policies on the environment, and playing episodes into records.

A policy here is anything with ``reset(info)`` (a new episode; ``info`` is what
``env.reset`` returned) and ``act(observation, info) -> action``.
:class:`StrategyPolicy` wraps a registered strategy: it reseeds it with the episode's
``strategy_seed`` and scores ``info["probs"]`` as the trial loop would, so a strategy
played through :func:`play_run` writes the records ``tart robot run`` writes for the
same layouts and seeds (``tests/robot/test_gym.py`` compares the files). YOTO, which
never touches, answers the model's prediction at once.

On the ap_gym face (``tart/ActiveFabricMatch-v0``, :mod:`robot.gym.active`) an action
also predicts: :class:`PosteriorPrediction` makes any touch policy an ap_gym agent that
predicts the learner's posterior (its logarithm, as logits), whose last prediction is
the answer ``tart robot run`` records, so the strategies meet a learned agent there on
ap_gym's own metrics.

Examples
--------
>>> policy = StrategyPolicy("variance")
>>> policy.name, policy.label
('variance', 'variance')
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

from robot.gym.env import ANSWER_OFFSET, FabricMatchEnv
from robot.runs.trial import RunRecords, TrialOutcome
from robot.strategies import Strategy, StrategySpec, make_strategy

__all__ = ["AgentPolicy", "ModelPolicy", "PosteriorPrediction", "StrategyPolicy", "play_episode",
           "play_run"]


class StrategyPolicy:
    """A strategy acting in :class:`~robot.gym.env.FabricMatchEnv`.

    Parameters
    ----------
    strategy : str or StrategySpec or mapping or Strategy
        A strategy name (``variance``), spec (``{"name": "toptwo", "beta": 0.6}``) or
        instance.
    """

    def __init__(self, strategy: str | StrategySpec | Mapping[str, Any] | Strategy) -> None:
        self.strategy = strategy if isinstance(strategy, Strategy) else make_strategy(strategy)

    @property
    def name(self) -> str:
        """The strategy's name (the records' ``strategy`` column)."""
        return self.strategy.name

    @property
    def label(self) -> str:
        """The strategy's label (run labels, trajectory ids)."""
        return self.strategy.label

    @property
    def touches(self) -> bool:
        """Whether the strategy touches after the initial phase (YOTO does not)."""
        return self.strategy.touches

    def reset(self, info: Mapping[str, Any]) -> None:
        """A new episode: reseed the strategy as the trial loop does."""
        self.strategy.reset(seed=int(info["strategy_seed"]))

    def act(self, observation: Any, info: Mapping[str, Any]) -> int:
        """Touch the platform the strategy selects; YOTO answers the model's prediction."""
        if not self.strategy.touches:
            return ANSWER_OFFSET + int(info["prediction"]) - 1
        return int(self.strategy.select(info["probs"]))


class ModelPolicy:
    """A stable-baselines3 model acting on the environment's observation (its own, as
    trained), named as the ``policy`` strategy names it in records.

    Parameters
    ----------
    path : str or Path
        The model file (``.zip``).
    algorithm : str
        The stable-baselines3 class that wrote it (``PPO``, ``A2C``, ``DQN``).
    deterministic : bool
        Take the most likely action.
    """

    name = "policy"

    def __init__(self, path: str | Path, algorithm: str = "PPO",
                 deterministic: bool = True) -> None:
        from robot.strategies.policy import load_policy

        self.model = load_policy(path, algorithm)
        params: dict[str, Any] = {"name": "policy", "path": str(path)}
        if algorithm != "PPO":
            params["algorithm"] = algorithm
        if not deterministic:
            params["deterministic"] = False
        self.label = StrategySpec.model_validate(params).label
        self.deterministic = deterministic

    def reset(self, info: Mapping[str, Any]) -> None:
        """A new episode (the model keeps no state)."""

    def act(self, observation: Any, info: Mapping[str, Any]) -> int:
        """The model's action for ``observation``."""
        action, _ = self.model.predict(observation, deterministic=self.deterministic)
        return int(action)


class PosteriorPrediction:
    """A touch policy as an ap_gym agent: it touches what ``policy`` chooses and predicts
    the learner's match posterior (``log posterior`` as logits; ``info["posterior"]``).

    Its prediction after the budget's last touch is the model's answer, so played on the
    ap_gym face it writes the records ``tart robot run`` writes for ``policy``. YOTO,
    which never touches, plays only at budget 5 (one step, whose touch is not made).

    Parameters
    ----------
    policy : StrategyPolicy or ModelPolicy
        Chooses the touches (``name`` and ``label`` name the records).
    """

    def __init__(self, policy: StrategyPolicy | ModelPolicy) -> None:
        self.policy = policy
        self.name = policy.name
        self.label = policy.label

    def reset(self, info: Mapping[str, Any]) -> None:
        """A new episode (the policy's reset)."""
        self.policy.reset(info)

    def act(self, observation: Any, info: Mapping[str, Any]) -> dict[str, Any]:
        """``{"action": the policy's touch, "prediction": log posterior}``."""
        if getattr(self.policy, "touches", True):
            touch = self.policy.act(observation, info)
        elif info["touches"] < info["budget"]:  # YOTO: only budget 5 has no touch to make
            raise ValueError(f"{self.label} never touches: play it at budget 5, not "
                             f"{info['budget']}")
        else:
            touch = 0  # the answer's step, which touches nothing
        posterior = np.clip(np.asarray(info["posterior"], dtype=np.float64), 1e-12, None)
        return {"action": int(touch), "prediction": np.log(posterior)}


class AgentPolicy:
    """A trained ap_gym agent (:class:`robot.gym.predictive_ppo.PredictivePPO`, or anything
    with ``act(observation) -> {"action", "prediction"}``) as a policy of :func:`play_episode`
    and :func:`play_run`, its last prediction the records' answer.

    Parameters
    ----------
    agent : object
        Has ``act(observation)``.
    name : str
        The records' ``strategy`` column and the run label's stem.
    """

    def __init__(self, agent: Any, name: str = "predictive-ppo") -> None:
        self.agent = agent
        self.name = self.label = name

    def reset(self, info: Mapping[str, Any]) -> None:
        """A new episode (the agent keeps no state)."""

    def act(self, observation: Any, info: Mapping[str, Any]) -> dict[str, Any]:
        """The agent's action and prediction for ``observation``."""
        return self.agent.act(observation)


def play_episode(env: gym.Env, policy: Any, *, seed: int | None = None,
                 options: dict[str, Any] | None = None) -> tuple[float, dict[str, Any]]:
    """Play one episode of ``policy`` in ``env``.

    Parameters
    ----------
    env : gymnasium.Env
        Either face, ``tart/FabricMatch-v0`` or ``tart/ActiveFabricMatch-v0`` (wrapped or not).
    policy : object
        Has ``reset(info)`` and ``act(observation, info)``.
    seed : int, optional
        Passed to ``env.reset``.
    options : dict, optional
        Passed to ``env.reset`` (``{"trial": t}``: ``tart robot run``'s trial ``t``).

    Returns
    -------
    (float, dict)
        The episode's return and its last info (``response``, ``correct``...).
    """
    observation, info = env.reset(seed=seed, options=options)
    policy.reset(info)
    total, done = 0.0, False
    while not done:
        observation, reward, terminated, truncated, info = env.step(policy.act(observation, info))
        total += float(reward)
        done = terminated or truncated
    return total, info


def play_run(env: gym.Env, policy: StrategyPolicy | ModelPolicy | PosteriorPrediction, *,
             label: str, out: str | Path, trials: Iterable[int] | None = None, repetition: int = 0,
             provenance: dict[str, Any] | None = None) -> list[TrialOutcome]:
    """Play ``policy`` on the environment's layouts and write a run's records.

    Every layout (or those of ``trials``) is one episode with ``tart robot run``'s seeds
    for it (``options={"trial": t, "repetition": repetition}``), at the environment's
    budget (a fixed one), and committed to ``out``'s robot derivative as the run writes it.

    Parameters
    ----------
    env : gymnasium.Env
        The environment, either face (its budget must be fixed).
    policy : StrategyPolicy or ModelPolicy or PosteriorPrediction
        What plays (its ``name`` and ``label`` name the records); on the ap_gym face, a
        :class:`PosteriorPrediction` (or any agent whose actions predict).
    label : str
        The run label (agent and session of the records).
    out : str or Path
        The data folder.
    trials : iterable of int, optional
        Trial numbers (default: every layout's).
    repetition : int
        Which repetition's seeds.
    provenance : dict, optional
        Merged into the sidecars.

    Returns
    -------
    list of TrialOutcome
    """
    base: FabricMatchEnv = env.unwrapped  # type: ignore[assignment]  # or the ap_gym face
    records = RunRecords(out, label, provenance)
    outcomes = []
    chosen = list(trials) if trials is not None else [layout.trial for layout in base.layouts]
    for trial in chosen:
        play_episode(env, policy, options={"trial": trial, "repetition": repetition})
        outcome = base.outcome(agent=label, strategy=policy.name, strategy_label=policy.label)
        records.commit(outcome)
        outcomes.append(outcome)
    return outcomes
