"""The Franka arm through the real franky client against franky-sim's MuJoCo Franka.

The simulator runs in this process on loopback only (127.0.0.x), with five
platform boxes in the scene and the contact-force estimate described in
:mod:`tests.robot.simfranka` (franky-sim itself reports no external force, so
without it a ``Measure.FORCE_Z`` reaction could never fire). The descent is
therefore stopped by the physical contact with a platform, through franky's
own ``Reaction``.

Calibration is done the way an operator does it: the arm is brought onto each
platform (here by a "hand" that drives it down until it feels contact) and the
pose read on Enter, through the ``tart robot calibrate`` command itself (Enter
typed on stdin).
The trial is run with ``tart robot run PROTOCOL.yaml``, the command a lab uses
on the real robot.
"""

from __future__ import annotations

import gc
import time

import numpy as np
import pytest

franky = pytest.importorskip("franky")
pytest.importorskip("franky_sim")

from protocols import TOUCHES, TRIALS, read_table, robot_path  # noqa: E402
from robot.arm.calibration import (  # noqa: E402
    calibrate_from_poses,
    load_calibration,
    write_calibration,
)
from robot.arm.franka import FrankaArm  # noqa: E402
from robot.core.errors import ArmLimitError  # noqa: E402
from robot.sensors.interface import TactileReading, TouchPose  # noqa: E402
from tests.robot.simfranka import (  # noqa: E402
    PLATFORM_TOP,
    PLATFORM_X,
    PLATFORM_YS,
    SAMPLE_S,
    simulated_franka,
    surface_calibration,
)

pytestmark = pytest.mark.franka

FABRICS = ["F01", "F02", "F03", "F04"]
ARM = ("arm: {kind: franka, calibration: cal.yaml, dwell_s: 0.1, dynamics_factor: 0.3, "
       "press_dynamics_factor: 0.05, max_dynamics_factor: 0.3}\n")


def connect(hostname: str):
    robot = franky.Robot(hostname, realtime_config=franky.RealtimeConfig.Ignore)
    robot.relative_dynamics_factor = 0.3
    return robot


def guide_onto(robot, platform: int, down) -> None:
    """The operator's hand: bring the sensor down onto a platform until it feels contact."""
    y = PLATFORM_YS[platform]
    robot.move(franky.CartesianMotion(franky.Affine([PLATFORM_X, y, PLATFORM_TOP + 0.015], down)))
    # the last 7 mm slowly (5 mm/s, as a hand does it), so the gel is only just touched
    slow = franky.RelativeDynamicsFactor(0.005 / (robot.translation_velocity_limit.get() * 0.3),
                                         0.1, 0.1)
    press = franky.CartesianMotion(franky.Affine([PLATFORM_X, y, PLATFORM_TOP - 0.01], down),
                                   relative_dynamics_factor=slow)
    press.add_reaction(franky.Reaction(franky.Measure.FORCE_Z > 0.5,
                                       franky.CartesianStopMotion()))
    robot.move(press)


def replay_data(root, per_fabric: int = 6):
    """A tiny replay data set: one stripe frequency per fabric."""
    from PIL import Image

    rng = np.random.default_rng(7)
    yy, xx = np.mgrid[0:240, 0:320]
    for f, fabric in enumerate(FABRICS):
        (root / fabric).mkdir(parents=True)
        for s in range(per_fabric):
            angle = rng.uniform(0, np.pi)
            wave = np.sin((xx * np.cos(angle) + yy * np.sin(angle)) * (0.1 + 0.15 * f))
            img = (127 + 100 * wave[..., None] + rng.normal(0, 8, (240, 320, 3))).clip(0, 255)
            Image.fromarray(img.astype(np.uint8)).save(root / fabric / f"{s:03d}.png")


def protocol(tmp_path, budget: int = 7, arm: str = ARM) -> str:
    replay_data(tmp_path / "data")
    path = tmp_path / "franka-sim.yaml"
    path.write_text(
        "kind: robot-run\nname: franka-sim\nseed: 0\n"
        f"layouts: {{random: {{trials: 1, fabrics: [{', '.join(FABRICS)}]}}}}\n"
        f"strategies: [variance]\nbudgets: [{budget}]\n"
        "sensor: {kind: replay, path: data}\n" + arm +
        "model: {input_size: [48, 64], rotations: 2, reference_copies: 3, mc_samples: 5, "
        "epochs_initial: 2, epochs_per_round: 1}\n")
    return str(path)


