"""The core both environment faces drive: one trial of the four-comparison task at a time.

:class:`FabricMatchTask` holds what ``tart/FabricMatch-v0`` (:mod:`robot.gym.env`, plain
Gymnasium, an answer action) and ``tart/ActiveFabricMatch-v0`` (:mod:`robot.gym.active`,
ap_gym, a prediction every step) share: the backends (sensor, learner settings, layouts)
read from a protocol or given, the run seed, the budget, the episode's
:class:`robot.runs.loop.TrialLoop`, and the observation and info built from it. A face
adds only what its API asks: its action space, its reward and when its episode ends.
So the same seed and the same touches give the same trial through either face, and
both are the trial ``tart robot run`` plays (``options={"trial": t}``).

Episodes: :meth:`FabricMatchTask.begin` draws the layout, the budget (when ``budget``
is a range) and the trial's seeds from the face's generator, so the same
``reset(seed=s)`` replays the same episode; ``options={"trial": t}`` plays layout
``t`` with the seeds ``tart robot run`` gives it (:func:`robot.core.seeds.trial_seeds`
of the run seed, ``options["repetition"]`` (default 0) and the design trial).

Observation (a ``Dict``): ``image`` (the touched image, uint8 240 x 320 x 3), or
``features`` (the trunk's features of that touch, float32, the mean over its rotated
copies), or ``posterior`` (:func:`robot.strategies.policy.policy_observation`: the match
posterior, its MC spread and the touch counts, float32 ``[13]``), chosen by
``observation`` (one key or several); always ``platform`` (the object touched last,
``Discrete(5)``) and ``touches`` (touches so far, ``Discrete(max budget + 1)``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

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

__all__ = ["OBSERVATIONS", "FabricMatchTask", "TaskViews"]

OBSERVATIONS = ("image", "features", "posterior")
"""What an observation may carry besides ``platform`` and ``touches``."""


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


class TaskViews:
    """What an environment built on a :class:`FabricMatchTask` (its ``task``) shows of it."""

    task: FabricMatchTask

    @property
    def layouts(self) -> list[Layout]:
        """The layouts episodes draw from (``options={"trial": t}`` picks one)."""
        return self.task.layouts

    @property
    def trial(self) -> TrialLoop:
        """The episode's trial loop (after :meth:`reset`)."""
        return self.task.trial


