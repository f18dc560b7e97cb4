"""The four-comparison task as a Gymnasium environment: ``tart/FabricMatch-v0``.

An episode is one robot trial (ARCHITECTURE.md, "Robot method") driven by an agent
instead of a strategy, through :class:`robot.runs.loop.TrialLoop`; the trial, its
backends, seeds, budget, observation and info are :class:`robot.gym.task.FabricMatchTask`'s,
which ``tart/ActiveFabricMatch-v0`` (:mod:`robot.gym.active`) drives too:

- :meth:`FabricMatchEnv.reset` picks a layout and the trial's seeds and does the
  initial phase (objects 0-4 once each, the learner trained, round 0's prediction);
- an action ``0-4`` touches that object (0: a new reference sample, 1-4: a comparison;
  the learner trains and predicts again); with ``answers=True``, ``5-8`` answers
  comparison ``1-4`` and ends the episode;
- the episode also ends when the budget (total touches, the initial five included) is
  spent: then the model's answer (the comparison of the highest posterior) stands. With
  a budget of 5 no touch is left after the reset, and a touch action ends the episode
  with the model's answer, touching nothing.

Reward: ``+1`` for a correct answer, ``0`` for a wrong one, and ``-touch_cost`` for each
touch after the reset (the trade-off a person makes).

Observation: :mod:`robot.gym.task` (``image``, ``features``, ``posterior``; ``platform``,
``touches``).

``info``: ``posterior`` (the learner's match posterior of comparisons 1-4, ``[4]``),
``probs`` (the MC-dropout probabilities ``[n_mc, n_ref, 4]`` a strategy scores),
``prediction`` (the model's answer now), ``touches``, ``budget``, ``trial`` (the
layout's trial number), ``strategy_seed`` (the seed a strategy is reset with, so a
strategy run through the environment is the one ``tart robot run`` runs); at the end
also ``response``, ``correct`` and ``match_position``.

Episodes (``reset(seed=s)`` replays, ``options={"trial": t}`` plays ``tart robot run``'s
trial ``t``): :meth:`robot.gym.task.FabricMatchTask.begin`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
from gymnasium import spaces

from protocols.errors import TartError
from robot.gym.registration import ENV_ID
from robot.gym.task import OBSERVATIONS, FabricMatchTask, TaskViews
from robot.model.learner import LearnerSettings
from robot.runs.loop import Layout
from robot.runs.trial import TrialOutcome
from robot.sensors.interface import Sensor

__all__ = ["ENV_ID", "OBSERVATIONS", "FabricMatchEnv"]


ANSWER_OFFSET = 5
"""Action ``ANSWER_OFFSET + i - 1`` answers comparison ``i`` (1-4)."""


class FabricMatchEnv(TaskViews, gym.Env):
    """The four-comparison fabric task: touch platforms, then answer (see the module).

    Parameters
    ----------
    protocol, overrides, sensor, model, layouts, seed, budget, observation, base_dir, threads
        The task's backends, layouts, run seed, budget and observation: see
        :class:`robot.gym.task.FabricMatchTask`.
    probs_info : bool
        Whether the info carries ``probs``: ``False`` in Gymnasium's vector envs, which
        cannot stack it once copies differ in reference touches (the task's docstring).
    touch_cost : float
        Reward subtracted per touch after the reset (>= 0).
    shaped : bool
        Add the potential-based shaping ``Φ(after) - Φ(before)`` to each touch's reward,
        with ``Φ`` the posterior of the true match (Ng, Harada & Russell 1999: with no
        discount it changes no policy's ranking by the episode's expected final
        ``Φ``, and it gives every touch a signal). Off by default: the plain reward is
        the task's.
    answers : bool
        Whether actions 5-8 answer (``False``: only touches; the model answers when the
        budget is spent, as a strategy's run does).
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}

    def __init__(self, *, protocol: str | Path | None = None,
                 overrides: Sequence[str] | None = None,
                 sensor: Sensor | Mapping[str, Any] | str | None = None,
                 model: LearnerSettings | Mapping[str, Any] | None = None,
                 layouts: Sequence[Layout] | Mapping[str, Any] | None = None,
                 seed: int | None = None, budget: int | tuple[int, int] = 15,
                 touch_cost: float = 0.0, shaped: bool = False,
                 observation: str | Sequence[str] = "image", answers: bool = True,
                 base_dir: str | Path | None = None,
                 threads: int | None = 1, probs_info: bool = True) -> None:
        super().__init__()
        if not touch_cost >= 0:
            raise TartError(f"touch_cost must be >= 0, got {touch_cost!r}")
        self.task = FabricMatchTask(protocol=protocol, overrides=overrides, sensor=sensor,
                                    model=model, layouts=layouts, seed=seed, budget=budget,
                                    observation=observation, base_dir=base_dir,
                                    threads=threads, probs_info=probs_info)
        self.touch_cost = float(touch_cost)
        self.shaped = bool(shaped)
        self.answers = bool(answers)
        self.action_space = spaces.Discrete(ANSWER_OFFSET + 4 if self.answers else ANSWER_OFFSET)
        self.observation_space = self.task.observation_space
        self.answer: int | None = None
        self.done = False

    # ---------------------------------------------------------------- the task's state

    @property
    def budget(self) -> int:
        """This episode's budget (total touches, the initial five included)."""
        return self.task.budget

    @property
    def response(self) -> int:
        """The episode's answer: the agent's, or the model's when the agent gave none."""
        return self.answer if self.answer is not None else self.trial.prediction

    def _info(self) -> dict[str, Any]:
        info = self.task.info()
        if self.done:
            response = self.response
            match = self.trial.layout.match_position
            info.update(response=response, correct=int(response == match), match_position=match)
        return info

    # ---------------------------------------------------------------- episodes

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, Any], dict[str, Any]]:
        """Start an episode: pick a layout and seeds, do the initial phase.

        Parameters
        ----------
        seed : int, optional
            Reseeds the environment's generator (the same seed, the same episode).
        options : dict, optional
            ``trial``: play that layout with ``tart robot run``'s seeds;
            ``repetition``: which repetition's seeds (default 0); ``budget``: this
            episode's budget.

        Returns
        -------
        (dict, dict)
            The observation and the info.
        """
        super().reset(seed=seed)
        self.answer = None
        self.done = False
        self.task.begin(self.np_random, options)
        return self.task.observation(), self._info()

    def step(self, action: int) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        """Touch a platform (0-4) or answer a comparison (5-8 → 1-4).

        Returns
        -------
        (dict, float, bool, bool, dict)
            Observation, reward, terminated, truncated (always ``False``), info.
        """
        if self.task.loop is None or self.done:
            raise RuntimeError("call reset() before step() (the episode has ended)")
        action = int(action)
        if not self.action_space.contains(action):
            raise ValueError(f"action {action} is not in {self.action_space}")
        reward = 0.0
        if action >= ANSWER_OFFSET:
            self.answer = action - ANSWER_OFFSET + 1
            self.done = True
        elif self.task.spent:  # budget 5: nothing left to touch
            self.done = True
        else:
            before = self.task.match_posterior()
            self.task.touch(action)
            reward -= self.touch_cost
            if self.shaped:
                reward += self.task.match_posterior() - before
            self.done = self.task.spent
        if self.done:
            reward += float(self.response == self.trial.layout.match_position)
        return self.task.observation(), reward, self.done, False, self._info()

    def outcome(self, *, agent: str, strategy: str, strategy_label: str | None = None,
                matched_to: str | None = None) -> TrialOutcome:
        """The episode's records (``tart robot run``'s tables), at the touches made; an
        agent's own answer replaces the model's (:meth:`FabricMatchTask.outcome`)."""
        if self.task.loop is None:
            raise RuntimeError("no episode yet (call reset())")
        return self.task.outcome(agent=agent, strategy=strategy, strategy_label=strategy_label,
                                 matched_to=matched_to, answer=self.answer)

    def close(self) -> None:
        """Release the sensor."""
        self.task.close()
