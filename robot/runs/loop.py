"""The trial loop, one step at a time: what :func:`robot.runs.trial.run_trial` and the
Gymnasium environment (:mod:`robot.gym.env`) both drive.

A :class:`TrialLoop` holds one trial in progress: the learner, the touches so far
and the predictions after each round. :meth:`TrialLoop.start` does the initial
phase (objects 0-4 once each, ``epochs_initial`` epochs, round 0's prediction);
:meth:`TrialLoop.step` does one round (touch the chosen platform, train
``epochs_per_round`` more epochs, predict). Who chooses the platform is not the
loop's business: a strategy (``run_trial``) or an agent acting in the environment.
:func:`robot.runs.trial.trial_outcome` cuts its records at a budget (a smaller
budget is a prefix of the same trajectory).

The random streams are drawn in the same order as they always were (poses from
``seeds.pose``, the learner from ``seeds.learner``, the sensor's noise from
``seeds.sensor``), so the records of a trial are the same, digit for digit,
whichever driver chose the same platforms (``tests/robot/test_records_unchanged.py``).

Examples
--------
>>> from robot.core.seeds import trial_seeds
>>> layout = Layout(1, "A", ("A", "B", "C", "D"), 1)
>>> loop = TrialLoop(layout, settings=LearnerSettings(), sensor=None,  # doctest: +SKIP
...                  seeds=trial_seeds(0, 0, None, 1))
>>> loop.start(); loop.step(2); loop.n_touches  # doctest: +SKIP
6
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np

from protocols import RoundRecord
from protocols.records import OBJECTS
from robot.arm.interface import Arm, NoArm
from robot.core.budget import INITIAL_TOUCHES
from robot.core.seeds import TrialSeeds
from robot.model.learner import Learner, LearnerSettings, make_learner
from robot.sensors.interface import PoseLimits, Sensor, TactileReading, sample_pose
from robot.strategies import mean_entropy

__all__ = ["Layout", "RoundState", "TouchEvent", "TrialLoop", "round_record"]


@dataclass(frozen=True)
class Layout:
    """One trial's layout: the reference fabric, the four comparisons, the match."""

    trial: int
    reference: str
    comparisons: tuple[str, str, str, str]
    match_position: int
    design_trial: int | None = None

    def fabric(self, platform: int) -> str:
        return self.reference if platform == 0 else self.comparisons[platform - 1]


@dataclass(frozen=True)
class TouchEvent:
    """One touch as the loop saw it.

    ``force_n`` .. ``depth_mm`` are what a hardware arm measured (the reading's
    metadata), ``None`` for synthetic and replay touches.
    """

    platform: int
    onset: float
    duration: float
    force_n: float | None = None
    peak_force_n: float | None = None
    force_threshold_n: float | None = None
    depth_mm: float | None = None


@dataclass(frozen=True)
class RoundState:
    """One round: the platform touched (``None`` for round 0), the MC-dropout probabilities
    after it (``[n_mc, n_ref, 4]``) and its decision latency in seconds."""

    touched: int | None
    probs: np.ndarray
    compute_s: float


def round_record(agent: str, layout: Layout, round_index: int, state: RoundState) -> RoundRecord:
    """The rounds.tsv row of one round (``var_i``: the Variance score of platform ``i``)."""
    probs = state.probs
    mean = probs.mean(axis=(0, 1))
    mean = mean / mean.sum()
    variance = probs.var(axis=0).mean(axis=0)
    prediction = int(np.argmax(mean)) + 1
    return RoundRecord(
        agent=agent, trial=layout.trial, round=round_index,
        n_touches=INITIAL_TOUCHES + round_index, touched=state.touched, prediction=prediction,
        p_1=float(mean[0]), p_2=float(mean[1]), p_3=float(mean[2]), p_4=float(mean[3]),
        var_1=float(variance[0]), var_2=float(variance[1]),
        var_3=float(variance[2]), var_4=float(variance[3]),
        entropy=mean_entropy(probs), correct=int(prediction == layout.match_position),
        compute_s=float(state.compute_s),
    )


