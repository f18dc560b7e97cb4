"""The four-comparison task as a Gymnasium environment: ``tart/FabricMatch-v0``.

An episode is one robot trial (ARCHITECTURE.md, "Robot method") driven by an agent
instead of a strategy, through :class:`robot.runs.loop.TrialLoop`:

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

Observation (a ``Dict``): ``image`` (the touched image, uint8 240 x 320 x 3), or
``features`` (the trunk's features of that touch, float32, the mean over its rotated
copies), or ``posterior`` (:func:`robot.strategies.policy.policy_observation`: the match
posterior, its MC spread and the touch counts, float32 ``[13]``), chosen by
``observation`` (one key or several); always ``platform`` (the object touched last,
``Discrete(5)``) and ``touches`` (touches so far, ``Discrete(max budget + 1)``).

``info``: ``posterior`` (the learner's match posterior of comparisons 1-4, ``[4]``),
``probs`` (the MC-dropout probabilities ``[n_mc, n_ref, 4]`` a strategy scores),
``prediction`` (the model's answer now), ``touches``, ``budget``, ``trial`` (the
layout's trial number), ``strategy_seed`` (the seed a strategy is reset with, so a
strategy run through the environment is the one ``tart robot run`` runs); at the end
also ``response``, ``correct`` and ``match_position``.

Episodes: ``reset(seed=s)`` draws the layout, the budget (when ``budget`` is a range)
and the trial's seeds from the environment's generator, so the same ``s`` replays the
same episode. ``reset(options={"trial": t})`` plays layout ``t`` with the seeds
``tart robot run`` gives it (:func:`robot.core.seeds.trial_seeds` of the run seed,
``options["repetition"]`` (default 0) and the design trial), which the records test uses.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, ClassVar

import gymnasium as gym
import numpy as np
import torch
from gymnasium import spaces

from protocols.errors import TartError
from robot.core.budget import INITIAL_TOUCHES
from robot.core.seeds import TrialSeeds, trial_seeds
from robot.model.learner import LearnerSettings
from robot.runs.loop import Layout, TrialLoop
from robot.runs.plan import design_layouts, random_layouts
from robot.runs.run_protocol import (
    LayoutSource,
    RandomLayouts,
    RobotRunProtocol,
    load_robot_protocol,
)
from robot.runs.trial import TrialOutcome, trial_outcome
from robot.sensors.interface import IMAGE_SHAPE, Sensor, sensor_settings
from robot.strategies.policy import OBSERVATION_SIZE, policy_observation

__all__ = ["ENV_ID", "OBSERVATIONS", "FabricMatchEnv"]

ENV_ID = "tart/FabricMatch-v0"
"""The environment's Gymnasium id (registered when :mod:`robot.gym` is imported)."""

OBSERVATIONS = ("image", "features", "posterior")
"""What an observation may carry besides ``platform`` and ``touches``."""

ANSWER_OFFSET = 5
"""Action ``ANSWER_OFFSET + i - 1`` answers comparison ``i`` (1-4)."""


def _settings(model: LearnerSettings | Mapping[str, Any] | None) -> LearnerSettings:
    if model is None:
        return LearnerSettings()
    if isinstance(model, LearnerSettings):
        return model
    return LearnerSettings.model_validate(dict(model))


def _sensor(sensor: Sensor | Mapping[str, Any] | str | None, base: Path) -> Sensor:
    if isinstance(sensor, Sensor):
        return sensor
    data = {"kind": sensor} if isinstance(sensor, str) else dict(sensor or {"kind": "synthetic"})
    data.setdefault("kind", "synthetic")
    return sensor_settings(data).build(base)


def _layouts(layouts: Sequence[Layout] | Mapping[str, Any] | None, sensor: Sensor, seed: int,
             base: Path) -> list[Layout]:
    if layouts is not None and not isinstance(layouts, Mapping):
        chosen = list(layouts)
    else:
        source = LayoutSource.model_validate(dict(layouts or {"random": {"trials": 32}}))
        if source.design is not None:
            path = Path(source.design)
            chosen = design_layouts(path if path.is_absolute() else base / path,
                                    source.participant)
        else:
            random = source.random or RandomLayouts()  # the model guarantees one source
            fabrics = random.fabrics or list(sensor.fabrics or ())
            chosen = random_layouts(fabrics, random.trials, seed)
    if not chosen:
        raise TartError("the environment needs at least one layout")
    return chosen


