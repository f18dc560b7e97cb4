"""The task in ap_gym's form: ``tart/ActiveFabricMatch-v0``, touch and predict every step.

ap_gym (``ap-gym`` on PyPI, the active-perception extension of Gymnasium) asks every
step for ``{"action": ..., "prediction": ...}`` and scores the prediction with the
environment's loss, so an agent learns to explore *and* to predict as it goes.
:class:`FabricMatchActiveEnv` is an :class:`ap_gym.ActiveClassificationEnv` of the
four-comparison task, driving the same :class:`robot.gym.task.FabricMatchTask` as
``tart/FabricMatch-v0`` (the same backends, layouts, seeds and budgets):

- 4 classes: which comparison (0-3 for comparison 1-4) is the reference's fabric; the
  ``prediction`` is 4 logits, scored by ap_gym's normalised cross-entropy
  (``CrossEntropyLossFn(4).normalized``: a uniform guess costs 1, a sure right one 0);
- the inner ``action`` is ``Discrete(5)``: touch object 0 (a new reference sample) or a
  comparison 1-4; the learner trains and predicts again;
- each observation is scored once, by the prediction of the step after it: the reset's
  observation (the initial five touches) by step 1's, and so on. When the budget is
  spent, one more step touches nothing, scores the prediction made on all ``budget``
  touches — the agent's answer, ``argmax + 1`` — and ends the episode. An episode is
  therefore ``budget - 4`` steps (budget 5: one step, the answer after the initial
  five, YOTO's), and its step ``k``'s prediction is the answer at ``4 + k`` touches;
- reward (ap_gym's): the base reward, ``-touch_cost`` per touch, minus the loss.

``info`` holds the task's (:meth:`robot.gym.task.FabricMatchTask.info`: ``posterior``,
``probs``, ``model_prediction`` (the learner's answer now), ``touches``, ``budget``,
``trial``, ``strategy_seed``), at the end ``response`` (the agent's answer), ``correct``
and ``match_position``, and ap_gym's ``base_reward`` and ``prediction`` (``target``,
``loss``, ``metrics``). ap_gym's single-environment ``step`` returns only its own keys;
this face adds the task's back.

``gymnasium.make("tart/ActiveFabricMatch-v0", ...)`` (or ``ap_gym.make``) gives the
environment inside ap_gym's :class:`~ap_gym.ActiveClassificationLogWrapper`, as ap_gym
registers its own classification tasks, so the last step's info carries ap_gym's
episode ``stats`` (``avg_/final_`` ``accuracy`` and ``correct_label_prob``, per-step
vectors). :class:`FabricMatchActiveVectorEnv` is the vector version
(``gymnasium.make_vec`` / ``ap_gym.make_vec`` with the default
``vectorization_mode``): ``num_envs`` copies stepped in this process, reset on the step
after their end (Gymnasium's ``NEXT_STEP`` autoreset, which ap_gym's vector log wrapper
expects), inside :class:`~ap_gym.ActiveClassificationVectorLogWrapper`; with
``asynchronous=True`` each copy runs in its own process. (Gymnasium's own
``vectorization_mode="sync"``/``"async"`` work too, ap_gym's
``ensure_active_perception_vector_env`` restoring its vector API on them, with
``probs_info=False``: they cannot stack ``probs``.)

Needs ap_gym (the ``rl`` extra), imported with this module.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, ClassVar

import ap_gym
import gymnasium as gym
import numpy as np
from gymnasium import spaces

from protocols.errors import TartError
from robot.core.budget import INITIAL_TOUCHES
from robot.gym.registration import ACTIVE_ENV_ID
from robot.gym.task import FabricMatchTask, TaskViews
from robot.model.learner import LearnerSettings
from robot.runs.loop import Layout
from robot.runs.trial import TrialOutcome
from robot.sensors.interface import Sensor

__all__ = ["ACTIVE_ENV_ID", "CLASSES", "FabricMatchActiveEnv", "FabricMatchActiveVectorEnv",
           "make_active_env", "make_active_vector_env"]

CLASSES = 4
"""The prediction's classes: comparison 1-4 is class 0-3."""


def _observation_space(space: spaces.Dict) -> spaces.Dict:
    """The task's observation space with the image as ap_gym's ``ImageSpace`` (how ap_gym
    tells an agent which part of an observation is an image)."""
    fields = dict(space.spaces)
    if "image" in fields:
        fields["image"] = ap_gym.ImageSpace.from_box(fields["image"])
    return spaces.Dict(fields)