class TrialLoop:
    """One robot trial in progress, advanced one touch at a time.

    Parameters
    ----------
    layout : Layout
        The trial's fabrics.
    settings : LearnerSettings
        The learner's settings.
    sensor : Sensor
        The tactile data source (reset with ``seeds.sensor`` by :meth:`start`).
    seeds : TrialSeeds
        The trial's seeds (:func:`robot.core.seeds.trial_seeds`).
    arm : Arm, optional
        Moves and presses (default :class:`~robot.arm.interface.NoArm`).
    pose_limits : PoseLimits, optional
        Ranges of the touch poses.

    Attributes
    ----------
    rounds : list of RoundState
        Round 0 (after :meth:`start`) and one per :meth:`step`.
    touches : list of TouchEvent
        Every touch so far, the initial five first.
    last_reading : TactileReading or None
        The reading of the latest touch.
    """

    def __init__(self, layout: Layout, *, settings: LearnerSettings, sensor: Sensor,
                 seeds: TrialSeeds, arm: Arm | None = None,
                 pose_limits: PoseLimits | None = None) -> None:
        self.layout = layout
        self.settings = settings
        self.sensor = sensor
        self.seeds = seeds
        self.arm = arm or NoArm()
        self.pose_limits = pose_limits
        self.rounds: list[RoundState] = []
        self.touches: list[TouchEvent] = []
        self.last_reading: TactileReading | None = None
        self.learner: Learner | None = None
        self._clock = 0.0
        self._pose_rng: np.random.Generator | None = None

    # ---------------------------------------------------------------- state

    @property
    def started(self) -> bool:
        """Whether :meth:`start` has run."""
        return bool(self.rounds)

    @property
    def model(self) -> Learner:
        """The trial's learner (after :meth:`start`)."""
        if self.learner is None:
            raise RuntimeError("the trial has not started (call start())")
        return self.learner

    @property
    def probs(self) -> np.ndarray:
        """The latest MC-dropout probabilities of the reference, ``[n_mc, n_ref, 4]``."""
        if not self.rounds:
            raise RuntimeError("the trial has not started (call start())")
        return self.rounds[-1].probs

    @property
    def posterior(self) -> np.ndarray:
        """The latest match posterior ``p(i)`` of comparisons 1-4 (``[4]``, sums to 1)."""
        mean = self.probs.mean(axis=(0, 1))
        return mean / mean.sum()

    @property
    def prediction(self) -> int:
        """The model's answer now: the comparison (1-4) of the highest posterior."""
        return int(np.argmax(self.posterior)) + 1

    @property
    def n_touches(self) -> int:
        """Touches so far, the initial five included."""
        return len(self.touches)

    @property
    def touch_counts(self) -> np.ndarray:
        """Touches of each object 0-4 so far (``[5]`` int)."""
        counts = np.zeros(len(OBJECTS), dtype=np.int64)
        for event in self.touches:
            counts[event.platform] += 1
        return counts

    # ---------------------------------------------------------------- driving

    def _touch(self, platform: int) -> None:
        if self._pose_rng is None:  # pragma: no cover - start() sets it
            raise RuntimeError("the trial has not started (call start())")
        pose = sample_pose(self._pose_rng, self.pose_limits, platform=platform)
        fabric = self.layout.fabric(platform)
        reading, duration = self.arm.touch(platform, pose, lambda: self.sensor.touch(fabric, pose))
        self.model.observe(platform, reading.image)
        pressed = [reading.metadata.get(k) if reading.metadata.get("arm") else None
                   for k in ("force_n", "peak_force_n", "force_threshold_n", "depth_mm")]
        self.touches.append(TouchEvent(platform, self._clock, float(duration), *pressed))
        self._clock += float(duration)
        self.last_reading = reading

    def start(self) -> np.ndarray:
        """The initial phase: touch objects 0-4 once each, train, predict (round 0).

        Returns
        -------
        numpy.ndarray
            Round 0's probabilities, ``[n_mc, n_ref, 4]``.
        """
        if self.rounds:
            raise RuntimeError("the trial has already started")
        self._pose_rng = self.seeds.pose_rng()
        self.sensor.reset(seed=self.seeds.sensor)
        self.learner = make_learner(self.settings, self.seeds.learner,
                                    background=self.sensor.no_contact_frame)
        for platform in OBJECTS:
            self._touch(platform)
        started = time.perf_counter()
        self.learner.update(self.settings.epochs_initial)
        probs = self.learner.predict()
        self.rounds.append(RoundState(None, probs, time.perf_counter() - started))
        return probs

    def step(self, platform: int, *, decision_s: float = 0.0) -> np.ndarray:
        """One round: touch ``platform`` (0 = a new reference sample, 1-4 = a comparison),
        train ``epochs_per_round`` more epochs and predict.

        Parameters
        ----------
        platform : int
            The object to touch, 0-4.
        decision_s : float
            Seconds the chooser took, added to the round's ``compute_s``.

        Returns
        -------
        numpy.ndarray
            The new probabilities, ``[n_mc, n_ref, 4]``.
        """
        if not self.rounds:
            raise RuntimeError("the trial has not started (call start())")
        if platform not in OBJECTS:
            raise ValueError(f"platform must be 0-4, got {platform!r}")
        self._touch(int(platform))
        resumed = time.perf_counter()
        self.model.update(self.settings.epochs_per_round)
        probs = self.model.predict()
        self.rounds.append(RoundState(int(platform), probs,
                                      decision_s + (time.perf_counter() - resumed)))
        return probs