@pytest.mark.slow
def test_calibrate_with_the_command_then_run_a_trial_with_the_lab_command(
        tmp_path, monkeypatch, capsys):
    """A lab's first session: ``tart robot calibrate`` as an operator runs it, then
    ``tart robot run PROTOCOL.yaml`` on the calibration it wrote (one guided calibration
    serves both: the simulator keeps real time, so each guided press costs seconds).

    The calibrate command connects to the robot and reads its pose on each Enter typed on
    stdin; before each Enter a "hand" (here the command's own connection, standing in for
    hand guiding) brings the arm onto the platform. The command's contract is to record
    where the arm is when Enter is pressed, so that is checked exactly (to 0.1 mm), against
    the pose the hand left the arm at. Where the hand leaves it is checked only loosely
    (within 2 cm of the platform's centre; they are 60 mm apart): on a loaded machine the
    stand-in hand's pose after its press was 2.2-5.6 mm off the centre (the simulator falls
    behind real time), which is the hand's precision under load, not the command's; the
    run is checked against the recorded contacts, not the centres."""
    import io
    import sys

    from tart.cli import main

    connected = []

    class RecordingRobot(franky.Robot):
        def __init__(self, *args, **kwargs):
            super().__init__(*args, **kwargs)
            self.relative_dynamics_factor = 0.3
            connected.append(self)

    platform = iter(range(5))
    prompts = []
    left_at = []  # where the hand left the arm before each Enter

    def hand() -> str:
        robot = connected[0]
        guide_onto(robot, next(platform),
                   robot.current_cartesian_state.pose.end_effector_pose.quaternion)
        left_at.append(robot.current_cartesian_state.pose.end_effector_pose.translation)
        prompts.append(capsys.readouterr().out)
        return "\n"

    class Operator:  # stdin: guides the arm, then presses Enter
        def readline(self) -> str:
            return hand()

    out = tmp_path / "cal.yaml"
    with simulated_franka() as sim:
        with monkeypatch.context() as patch:
            patch.setattr(franky, "Robot", RecordingRobot)
            patch.setattr(sys, "stdin", Operator())
            status = main(["robot", "calibrate", "--host", sim.hostname, "--out", str(out),
                           "--hover", "0.02"])
            printed = capsys.readouterr().out
            connected.clear()
            gc.collect()
            # typing q at a prompt cancels: one error line, nothing written
            patch.setattr(sys, "stdin", io.StringIO("\nq\n"))
            cancelled = main(["robot", "calibrate", "--host", sim.hostname, "--out",
                              str(tmp_path / "cancelled.yaml")])
            connected.clear()
            gc.collect()  # hang up; the run connects by itself, as in the lab
        assert cancelled == 2 and not (tmp_path / "cancelled.yaml").exists()
        assert "calibration cancelled; nothing written" in capsys.readouterr().err
        assert status == 0 and len(prompts) == 5
        assert "hand guiding" in prompts[0] and "platform 0, reference" in prompts[0]
        assert "platform 4, comparison 4" in prompts[4] and "platform 3: x=+0.5" in prompts[4]
        assert f"calibration -> {out}" in printed
        cal = load_calibration(out)
        assert cal.robot == sim.hostname and cal.hover_height == pytest.approx(0.02)
        for p in range(5):
            x, y, z = cal.surface(p)
            assert (x, y, z) == pytest.approx(tuple(left_at[p]), abs=1e-4), (p, left_at[p])
            assert (x, y) == pytest.approx((PLATFORM_X, PLATFORM_YS[p]), abs=0.02), (p, x, y)
            assert PLATFORM_TOP - 0.003 < z < PLATFORM_TOP + 0.015, (p, z)
        # the operator lifts the arm off the last platform before the run, as in the lab
        robot = connect(sim.hostname)
        pose = robot.current_cartesian_state.pose.end_effector_pose
        robot.move(franky.CartesianMotion(franky.Affine([PLATFORM_X, PLATFORM_YS[4],
                                                         cal.safe_height], pose.quaternion)))
        del robot
        gc.collect()

        # time each touch two ways, outside the code under test: the simulator's own clock
        # (franky-sim steps at 1 kHz at most, so its time never runs ahead of the wall clock)
        # and the wall time of the whole touch call
        timings = []  # (simulated seconds, wall seconds) per touch
        original_touch = FrankaArm.touch

        def timed_touch(self, platform, pose, capture):
            steps_before, wall_before = sim.sample_count(), time.perf_counter()
            result = original_touch(self, platform, pose, capture)
            wall = time.perf_counter() - wall_before
            timings.append(((sim.sample_count() - steps_before) * SAMPLE_S, wall))
            return result

        monkeypatch.setattr(FrankaArm, "touch", timed_touch)
        start = len(sim.trajectory)
        status = main(["robot", "run", protocol(tmp_path), "--out", str(tmp_path / "out"),
                       "--no-progress"])
        assert status == 0
        path = sim.positions()[start:]
    # a second calibration refuses to overwrite the first
    assert main(["robot", "calibrate", "--host", "127.0.0.1", "--out", str(out)]) == 2
    assert "exists; pass --force" in capsys.readouterr().err

    trials = read_table(robot_path(tmp_path / "out", "variance07s0", TRIALS.suffix), TRIALS)
    touches = read_table(robot_path(tmp_path / "out", "variance07s0", TOUCHES.suffix), TOUCHES)
    assert len(trials) == 1 and int(trials["n_touches"].iloc[0]) == 7
    assert list(touches["object"][:5]) == [0, 1, 2, 3, 4]
    # every press recorded its force at capture, its peak and its depth (the thresholds are
    # 3-8 N, the limit 15 N; the gel gives a few N per mm)
    assert touches[["force_n", "peak_force_n", "force_threshold_n",
                    "depth_mm"]].notna().all().all()
    assert touches["force_threshold_n"].between(3.0, 8.0).all()
    assert ((touches["force_n"] > 1.0) & (touches["force_n"] <= touches["peak_force_n"])).all()
    assert (touches["peak_force_n"] <= 15.0).all()
    assert ((touches["depth_mm"] > -1.0) & (touches["depth_mm"] < 4.0)).all()
    # durations are the arm's measured times, not the replay sensor's model
    # (1.0 + 2 * depth / 2.0 s): each lies between the simulated time of that touch's
    # motions (less one trajectory sample) and the wall time of the touch call
    durations = touches["duration"].to_numpy(float)
    assert len(timings) == 7
    for duration, (simulated, wall) in zip(durations, timings, strict=True):
        assert simulated > 0.1  # the dwell alone is 0.1 s
        assert simulated - 2 * SAMPLE_S <= duration <= wall, (duration, simulated, wall)
    assert touches["onset"].iloc[-1] == pytest.approx(durations[:-1].sum())

    xy, z = path[:, :2], path[:, 2]
    for p in sorted(set(touches["object"])):
        cx, cy, contact = cal.surface(p)
        near = np.hypot(xy[:, 0] - cx, xy[:, 1] - cy) < 0.006  # pose offsets are <= 5 mm
        # the arm hovered over the platform at the hover height
        assert (near & (np.abs(z - cal.hover_position(p)[2]) < 0.002)).any(), p
        # and pressed it: down to the contact, stopped by the force reaction well above the
        # descent's target 8 mm under the contact
        assert z[near].min() < contact + 0.001, p
        assert z[near].min() > contact - 0.004, p
    # the run ended with the arm lifted to the safe height
    assert z[-1] > cal.safe_height - 0.002