class FabricMatchTask:
    """The backends, layouts, seeds and budget of the task, and its trial in progress.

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
    observation : str or sequence of str
        Keys of :data:`OBSERVATIONS` the observation carries.
    base_dir : str or Path, optional
        Where relative paths of ``sensor``/``layouts`` resolve (default: the protocol's
        folder, else the working folder).
    threads : int or None
        ``torch.set_num_threads`` at construction (default 1: one core per environment,
        so vectorised copies do not oversubscribe; ``None`` leaves it).
    probs_info : bool
        Whether the info carries ``probs`` (what a strategy scores). Its shape grows with
        the reference touches, so Gymnasium's ``SyncVectorEnv``/``AsyncVectorEnv``, which
        stack every info key into one array, fail once copies differ: pass ``False``
        there (the ap_gym vector version stacks them itself).

    Examples
    --------
    >>> task = FabricMatchTask(budget=(6, 9), observation="posterior")  # doctest: +SKIP
    >>> task.begin(np.random.default_rng(0), {"trial": 1}); task.touch(2)  # doctest: +SKIP
    >>> task.trial.n_touches, task.spent  # doctest: +SKIP
    (6, False)
    """

    def __init__(self, *, protocol: str | Path | None = None,
                 overrides: Sequence[str] | None = None,
                 sensor: Sensor | Mapping[str, Any] | str | None = None,
                 model: LearnerSettings | Mapping[str, Any] | None = None,
                 layouts: Sequence[Layout] | Mapping[str, Any] | None = None,
                 seed: int | None = None, budget: int | tuple[int, int] = 15,
                 observation: str | Sequence[str] = "image",
                 base_dir: str | Path | None = None,
                 threads: int | None = 1, probs_info: bool = True) -> None:
        self.probs_info = bool(probs_info)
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
        keys = (observation,) if isinstance(observation, str) else tuple(observation)
        unknown = [k for k in keys if k not in OBSERVATIONS]
        if unknown or not keys:
            raise TartError(f"observation {unknown[0] if unknown else keys!r}: one or more of "
                            f"{', '.join(OBSERVATIONS)}")
        self.observation_keys = keys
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

    # ---------------------------------------------------------------- state

    @property
    def trial(self) -> TrialLoop:
        """The episode's trial loop (after :meth:`begin`)."""
        if self.loop is None:
            raise RuntimeError("no episode yet (call reset())")
        return self.loop

    @property
    def spent(self) -> bool:
        """Whether the episode's budget is spent (no touch is left)."""
        return self.trial.n_touches >= self.budget

    @property
    def match_index(self) -> int:
        """The true match as a class index, 0-3 (comparison 1-4)."""
        return self.trial.layout.match_position - 1

    def match_posterior(self) -> float:
        """The learner's posterior of the true match now (the shaping potential)."""
        return float(self.trial.posterior[self.match_index])

    # ---------------------------------------------------------------- episodes

    def begin(self, rng: np.random.Generator, options: Mapping[str, Any] | None = None) -> None:
        """Pick a layout, the budget and the trial's seeds, and do the initial phase.

        Parameters
        ----------
        rng : numpy.random.Generator
            The face's generator (``np_random``, reseeded by ``reset(seed=...)``).
        options : mapping, optional
            ``trial``: play that layout with ``tart robot run``'s seeds;
            ``repetition``: which repetition's seeds (default 0); ``budget``: this
            episode's budget.
        """
        options = dict(options or {})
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
        self.loop = TrialLoop(layout, settings=self.settings, sensor=self.sensor, seeds=seeds)
        self.loop.start()

    def touch(self, platform: int) -> None:
        """Touch ``platform`` (0: a new reference sample, 1-4: a comparison); the learner
        trains and predicts again."""
        if self.spent:
            raise RuntimeError(f"the budget ({self.budget} touches) is spent")
        self.trial.step(int(platform))

    # ---------------------------------------------------------------- what a face returns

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

    def observation(self) -> dict[str, Any]:
        """The observation now (see the module)."""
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

    def info(self, prediction_key: str = "prediction") -> dict[str, Any]:
        """``posterior`` [4], ``probs`` [n_mc, n_ref, 4] (unless ``probs_info=False``), the
        model's answer now (under ``prediction_key``), ``touches``, ``budget``, ``trial``,
        ``strategy_seed``."""
        loop = self.trial
        info: dict[str, Any] = {"posterior": loop.posterior.copy()}
        if self.probs_info:
            info["probs"] = loop.probs.copy()
        info.update({prediction_key: loop.prediction, "touches": loop.n_touches,
                     "budget": self.budget, "trial": loop.layout.trial,
                     "strategy_seed": loop.seeds.strategy})
        return info

    def outcome(self, *, agent: str, strategy: str, strategy_label: str | None = None,
                matched_to: str | None = None, answer: int | None = None) -> TrialOutcome:
        """The episode's records (``tart robot run``'s tables), at the touches made.

        An agent's own ``answer`` (1-4) replaces the model's in the trial record. A
        round's ``compute_s`` is the model update and prediction (the agent's decision
        time is the agent's, outside the environment).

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
        answer : int, optional
            The agent's answer, when it gave one.

        Returns
        -------
        TrialOutcome
        """
        loop = self.trial
        outcome = trial_outcome(loop, agent=agent, budget=loop.n_touches, strategy=strategy,
                                strategy_label=strategy_label or strategy,
                                matched_to=matched_to)
        if answer is not None and answer != outcome.trial.response:
            outcome.trial = dataclasses.replace(
                outcome.trial, response=int(answer),
                correct=int(answer == loop.layout.match_position))
        return outcome

    def close(self) -> None:
        """Release the sensor."""
        self.sensor.close()