class _SpecWithSteps:
    """``spec``: the registry's spec with the env's ``max_episode_steps`` filled in (ap_gym
    tooling reads it to size its buffers)."""

    _spec: Any = None
    max_episode_steps: int

    @property
    def spec(self) -> Any:
        """The registry's spec, with :attr:`max_episode_steps` filled in."""
        return self._spec

    @spec.setter
    def spec(self, spec: Any) -> None:
        if spec is not None:
            spec = copy.copy(spec)
            spec.max_episode_steps = self.max_episode_steps
        self._spec = spec


class FabricMatchActiveEnv(TaskViews, _SpecWithSteps, ap_gym.ActiveClassificationEnv):
    """The four-comparison task as an ap_gym active classification (see the module).

    Parameters
    ----------
    protocol, overrides, sensor, model, layouts, seed, budget, observation, base_dir, threads
        The task's backends, layouts, run seed, budget and observation: see
        :class:`robot.gym.task.FabricMatchTask` (the same as ``tart/FabricMatch-v0``'s).
    touch_cost : float
        Base reward subtracted per touch (>= 0; default 0: the loss alone).
    probs_info : bool
        Whether the info carries ``probs`` (``False`` for Gymnasium's own vector envs; the
        vector version here stacks them itself).

    Examples
    --------
    >>> env = FabricMatchActiveEnv(budget=9, observation="posterior")  # doctest: +SKIP
    >>> obs, info = env.reset(options={"trial": 1})  # doctest: +SKIP
    >>> logits = np.log(info["posterior"])  # predict the learner's posterior  # doctest: +SKIP
    >>> obs, reward, terminated, _, info = env.step(  # doctest: +SKIP
    ...     {"action": 2, "prediction": logits})
    >>> info["touches"], info["base_reward"] - info["prediction"]["loss"]  # doctest: +SKIP
    (6, -0.83...)
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}

    def __init__(self, *, protocol: str | Path | None = None,
                 overrides: Sequence[str] | None = None,
                 sensor: Sensor | Mapping[str, Any] | str | None = None,
                 model: LearnerSettings | Mapping[str, Any] | None = None,
                 layouts: Sequence[Layout] | Mapping[str, Any] | None = None,
                 seed: int | None = None, budget: int | tuple[int, int] = 15,
                 touch_cost: float = 0.0, observation: str | Sequence[str] = "image",
                 base_dir: str | Path | None = None, threads: int | None = 1,
                 probs_info: bool = True) -> None:
        if not touch_cost >= 0:
            raise TartError(f"touch_cost must be >= 0, got {touch_cost!r}")
        self.task = FabricMatchTask(protocol=protocol, overrides=overrides, sensor=sensor,
                                    model=model, layouts=layouts, seed=seed, budget=budget,
                                    observation=observation, base_dir=base_dir,
                                    threads=threads, probs_info=probs_info)
        super().__init__(CLASSES, spaces.Discrete(5))
        self.observation_space = _observation_space(self.task.observation_space)
        self.touch_cost = float(touch_cost)
        self.answer: int | None = None
        self.done = False
        self._info: dict[str, Any] = {}

    # ---------------------------------------------------------------- the task's state

    @property
    def max_episode_steps(self) -> int:
        """Steps of the longest episode: the largest budget's touches after the reset, and
        the answer's step (ap_gym tooling reads it to size its buffers)."""
        return self.task.budgets[1] - INITIAL_TOUCHES + 1

    # ---------------------------------------------------------------- episodes

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, Any], dict[str, Any]]:
        """Start an episode: pick a layout and seeds, do the initial phase (as
        :meth:`robot.gym.task.FabricMatchTask.begin`: ``seed`` replays, ``options``
        ``trial``/``repetition``/``budget``).

        Returns
        -------
        (dict, dict)
            The observation and the info.
        """
        super().reset(seed=seed)
        self.answer = None
        self.done = False
        self.task.begin(self.np_random, options)
        return self.task.observation(), self.task.info("model_prediction")

    def _step(self, action: Any, prediction: Any
              ) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any], np.ndarray]:
        """ap_gym's inner step: touch ``action`` (or, the budget spent, answer with
        ``prediction``); ap_gym scores ``prediction`` against the returned target."""
        if self.task.loop is None or self.done:
            raise RuntimeError("call reset() before step() (the episode has ended)")
        if not self.inner_action_space.contains(np.int64(action)):
            raise ValueError(f"action {action!r} is not in {self.inner_action_space}")
        logits = np.asarray(prediction, dtype=np.float64)
        if logits.shape != (CLASSES,) or not np.all(np.isfinite(logits)):
            raise ValueError(f"prediction must be {CLASSES} finite logits, got {prediction!r}")
        base_reward = 0.0
        if self.task.spent:
            self.answer = int(np.argmax(logits)) + 1
            self.done = True
        else:
            self.task.touch(int(action))
            base_reward = -self.touch_cost
        info = self.task.info("model_prediction")
        if self.done:
            match = self.trial.layout.match_position
            info.update(response=self.answer, correct=int(self.answer == match),
                        match_position=match)
        self._info = info
        target = np.asarray(self.task.match_index, dtype=np.int64)
        return self.task.observation(), base_reward, self.done, False, info, target

    def step(self, action: Mapping[str, Any]
             ) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        """``{"action": 0-4, "prediction": 4 logits}``: ap_gym's step (reward = base reward
        - loss), its info with the task's added.

        Returns
        -------
        (dict, float, bool, bool, dict)
            Observation, reward, terminated, truncated (always ``False``), info.
        """
        obs, reward, terminated, truncated, info = super().step(action)
        return obs, float(reward), terminated, truncated, {**self._info, **info}

    def outcome(self, *, agent: str, strategy: str, strategy_label: str | None = None,
                matched_to: str | None = None) -> TrialOutcome:
        """The episode's records (``tart robot run``'s tables) at the touches made, with the
        agent's answer (its last prediction) in the trial record once it has ended."""
        if self.task.loop is None:
            raise RuntimeError("no episode yet (call reset())")
        return self.task.outcome(agent=agent, strategy=strategy, strategy_label=strategy_label,
                                 matched_to=matched_to, answer=self.answer)

    def close(self) -> None:
        """Release the sensor."""
        self.task.close()