def test_pose_outside_the_workspace_is_refused_before_any_motion():
    with simulated_franka() as sim:
        robot = connect(sim.hostname)
        cal = calibrate_from_poses([((PLATFORM_X, y, PLATFORM_TOP), (1.0, 0.0, 0.0, 0.0))
                                    for y in PLATFORM_YS], margin=0.05)
        arm = FrankaArm(cal, robot=robot)
        before = arm.position()
        start = len(sim.trajectory)
        captured = []
        with pytest.raises(ArmLimitError, match=r"platform 4, motion 'travel'.*y = .* is above"):
            arm.touch(4, TouchPose(y_mm=80.0), lambda: captured.append(1))
        # watch the arm for 0.3 s of simulated time (however slowly a loaded machine runs
        # the simulator): it must not start moving
        deadline = time.monotonic() + 30.0
        while sim.sample_count() < start + round(0.3 / SAMPLE_S) and time.monotonic() < deadline:
            time.sleep(0.05)
        after = arm.position()
        moved = sim.positions()[start:]
    assert not captured
    assert np.allclose(before, after, atol=5e-4)
    assert len(moved) >= 10 and np.ptp(moved, axis=0).max() < 1e-3


def nominal_calibration(hostname: str):
    """Contacts where the fingertips touch the platforms, without guiding."""
    return surface_calibration(hostname)


FAST = dict(dwell_s=0.05, dynamics_factor=0.3, press_speed_mm_s=10.0)
"""Quick touches where the press itself is not under test (a missed descent crawls 10 mm)."""


def test_sensor_failure_while_pressed_lifts_the_arm_and_aborts():
    from robot.arm.franka import TouchSettings
    from robot.core.errors import SensorError, TouchAbortedError

    with simulated_franka() as sim:
        cal = nominal_calibration(sim.hostname)
        arm = FrankaArm(cal, settings=TouchSettings(**FAST))

        def broken_capture():
            raise SensorError("gelsight /dev/video2: stopped delivering frames")

        with pytest.raises(TouchAbortedError, match=r"sensor failed.*stopped delivering"):
            arm.touch(2, TouchPose(), broken_capture)
        pressed = [e for e in arm.log if e["motion"] == "descend"]
        assert len(pressed) == 1 and pressed[0]["contact"]  # it had pressed, then lifted
        assert arm.position()[2] > cal.safe_height - 0.002


