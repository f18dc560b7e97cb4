"""The Franka Panda (or FR3) behind the :class:`~robot.arm.interface.Arm` interface, through franky.

One touch of platform ``p`` at a :class:`~robot.sensors.interface.TouchPose` is planned
(:func:`plan_touch`) as six Cartesian motions in the robot's base frame:

1. ``travel`` — to the platform's x, y (plus the pose's offset) at the *safe
   height* (the highest hover height of all platforms);
2. ``hover`` — down to ``hover_height`` above the platform's calibrated contact;
3. ``rotate`` — turn the sensor about the vertical axis by the pose's yaw,
   scaled into ±θ (``max_yaw_deg``): ``yaw = pose.yaw_deg / 180 * θ``;
4. ``approach`` — at the press dynamics down to ``approach_mm`` above the
   calibrated contact (guarded by the same force reaction as the descent, in
   case the surface is higher than calibrated);
5. ``descend`` — at ``press_speed_mm_s`` over the last millimetres towards
   ``max_press_mm`` below the contact, stopped by a franky ``Reaction`` on
   ``Measure.FORCE_Z > threshold`` (the force threshold is sampled:
   ``pose.depth_mm`` in [0.2, 0.8] maps linearly onto ``force_range_n``); the
   arm holds the depth it reached, dwells ``dwell_s`` and captures;
6. ``lift`` — straight up to the safe height. Every lift is checked: one that
   returns more than 1 mm short of the safe height (a motion the controller
   ended early) is recovered and tried again from where the arm stopped, and a
   second short lift aborts the touch.

Every motion is checked before anything moves (:func:`check_motions`): its
target inside the calibration's workspace box, its force threshold positive and
at most ``max_force_n``, its dynamics factor in (0, ``max_dynamics_factor``],
its yaw within ±θ. A violation is an :class:`~robot.core.errors.ArmLimitError` and
the arm does not move. The robot's own collision reflex is set to
``max_force_n`` as well, so the hardware stops a press the planner got wrong.

A reflex error during a touch (franky ``ControlException``) or a descent that
ends without reaching its force threshold is recovered
(``recover_from_errors``), the arm is lifted, and the touch is tried once more;
a second failure raises :class:`~robot.core.errors.TouchAbortedError` and the run stops
with the trial marked aborted (see :func:`robot.execution.driver.execute`). A sensor failure
while pressed lifts the arm and aborts the same way, without a retry.

The force is watched from the reaction to the capture (the force when the
reaction fired, through its callback, then a state read every few
milliseconds from the end of the stop while the gel is held; before the
reaction the force is under the threshold by definition): the touch's reading
carries the force at capture (``force_n``: the mean of the reads just before
and just after ``capture``), the peak force (``peak_force_n``) and the depth of
the TCP below the calibrated contact at capture (``depth_mm``). A peak over
``max_force_n`` is a fault, not a retry: the arm lifts and the touch raises
:class:`~robot.core.errors.TouchAbortedError` (the trial is marked aborted). A reflex
error while pressed past ``max_force_n`` is the same fault.

The slow descent trades press time for overshoot: the reaction stops the arm
within a control cycle, but the arm travels on for its stopping distance and
the gel's force rises with every millimetre of it. ``press_speed_mm_s`` (2 mm/s
by default) sets that trade-off; ``approach_mm`` (2 mm) is how much calibration
error the slow part absorbs. ``press_speed_mm_s=None`` descends at
``press_dynamics_factor`` all the way from the hover height (the press before
issue 14; ``benchmarks/bench_press.py`` compares the two).

The reported duration is measured on the wall clock, from the start of the
travel to the end of the lift.

Examples
--------
>>> from robot.arm.calibration import calibrate_from_poses
>>> cal = calibrate_from_poses([((0.4, -0.2 + 0.1 * i, 0.1), (1.0, 0, 0, 0)) for i in range(5)])
>>> plan = plan_touch(cal, 2, TouchPose(yaw_deg=90.0, depth_mm=0.8))
>>> [(m.name, m.position[2], m.yaw_deg) for m in plan]  # doctest: +NORMALIZE_WHITESPACE
[('travel', 0.13, 0.0), ('hover', 0.13, 0.0), ('rotate', 0.13, 15.0),
 ('approach', 0.102, 15.0), ('descend', 0.092, 15.0), ('lift', 0.13, 15.0)]
>>> plan[4].force_n, plan[4].speed_mm_s
(8.0, 2.0)
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

from pydantic import Field, model_validator

from robot.arm.calibration import Calibration, load_calibration
from robot.arm.interface import Arm, ArmSettings, TouchSettings, register_arm
from robot.core.errors import ArmError, ArmLimitError, SensorError, TouchAbortedError
from robot.sensors.interface import TactileReading, TouchPose

__all__ = ["FrankaArm", "FrankaSettings", "PlannedMotion", "TouchSettings", "check_motions",
           "force_threshold", "franky_module", "plan_touch", "yaw_quaternion"]

DEPTH_RANGE_MM = (0.2, 0.8)
"""The press depths of :class:`robot.sensors.interface.PoseLimits`, mapped onto the force range."""


@dataclass(frozen=True)
class PlannedMotion:
    """One Cartesian motion of a touch (base frame, metres, degrees)."""

    name: str
    platform: int
    position: tuple[float, float, float]
    yaw_deg: float
    dynamics_factor: float
    force_n: float | None = None
    speed_mm_s: float | None = None

    def describe(self) -> str:
        x, y, z = self.position
        text = (f"platform {self.platform} {self.name:<8} to x={x:+.4f} y={y:+.4f} z={z:+.4f} m "
                f"yaw={self.yaw_deg:+6.1f} deg dynamics={self.dynamics_factor:.3f}")
        if self.speed_mm_s is not None:
            text += f" at {self.speed_mm_s:g} mm/s"
        if self.force_n is not None:
            text += f" until Fz > {self.force_n:.2f} N"
        return text


def force_threshold(pose: TouchPose, settings: TouchSettings) -> float:
    """The contact force (N) that ends the descent: ``pose.depth_mm`` mapped onto the range.

    Examples
    --------
    >>> force_threshold(TouchPose(depth_mm=0.5), TouchSettings(force_range_n=(2.0, 6.0)))
    4.0
    """
    low, high = DEPTH_RANGE_MM
    fraction = min(1.0, max(0.0, (pose.depth_mm - low) / (high - low)))
    f_low, f_high = settings.force_range_n
    return round(f_low + fraction * (f_high - f_low), 9)


def plan_touch(calibration: Calibration, platform: int, pose: TouchPose,
               settings: TouchSettings | None = None) -> list[PlannedMotion]:
    """The six motions of one touch (see the module docstring); nothing is checked here."""
    settings = settings or TouchSettings()
    if platform not in range(5):
        raise ArmLimitError(f"platform must be 0-4, got {platform!r}")
    x, y, z = calibration.surface(platform)
    x, y = round(x + pose.x_mm / 1000.0, 9), round(y + pose.y_mm / 1000.0, 9)
    hover_z = round(z + calibration.hover_height, 9)
    safe_z = calibration.safe_height
    yaw = round(pose.yaw_deg / 180.0 * settings.max_yaw_deg, 9)
    press_z = round(z - settings.max_press_mm / 1000.0, 9)
    slow = settings.press_speed_mm_s is not None
    approach_z = round(min(hover_z, z + settings.approach_mm / 1000.0), 9) if slow else hover_z
    travel, press = settings.dynamics_factor, settings.press_dynamics_factor
    threshold = force_threshold(pose, settings)
    return [
        PlannedMotion("travel", platform, (x, y, safe_z), 0.0, travel),
        PlannedMotion("hover", platform, (x, y, hover_z), 0.0, travel),
        PlannedMotion("rotate", platform, (x, y, hover_z), yaw, travel),
        PlannedMotion("approach", platform, (x, y, approach_z), yaw, press, threshold),
        PlannedMotion("descend", platform, (x, y, press_z), yaw, press, threshold,
                      settings.press_speed_mm_s),
        PlannedMotion("lift", platform, (x, y, safe_z), yaw, travel),
    ]


def check_motions(motions: list[PlannedMotion], calibration: Calibration,
                  settings: TouchSettings) -> None:
    """Refuse (before any motion) a plan that breaks a limit.

    Raises
    ------
    ArmLimitError
        Naming the platform, the motion and the limit.
    """
    for m in motions:
        where = f"platform {m.platform}, motion {m.name!r}"
        problem = calibration.workspace.violation(m.position)
        if problem:
            raise ArmLimitError(f"{where}: refused, target {problem} (nothing moved)")
        if not 0 < m.dynamics_factor <= settings.max_dynamics_factor:
            raise ArmLimitError(f"{where}: refused, dynamics factor {m.dynamics_factor} is not "
                                f"in (0, {settings.max_dynamics_factor}] (nothing moved)")
        if abs(m.yaw_deg) > settings.max_yaw_deg + 1e-9:
            raise ArmLimitError(f"{where}: refused, yaw {m.yaw_deg:.1f} deg beyond "
                                f"±{settings.max_yaw_deg} deg (nothing moved)")
        if m.force_n is not None and not 0 < m.force_n <= settings.max_force_n:
            raise ArmLimitError(f"{where}: refused, force threshold {m.force_n} N is not in "
                                f"(0, {settings.max_force_n}] N (nothing moved)")


def yaw_quaternion(quaternion: tuple[float, float, float, float],
                   yaw_deg: float) -> tuple[float, float, float, float]:
    """``quaternion`` (x, y, z, w) turned by ``yaw_deg`` about the base frame's z axis.

    Examples
    --------
    >>> tuple(round(v, 6) for v in yaw_quaternion((0.0, 0.0, 0.0, 1.0), 90.0))
    (0.0, 0.0, 0.707107, 0.707107)
    """
    half = math.radians(yaw_deg) / 2.0
    # r = (0, 0, sin, cos) applied on the left: r * q
    rz, rw = math.sin(half), math.cos(half)
    x, y, z, w = quaternion
    return (rw * x - rz * y, rw * y + rz * x, rw * z + rz * w, rw * w - rz * z)


def franky_module() -> Any:
    """The imported ``franky`` package, or an :class:`ArmError` saying how to install it."""
    try:
        import franky
    except ImportError:
        raise ArmError("the Franka arm needs franky: pip install 'tart-suite[robot]'") from None
    return franky


SAFE_HEIGHT_TOLERANCE_M = 0.001
"""How far under the safe height a finished lift may stop (m)."""


class _MissedContactError(Exception):
    pass


class _ForceLimitError(Exception):
    pass


@dataclass
class _Attempt:
    log: list[dict[str, Any]] = field(default_factory=list)
    force_at_stop: float | None = None
    peak_force: float | None = None

    def saw(self, force: float) -> None:
        """Keep the largest contact force seen so far."""
        if self.peak_force is None or force > self.peak_force:
            self.peak_force = force


class FrankaArm(Arm):
    """A Franka arm driven through franky (see the module docstring).

    Parameters
    ----------
    calibration
        A :class:`~robot.arm.calibration.Calibration` or the path of its file.
    host
        The robot's (or franky-sim's) address; default: the calibration's ``robot``.
    settings
        Touch settings and limits.
    dry_run
        Plan, check and print the motions, never connect or move.
    robot
        An already connected ``franky.Robot`` to use instead of connecting.
    echo
        Where a dry run prints (default ``print``).
    realtime
        Ask for a real-time kernel (``RealtimeConfig.Enforce``); off by default.
    """

    def __init__(self, calibration: Calibration | str | Path, *, host: str | None = None,
                 settings: TouchSettings | None = None, dry_run: bool = False,
                 robot: Any = None, echo: Callable[[str], None] = print,
                 realtime: bool = False):
        self.calibration = (calibration if isinstance(calibration, Calibration)
                            else load_calibration(calibration))
        self.settings = settings or TouchSettings()
        self.host = host or self.calibration.robot
        self.dry_run = dry_run
        self.echo = echo
        self.realtime = realtime
        self.log: list[dict[str, Any]] = []
        self._moved = False
        self._robot = robot
        self._quaternion = {p: tuple(self.calibration.platforms[p].quaternion) for p in range(5)}
        if robot is not None:
            self._configure(robot)

    # ------------------------------------------------------------------ connection

    @property
    def robot(self) -> Any:
        """The connected ``franky.Robot`` (connects on first use)."""
        if self.dry_run:
            raise ArmError("a dry run does not connect to the robot")
        if self._robot is None:
            franky = franky_module()
            if not self.host:
                raise ArmError("no robot host: pass --host or calibrate with one")
            config = franky.RealtimeConfig.Enforce if self.realtime else \
                franky.RealtimeConfig.Ignore
            try:
                robot = franky.Robot(self.host, realtime_config=config)
            except Exception as exc:
                raise ArmError(f"cannot connect to the robot at {self.host}: {exc}") from None
            self._configure(robot)
            self._robot = robot
        return self._robot

    def _configure(self, robot: Any) -> None:
        force = self.settings.max_force_n
        try:
            robot.recover_from_errors()
            robot.relative_dynamics_factor = self.settings.max_dynamics_factor
            # torques: libfranka's example thresholds; forces: the hard limit on x, y, z
            robot.set_collision_behavior([20.0, 20.0, 18.0, 18.0, 16.0, 14.0, 12.0],
                                         [force, force, force, 25.0, 25.0, 25.0])
        except Exception as exc:
            raise ArmError(f"cannot configure the robot at {self.host}: {exc}") from None

    def position(self) -> tuple[float, float, float]:
        """The end effector's current position (base frame, m)."""
        t = self.robot.current_cartesian_state.pose.end_effector_pose.translation
        return (float(t[0]), float(t[1]), float(t[2]))

    # ------------------------------------------------------------------ motions

    def _force(self) -> float:
        """The current external force along z (N; positive: the surface pushes the gel up)."""
        return float(self.robot.state.O_F_ext_hat_K[2])

    def _dynamics(self, motion: PlannedMotion) -> Any:
        """The franky dynamics factor of a motion: a velocity cap for the slow descent."""
        franky = franky_module()
        factor = motion.dynamics_factor / self.settings.max_dynamics_factor
        if motion.speed_mm_s is None:
            return factor
        limit = float(self.robot.translation_velocity_limit.get())  # m/s, before the factors
        velocity = motion.speed_mm_s / 1000.0 / (limit * self.settings.max_dynamics_factor)
        return franky.RelativeDynamicsFactor(min(factor, velocity), factor, factor)

    def _move(self, motion: PlannedMotion, attempt: _Attempt) -> None:
        franky = franky_module()
        quaternion = yaw_quaternion(self._quaternion[motion.platform], motion.yaw_deg)
        target = franky.Affine(list(motion.position), list(quaternion))
        cartesian = franky.CartesianMotion(target, franky.ReferenceType.Absolute,
                                           relative_dynamics_factor=self._dynamics(motion))
        fired = threading.Event()
        if motion.force_n is not None:
            reaction = franky.Reaction(motion.force_n < franky.Measure.FORCE_Z,
                                       franky.CartesianStopMotion())

            def on_contact(state: Any, rel: Any, abs_: Any) -> None:
                attempt.force_at_stop = float(state.O_F_ext_hat_K[2])
                attempt.saw(attempt.force_at_stop)
                fired.set()

            # (no callback on every control step: a thousand Python calls a second compete
            # for the interpreter with this one, and on a loaded machine it then came late)
            reaction.register_callback(on_contact)
            cartesian.add_reaction(reaction)
        started = time.perf_counter()
        self._moved = True
        if motion.force_n is None:
            self.robot.move(cartesian)
        else:
            # watch the force while the press runs, the stop's deceleration included: the
            # peak comes before the motion ends, so reads after it would miss it (a recorded
            # peak 4 % under the simulator's own maximum). Reads from this thread, a few ms
            # apart, leave the control loop alone (no Python call on every control step).
            self.robot.move(cartesian, asynchronous=True)
            while not self.robot.join_motion(timeout=0.002):
                attempt.saw(self._force())
        reached = self.position()
        entry = {"platform": motion.platform, "motion": motion.name,
                 "target": motion.position, "reached": reached, "yaw_deg": motion.yaw_deg,
                 "seconds": time.perf_counter() - started}
        if motion.force_n is not None:
            force = self._force()
            attempt.saw(force)
            # the reaction fired if the force is over its threshold now; if not (the gel
            # relaxed a little, or a descent that missed), give its callback, which runs off
            # the control thread, time to land
            contact = fired.is_set() or force > motion.force_n
            if not contact and motion.name == "descend":
                contact = fired.wait(1.0)
            entry.update(force_threshold_n=motion.force_n, force_n=force, contact=contact)
            attempt.log.append(entry)
            self._check_peak(motion, attempt)
            if motion.name == "descend" and not contact and force < motion.force_n:
                raise _MissedContactError(f"no contact: the descent reached z = {reached[2]:.4f} m "
                                          f"with Fz = {force:.2f} N < {motion.force_n:.2f} N")
            return
        attempt.log.append(entry)

    def _check_peak(self, motion: PlannedMotion, attempt: _Attempt) -> None:
        """A peak force over the hard limit is a fault (raised, never retried)."""
        limit = self.settings.max_force_n
        if attempt.peak_force is not None and attempt.peak_force > limit:
            raise _ForceLimitError(
                f"peak force {attempt.peak_force:.1f} N over the limit max_force_n = {limit:g} N "
                f"(threshold {motion.force_n:.2f} N, during the {motion.name})")

    def _hold(self, motion: PlannedMotion, attempt: _Attempt,
              capture: Callable[[], TactileReading]) -> tuple[TactileReading, dict[str, Any]]:
        """Dwell at the reached depth watching the force, then capture; check the peak."""
        end = time.perf_counter() + self.settings.dwell_s
        while True:
            attempt.saw(self._force())  # each read waits for the robot's next state (1 ms)
            self._check_peak(motion, attempt)
            if time.perf_counter() >= end:
                break
            time.sleep(0.002)  # a read every few ms is plenty for a held press
        before = self._force()
        reading = capture()
        after = self._force()
        z = self.position()[2]
        for force in (before, after):
            attempt.saw(force)
        self._check_peak(motion, attempt)
        contact_z = self.calibration.surface(motion.platform)[2]
        return reading, {"force_n": (before + after) / 2.0, "peak_force_n": attempt.peak_force,
                         "depth_mm": (contact_z - z) * 1000.0, "capture_z_m": z}

    def _lift_to_safety(self) -> None:
        """After an error: recover, then go straight up to the safe height if that is allowed."""
        try:
            self.robot.recover_from_errors()
            x, y, z = self.position()
            if z >= self.calibration.safe_height - 1e-4:
                return  # already at or above the safe height
            target = (x, y, self.calibration.safe_height)
            problem = self.calibration.workspace.violation(target)
            if problem:
                raise TouchAbortedError(f"cannot lift to safety: {problem}; move the arm by hand")
            self._rise_to_safe_height(self.settings.press_dynamics_factor)
        except TouchAbortedError:
            raise
        except Exception as exc:
            raise TouchAbortedError(f"recovery failed ({exc}); the arm needs attention") from None

    def _rise_to_safe_height(self, dynamics_factor: float,
                             log: list[dict[str, Any]] | None = None) -> None:
        """Go straight up to the safe height and check that the arm got there.

        A lift that returns short of it (a motion ended early by the controller
        without an error) is recovered and tried once more from where the arm
        stopped; still short is an error, because the next travel would sweep
        across the platforms below the height the calibration promised. Each
        lift is logged to ``log`` (default: the arm's log).
        """
        franky = franky_module()
        safe_z = self.calibration.safe_height
        entries = self.log if log is None else log
        for attempt in range(2):
            x, y, _ = self.position()
            quaternion = self.robot.current_cartesian_state.pose.end_effector_pose.quaternion
            started = time.perf_counter()
            self.robot.move(franky.CartesianMotion(
                franky.Affine([x, y, safe_z], list(quaternion)), franky.ReferenceType.Absolute,
                relative_dynamics_factor=dynamics_factor / self.settings.max_dynamics_factor))
            reached = self.position()
            entries.append({"platform": None, "motion": "lift-to-safety",
                            "target": (x, y, safe_z), "reached": reached, "yaw_deg": None,
                            "seconds": time.perf_counter() - started})
            if reached[2] >= safe_z - SAFE_HEIGHT_TOLERANCE_M:
                return
            if attempt == 0:
                self.robot.recover_from_errors()
        raise TouchAbortedError(f"the lift stopped at z = {reached[2]:.4f} m, short of the safe "
                                f"height {safe_z:.4f} m, twice; the arm needs attention")

    def touch(self, platform: int, pose: TouchPose,
              capture: Callable[[], TactileReading]) -> tuple[TactileReading, float]:
        """Travel, hover, rotate, approach, press to the sampled force, hold, capture, lift."""
        motions = plan_touch(self.calibration, platform, pose, self.settings)
        check_motions(motions, self.calibration, self.settings)
        if self.dry_run:
            for motion in motions:
                self.echo(motion.describe())
            reading = capture()
            return reading, float(reading.duration)
        franky = franky_module()
        errors = (franky.ControlException, franky.CommandException, _MissedContactError)
        started = time.perf_counter()
        failures: list[str] = []
        while True:
            attempt = _Attempt()
            try:
                for motion in motions:
                    self._move(motion, attempt)
                    if motion.name == "descend":
                        try:
                            reading, pressed = self._hold(motion, attempt, capture)
                        except SensorError as exc:
                            self.log.extend(attempt.log)
                            self._lift_to_safety()
                            raise TouchAbortedError(
                                f"touch of platform {platform}: the sensor failed ({exc}); "
                                "the arm was lifted", platform) from None
                if self.position()[2] < self.calibration.safe_height - SAFE_HEIGHT_TOLERANCE_M:
                    self._rise_to_safe_height(self.settings.dynamics_factor, attempt.log)
                break
            except _ForceLimitError as exc:
                self.log.extend(attempt.log)
                self._lift_to_safety()
                raise TouchAbortedError(f"touch of platform {platform}: {exc}; the arm was "
                                        "lifted", platform) from None
            except errors as exc:
                self.log.extend(attempt.log)
                limit = self.settings.max_force_n
                if attempt.peak_force is not None and attempt.peak_force > limit:
                    # the robot's reflex at max_force_n: the same fault as a measured breach
                    self._lift_to_safety()
                    raise TouchAbortedError(
                        f"touch of platform {platform}: peak force {attempt.peak_force:.1f} N over "
                        f"the limit max_force_n = {limit:g} N ({type(exc).__name__}); the arm "
                        "was lifted", platform) from None
                failures.append(str(exc).strip().splitlines()[0] if str(exc).strip()
                                else type(exc).__name__)
                self._lift_to_safety()
                if len(failures) > self.settings.retries:
                    raise TouchAbortedError(
                        f"touch of platform {platform} failed {len(failures)} times "
                        f"({'; '.join(failures)}); the arm was recovered and lifted",
                        platform) from None
            except franky.Exception as exc:  # network, real-time, ...: not retried
                self.log.extend(attempt.log)
                raise TouchAbortedError(f"touch of platform {platform}: franky "
                                        f"{type(exc).__name__}: {exc}", platform) from None
        self.log.extend(attempt.log)
        duration = time.perf_counter() - started
        descend = next(m for m in motions if m.name == "descend")
        descent = next(e for e in attempt.log if e["motion"] == "descend")
        metadata = {**reading.metadata, "pose_applied": True, "arm": "franka",
                    "yaw_applied_deg": descend.yaw_deg,
                    "force_threshold_n": descend.force_n,
                    "force_at_stop_n": attempt.force_at_stop,
                    **pressed,
                    "contact_z_m": descent["reached"][2], "attempts": len(failures) + 1}
        return replace(reading, duration=duration, metadata=metadata), duration

    def park(self) -> None:
        """Lift straight up to the safe height (if this arm has moved the robot)."""
        if self.dry_run or self._robot is None or not self._moved:
            return
        self._lift_to_safety()

    def close(self) -> None:
        """Park the arm at the safe height and drop the connection."""
        try:
            self.park()
        finally:
            self._robot = None


class FrankaSettings(ArmSettings):
    """``arm: {kind: franka, calibration: FILE, ...}``: a Franka Panda (or FR3) via franky,
    with the touch fields of :class:`~robot.arm.interface.TouchSettings`."""

    calibration: str | None = Field(
        None, description="The file `tart robot calibrate` wrote (relative to the YAML)")
    host: str | None = Field(None, description="Robot address (default: the calibration's)")

    @model_validator(mode="after")
    def _needs_calibration(self) -> FrankaSettings:
        if not self.calibration:
            raise ValueError("a franka arm needs 'calibration' (run `tart robot calibrate`)")
        return self

    def build(self, base_dir: Path, *, dry_run: bool = False) -> Arm:
        """The arm, its calibration file relative to ``base_dir``."""
        calibration = Path(self.calibration or "")
        return FrankaArm(calibration if calibration.is_absolute() else base_dir / calibration,
                         host=self.host, settings=self.touch_settings(), dry_run=dry_run)


register_arm("franka", FrankaArm, settings=FrankaSettings)