class _Copy(gym.Env):
    """One copy of the vector env: :class:`FabricMatchActiveEnv`'s inner step as a plain
    Gymnasium step (base reward, the target in ``info``), for Gymnasium's vector envs.

    ``probs`` is boxed in a 0-d object array, so Gymnasium stacks the copies' (whose
    shapes differ once they have touched the reference a different number of times) into
    one object array of arrays instead of failing.
    """

    metadata: ClassVar[dict[str, Any]] = {"render_modes": []}

    def __init__(self, **kwargs: Any) -> None:
        self.env = FabricMatchActiveEnv(**kwargs)
        self.observation_space = self.env.observation_space
        self.action_space = self.env.action_space

    def _boxed(self, info: dict[str, Any]) -> dict[str, Any]:
        info = {**info, "target": self.env.task.match_index}
        if "probs" in info:
            probs = np.empty((), dtype=object)
            probs[()] = info["probs"]
            info["probs"] = probs
        return info

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None
              ) -> tuple[dict[str, Any], dict[str, Any]]:
        obs, info = self.env.reset(seed=seed, options=options)
        return obs, self._boxed(info)

    def step(self, action: Mapping[str, Any]
             ) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        obs, base_reward, terminated, truncated, info, _ = self.env._step(
            action["action"], action["prediction"])
        return obs, base_reward, terminated, truncated, self._boxed(info)

    def close(self) -> None:
        self.env.close()