class FabricMatchEnv(gym.Env):
    """The four-comparison fabric task: touch platforms, then answer (see the module).

    Parameters
    ----------
    protocol : str or Path, optional
        A ``robot-run`` protocol (a path or a shipped name): its sensor, layouts, model
        and seed are the defaults of the arguments below.
    overrides : sequence of str, optional
        ``key=value`` items applied to the protocol (``--set``), e.g.
        ``["model.mc_samples=10"]``.
    sensor : Sensor or mapping or str, optional
        A sensor, or a protocol's ``sensor:`` block (``{kind: synthetic, catalogue:
        families}``, ``{kind: replay, path: DIR}``), or a kind. Default: synthetic.
    model : LearnerSettings or mapping, optional
        The learner's settings (a protocol's ``model:`` block).
    layouts : sequence of Layout or mapping, optional
        Layouts, or a protocol's ``layouts:`` block (``{random: {trials, fabrics}}`` or
        ``{design: FILE, participant: ID}``). Default: 32 random layouts.
    seed : int, optional
        The run seed (random layouts, ``options={"trial": t}`` seeds). Default: the
        protocol's, or 0.
    budget : int or (int, int)
        Total touches, the initial five included; a pair draws it uniformly per episode
        (both ends included).
    touch_cost : float
        Reward subtracted per touch after the reset (>= 0).
    shaped : bool
        Add the potential-based shaping ``Φ(after) - Φ(before)`` to each touch's reward,
        with ``Φ`` the posterior of the true match (Ng, Harada & Russell 1999: with no
        discount it changes no policy's ranking by the episode's expected final
        ``Φ``, and it gives every touch a signal). Off by default: the plain reward is
        the task's.
    observation : str or sequence of str
        Keys of :data:`OBSERVATIONS` the observation carries.
    answers : bool
        Whether actions 5-8 answer (``False``: only touches; the model answers when the
        budget is spent, as a strategy's run does).
    base_dir : str or Path, optional
        Where relative paths of ``sensor``/``layouts`` resolve (default: the protocol's
        folder, else the working folder).
    threads : int or None
        ``torch.set_num_threads`` at construction (default 1: one core per environment,
        so vectorised copies do not oversubscribe; ``None`` leaves it).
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
                 threads: int | None = 1) -> None:
        super().__init__()
        if threads is not None:
            torch.set_num_threads(int(threads))
        spec: RobotRunProtocol | None = None
        base = Path(base_dir) if base_dir is not None else Path.cwd()
        if protocol is not None:
            from protocols import packaged_protocol

            path = Path(protocol)
            if path.suffix not in (".yaml", ".yml") and not path.exists():
                path = packaged_protocol(str(protocol))
            spec = load_robot_protocol(path, list(overrides or []))
            base = Path(base_dir) if base_dir is not None else path.parent
        elif overrides:
            raise TartError("overrides need a protocol")
        self.run_seed = int(seed if seed is not None else (spec.seed if spec else 0))
        self.settings = _settings(model if model is not None else (spec.model if spec else None))
        if self.settings.weights and spec is not None and model is None:
            from robot.model.trunks import is_packaged_trunk

            weights = Path(self.settings.weights)
            if not weights.is_absolute() and not is_packaged_trunk(self.settings.weights):
                self.settings = self.settings.model_copy(update={"weights": str(base / weights)})
        if sensor is None and spec is not None:
            self.sensor = spec.sensor.build(base)
        else:
            self.sensor = _sensor(sensor, base)
        layout_source: Any = layouts
        if layouts is None and spec is not None:
            layout_source = spec.layouts.model_dump(mode="json", exclude_none=True)
        self.layouts = _layouts(layout_source, self.sensor, self.run_seed, base)
        self._by_trial = {layout.trial: layout for layout in self.layouts}
        lo, hi = (budget, budget) if isinstance(budget, int) else (int(budget[0]), int(budget[1]))
        if lo < INITIAL_TOUCHES or hi < lo:
            raise TartError(f"budget {budget!r}: at least {INITIAL_TOUCHES} touches (the initial "
                            "five), and a range low <= high")
        self.budgets = (lo, hi)
        if not touch_cost >= 0:
            raise TartError(f"touch_cost must be >= 0, got {touch_cost!r}")
        self.touch_cost = float(touch_cost)
        self.shaped = bool(shaped)
        keys = (observation,) if isinstance(observation, str) else tuple(observation)
        unknown = [k for k in keys if k not in OBSERVATIONS]
        if unknown or not keys:
            raise TartError(f"observation {unknown[0] if unknown else keys!r}: one or more of "
                            f"{', '.join(OBSERVATIONS)}")
        self.observation_keys = keys
        self.answers = bool(answers)
        self.action_space = spaces.Discrete(ANSWER_OFFSET + 4 if self.answers else ANSWER_OFFSET)
        fields: dict[str, spaces.Space] = {}
        if "image" in keys:
            fields["image"] = spaces.Box(0, 255, IMAGE_SHAPE, dtype=np.uint8)
        if "features" in keys:
            fields["features"] = spaces.Box(-np.inf, np.inf, (self._feature_size(),),
                                            dtype=np.float32)
        if "posterior" in keys:
            fields["posterior"] = spaces.Box(0.0, 1.0, (OBSERVATION_SIZE,), dtype=np.float32)
        fields["platform"] = spaces.Discrete(5)
        fields["touches"] = spaces.Discrete(hi + 1)
        self.observation_space = spaces.Dict(fields)
        self.loop: TrialLoop | None = None
        self.budget = hi
        self.answer: int | None = None
        self.done = False

    # ---------------------------------------------------------------- spaces

    def _feature_size(self) -> int:
        from robot.model.learner import Learner

        learner = Learner(self.settings, 0, background=self.sensor.no_contact_frame)
        with torch.no_grad():
            probe = torch.zeros(2, 3, *self.settings.input_size)
            return int(np.prod(learner.net.features(probe).shape[1:]))

    def _features(self) -> np.ndarray:
        """The trunk's features of the latest touch: the mean over its rotated copies."""
        learner = self.trial.model
        platform = self.trial.touches[-1].platform
        if self.settings.train_layers == "head":  # cached by the last prediction
            cached = learner.ref_h[-1] if platform == 0 else learner.train_h[-1]
            features = cached
        else:  # every layer trains: the current trunk, dropout off (draws nothing random)
            copies = learner.ref_x[-1] if platform == 0 else learner.train_x[-1]
            learner.net.eval()
            with torch.no_grad():
                features = learner.net.features(copies)
        return features.reshape(len(features), -1).mean(dim=0).float().cpu().numpy()

    def _observation(self) -> dict[str, Any]:
        loop = self.trial
        obs: dict[str, Any] = {}
        if "image" in self.observation_keys:
            obs["image"] = np.array(loop.last_reading.image, dtype=np.uint8)  # type: ignore[union-attr]
        if "features" in self.observation_keys:
            obs["features"] = self._features()
        platform = loop.touches[-1].platform
        if "posterior" in self.observation_keys:
            obs["posterior"] = policy_observation(loop.probs, loop.touch_counts,
                                                  platform=platform)["posterior"]
        obs["platform"] = int(platform)
        obs["touches"] = min(loop.n_touches, self.budgets[1])
        return obs

    def _potential(self) -> float:
        return float(self.trial.posterior[self.trial.layout.match_position - 1])

    def _info(self) -> dict[str, Any]:
        loop = self.trial
        info: dict[str, Any] = {"posterior": loop.posterior.copy(), "probs": loop.probs.copy(),
                                "prediction": loop.prediction, "touches": loop.n_touches,
                                "budget": self.budget, "trial": loop.layout.trial,
                                "strategy_seed": loop.seeds.strategy}
        if self.done:
            response = self.response
            info.update(response=response,
                        correct=int(response == loop.layout.match_position),
                        match_position=loop.layout.match_position)
        return info

    # ---------------------------------------------------------------- episodes

    @property
    def trial(self) -> TrialLoop:
        """The episode's trial loop (after :meth:`reset`)."""
        if self.loop is None:
            raise RuntimeError("no episode yet (call reset())")
        return self.loop

    @property
    def response(self) -> int:
        """The episode's answer: the agent's, or the model's when the agent gave none."""
        return self.answer if self.answer is not None else self.trial.prediction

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
        options = dict(options or {})
        rng = self.np_random
        if "trial" in options:
            trial = int(options["trial"])
            if trial not in self._by_trial:
                raise TartError(f"options trial={trial}: no such layout (trials "
                                f"{min(self._by_trial)}-{max(self._by_trial)})")
            layout = self._by_trial[trial]
            key = layout.design_trial if layout.design_trial is not None else layout.trial
            seeds = trial_seeds(self.run_seed, int(options.get("repetition", 0)), None, key)
        else:
            layout = self.layouts[int(rng.integers(len(self.layouts)))]
            seeds = TrialSeeds(*(int(s) for s in rng.integers(0, 2**32, size=4,
                                                               dtype=np.uint64)))
        lo, hi = self.budgets
        budget = int(options.get("budget", rng.integers(lo, hi + 1) if hi > lo else lo))
        if not lo <= budget <= hi:
            raise TartError(f"options budget={budget}: outside the environment's {lo}-{hi}")
        self.budget = budget
        self.answer = None
        self.done = False
        self.loop = TrialLoop(layout, settings=self.settings, sensor=self.sensor, seeds=seeds)
        self.loop.start()
        return self._observation(), self._info()

    def step(self, action: int) -> tuple[dict[str, Any], float, bool, bool, dict[str, Any]]:
        """Touch a platform (0-4) or answer a comparison (5-8 → 1-4).

        Returns
        -------
        (dict, float, bool, bool, dict)
            Observation, reward, terminated, truncated (always ``False``), info.
        """
        if self.loop is None or self.done:
            raise RuntimeError("call reset() before step() (the episode has ended)")
        action = int(action)
        if not self.action_space.contains(action):
            raise ValueError(f"action {action} is not in {self.action_space}")
        reward = 0.0
        if action >= ANSWER_OFFSET:
            self.answer = action - ANSWER_OFFSET + 1
            self.done = True
        elif self.loop.n_touches >= self.budget:  # budget 5: nothing left to touch
            self.done = True
        else:
            before = self._potential()
            self.loop.step(action)
            reward -= self.touch_cost
            if self.shaped:
                reward += self._potential() - before
            self.done = self.loop.n_touches >= self.budget
        if self.done:
            reward += float(self.response == self.loop.layout.match_position)
        return self._observation(), reward, self.done, False, self._info()

    def outcome(self, *, agent: str, strategy: str, strategy_label: str | None = None,
                matched_to: str | None = None) -> TrialOutcome:
        """The episode's records (``tart robot run``'s tables), at the touches made.

        An agent's own answer replaces the model's in the trial record. A round's
        ``compute_s`` is the model update and prediction (the agent's decision time is
        the agent's, outside the environment).

        Parameters
        ----------
        agent : str
            The run label (agent and session of the records).
        strategy : str
            The records' ``strategy`` column.
        strategy_label : str, optional
            What names the trajectory (default: ``strategy``).
        matched_to : str, optional
            The participant a matched run copies.

        Returns
        -------
        TrialOutcome
        """
        if self.loop is None:
            raise RuntimeError("no episode yet (call reset())")
        outcome = trial_outcome(self.loop, agent=agent, budget=self.loop.n_touches,
                                strategy=strategy, strategy_label=strategy_label or strategy,
                                matched_to=matched_to)
        if self.answer is not None and self.answer != outcome.trial.response:
            import dataclasses

            outcome.trial = dataclasses.replace(
                outcome.trial, response=self.answer,
                correct=int(self.answer == self.loop.layout.match_position))
        return outcome

    def close(self) -> None:
        """Release the sensor."""
        self.sensor.close()