def test_a_missed_contact_is_retried_and_the_retry_can_succeed():
    import mujoco

    from robot.arm.franka import TouchSettings

    with simulated_franka() as sim:
        cal = nominal_calibration(sim.hostname)
        arm = FrankaArm(cal, settings=TouchSettings(**FAST))
        model = sim.model
        body = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "platform2")
        height = float(model.body_pos[body][2])
        model.body_pos[body][2] -= 0.03  # someone took the platform away: the press misses
        image = np.full((240, 320, 3), 9, np.uint8)

        def capture():
            return TactileReading(image, 0.0, {"fabric": "F01", "pose": {}, "source": "t"})

        def put_back(_sim) -> None:  # ... and put it back once the arm lifted after the miss
            # (not sooner: the descent went 8 mm under the platform's top)
            if any(e["motion"] == "descend" for e in arm.log) and sim.trajectory \
                    and sim.trajectory[-1][2] > cal.safe_height - 0.005:
                model.body_pos[body][2] = height

        sim.sim.register_pre_step_callback(put_back)
        reading, duration = arm.touch(2, TouchPose(), capture)
    descents = [e for e in arm.log if e["motion"] == "descend"]
    assert [e["contact"] for e in descents] == [False, True]
    assert reading.metadata["attempts"] == 2 and reading.image is image
    assert duration > sum(e["seconds"] for e in arm.log)  # both tries, dwell and capture


def test_missed_contact_is_retried_once_then_the_trial_is_marked_aborted(tmp_path, capsys):
    import json

    from tart.cli import main

    with simulated_franka() as sim:
        # a calibration 3 cm too high: the descent (to 8 mm under the recorded contact) ends
        # 2 cm above the real platform without ever reaching its force threshold
        cal = calibrate_from_poses([((PLATFORM_X, y, PLATFORM_TOP + 0.03), (1.0, 0.0, 0.0, 0.0))
                                    for y in PLATFORM_YS], hover_height=0.02, robot=sim.hostname)
        write_calibration(tmp_path / "cal.yaml", cal)
        start = len(sim.trajectory)
        fast = ARM.replace("}\n", ", press_speed_mm_s: 10}\n")
        status = main(["robot", "run", protocol(tmp_path, budget=6, arm=fast), "--out",
                       str(tmp_path / "out"), "--no-progress"])
        path = sim.positions()[start:]
    assert status == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "aborted" in err[0] and "failed 2 times" in err[0]
    aborted = json.loads(robot_path(tmp_path / "out", "variance06s0", "aborted",
                                    ext=".json").read_text())
    assert [a["trial"] for a in aborted] == [1] and "no contact" in aborted[0]["reason"]
    assert not robot_path(tmp_path / "out", "variance06s0", TRIALS.suffix).exists()
    # two failed tries over platform 0 (the first touch), each lifted back to the safe
    # height; both are missed contacts unless a loaded machine made the simulator miss its
    # 1 kHz and a communication reflex ended a try early (then fewer deep descents)
    near0 = np.hypot(path[:, 0] - PLATFORM_X, path[:, 1] - PLATFORM_YS[0]) < 0.012
    low = near0 & (path[:, 2] < cal.surface(0)[2] - 0.006)
    dips = int(np.sum(np.diff(low.astype(int)) == 1))
    assert dips == 2 or (dips < 2 and "reflex" in err[0].lower()), (dips, err[0])
    # the arm checks its own lifts (a short one is tried again), so it ends at the safe height
    assert path[-1, 2] > cal.safe_height - 0.002, (path[-1], err[0])
    assert path[:, 2].min() > PLATFORM_TOP  # never touched: 3 cm of lie, 8 mm of press


def test_the_simulated_arm_holds_its_pose_when_the_client_hangs_up():
    """A real Franka holds its pose when the FCI client disconnects. franky-sim's server
    dropped its held joint targets then and the arm sagged by millimetres; the harness keeps
    them (tests.robot.simfranka), so 'the run ended at the safe height' is a fact about the
    arm, not a race with the disconnect."""
    with simulated_franka() as sim:
        robot = connect(sim.hostname)
        down = robot.current_cartesian_state.pose.end_effector_pose.quaternion
        robot.move(franky.CartesianMotion(franky.Affine([PLATFORM_X, PLATFORM_YS[0], 0.15], down)))
        before = sim.sample_count()
        del robot
        gc.collect()  # hang up
        # 0.5 s of simulated time after the hang-up, however slowly the machine runs it
        deadline = time.monotonic() + 60.0
        while sim.sample_count() < before + round(0.5 / SAMPLE_S) and time.monotonic() < deadline:
            time.sleep(0.05)
        z = sim.positions()[before - 1:, 2]
    assert len(z) > 50
    assert np.abs(z - 0.15).max() < 5e-4, (z.min(), z.max())