class FabricMatchActiveVectorEnv(_SpecWithSteps, ap_gym.ActiveClassificationVectorEnv):
    """``num_envs`` copies of :class:`FabricMatchActiveEnv` as one ap_gym vector env.

    The copies run in Gymnasium's ``SyncVectorEnv`` (this process, one after another) or,
    with ``asynchronous=True``, its ``AsyncVectorEnv`` (a process each); ap_gym scores the
    batch of predictions. A copy that ended is reset on the next step (Gymnasium's
    ``NEXT_STEP`` autoreset, which ap_gym's vector log wrapper expects: that step's action
    is ignored, its reward is 0 minus the loss against the new episode's match, and the
    log wrapper drops its metrics). ``reset(seed=s)`` resets copy ``i`` with seed
    ``s + i`` (a list gives each its own), so copy ``i`` replays the single environment
    reset with ``s + i``; ``options`` go to every copy. ``info["probs"]`` is an object
    array of the copies' ``[n_mc, n_ref, 4]`` arrays (``n_ref`` differs between copies).

    Parameters
    ----------
    num_envs : int
        Copies.
    asynchronous : bool
        Run each copy in its own process.
    context : str
        The processes' start method (``asynchronous``). ``forkserver`` by default, not
        Linux's ``fork``: the synthetic sensor's renderer (JAX) runs threads, which a
        forked child may deadlock on. Like ``spawn`` it needs a script's
        ``if __name__ == "__main__":`` guard.
    **kwargs
        :class:`FabricMatchActiveEnv`'s arguments (every copy gets the same).
    """

    metadata: ClassVar[dict[str, Any]] = {
        "render_modes": [], "autoreset_mode": gym.vector.AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, *, asynchronous: bool = False,
                 context: str = "forkserver", **kwargs: Any) -> None:
        if int(num_envs) < 1:
            raise TartError(f"num_envs must be >= 1, got {num_envs!r}")
        copies = [lambda: _Copy(**kwargs)] * int(num_envs)
        mode = gym.vector.AutoresetMode.NEXT_STEP
        self.copies = (gym.vector.AsyncVectorEnv(copies, autoreset_mode=mode, context=context)
                       if asynchronous else gym.vector.SyncVectorEnv(copies, autoreset_mode=mode))
        super().__init__(int(num_envs), CLASSES, spaces.Discrete(5))
        self.single_observation_space = self.copies.single_observation_space
        self.observation_space = self.copies.observation_space
        budget = kwargs.get("budget", 15)  # the task's default; a protocol sets no budget
        self._max_steps = (budget if isinstance(budget, int) else int(budget[1])) \
            - INITIAL_TOUCHES + 1

    @property
    def max_episode_steps(self) -> int:
        """Steps of the longest episode (as :attr:`FabricMatchActiveEnv.max_episode_steps`)."""
        return self._max_steps

    @staticmethod
    def _targets(info: dict[str, Any]) -> np.ndarray:
        """Pop the copies' targets; unbox ``probs`` into an object array of arrays."""
        if "probs" in info:
            probs = np.empty(len(info["probs"]), dtype=object)
            for i, boxed in enumerate(info["probs"]):
                probs[i] = boxed[()] if isinstance(boxed, np.ndarray) and boxed.shape == () \
                    else boxed
            info["probs"] = probs
        info.pop("_target")
        return np.asarray(info.pop("target"), dtype=np.int64)

    def reset(self, *, seed: int | Sequence[int] | None = None,
              options: dict[str, Any] | None = None) -> tuple[Any, dict[str, Any]]:
        """Reset every copy (copy ``i`` with ``seed + i``, or ``seed[i]``)."""
        super().reset(seed=seed if isinstance(seed, int) or seed is None else None)
        obs, info = self.copies.reset(seed=seed, options=options)
        self._targets(info)
        return obs, info

    def _step(self, action: Any, prediction: Any) -> tuple[Any, np.ndarray, np.ndarray,
                                                           np.ndarray, dict[str, Any],
                                                           np.ndarray]:
        obs, base_reward, terminated, truncated, info = self.copies.step(
            {"action": action, "prediction": prediction})
        return obs, base_reward, terminated, truncated, info, self._targets(info)

    def close_extras(self, **kwargs: Any) -> None:
        """Release every copy (and its process)."""
        self.copies.close(**kwargs)


def make_active_env(**kwargs: Any) -> gym.Env:
    """``tart/ActiveFabricMatch-v0``'s entry point: :class:`FabricMatchActiveEnv` in
    ap_gym's :class:`~ap_gym.ActiveClassificationLogWrapper` (as ap_gym registers its
    classification tasks)."""
    return ap_gym.ActiveClassificationLogWrapper(FabricMatchActiveEnv(**kwargs))


def make_active_vector_env(num_envs: int = 1, **kwargs: Any) -> gym.vector.VectorEnv:
    """``tart/ActiveFabricMatch-v0``'s vector entry point: :class:`FabricMatchActiveVectorEnv`
    in ap_gym's :class:`~ap_gym.ActiveClassificationVectorLogWrapper`."""
    return ap_gym.ActiveClassificationVectorLogWrapper(
        FabricMatchActiveVectorEnv(num_envs, **kwargs))
