"""Touch planning, limits and calibration files of the Franka arm (no robot needed).

Expected values are worked out by hand from the calibration poses written here;
the yaw composition is checked against scipy's ``Rotation``.
"""

from __future__ import annotations

import re

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from protocols.errors import ProtocolError
from robot.arm.calibration import (
    CalibrationError,
    calibrate_from_poses,
    calibrate_interactive,
    load_calibration,
    write_calibration,
)
from robot.arm.franka import FrankaArm, TouchSettings, check_motions, plan_touch, yaw_quaternion
from robot.core.errors import ArmError, ArmLimitError
from robot.sensors.interface import TactileReading, TouchPose

DOWN = (1.0, 0.0, 0.0, 0.0)  # x, y, z, w: the gel facing down (180 deg about x)
POSES = [((0.5, -0.16 + 0.08 * i, 0.1), DOWN) for i in range(5)]


def test_plan_by_hand():
    cal = calibrate_from_poses(POSES, hover_height=0.02)
    settings = TouchSettings(max_yaw_deg=30.0, force_range_n=(3.0, 8.0), max_press_mm=8.0,
                             approach_mm=2.0, press_speed_mm_s=2.0)
    plan = plan_touch(cal, 1, TouchPose(yaw_deg=-90.0, x_mm=2.0, y_mm=-1.0, depth_mm=0.5),
                      settings)
    assert [m.name for m in plan] == ["travel", "hover", "rotate", "approach", "descend", "lift"]
    # platform 1 at (0.5, -0.08); offset +2 mm, -1 mm
    assert plan[1].position == pytest.approx((0.502, -0.081, 0.12))   # 0.1 + 0.02 hover
    assert plan[0].position[2] == pytest.approx(0.12)                 # safe height (all equal)
    assert plan[2].yaw_deg == pytest.approx(-15.0)                    # -90 / 180 * 30
    assert plan[3].position[2] == pytest.approx(0.102)                # 2 mm above the contact
    assert plan[3].force_n == pytest.approx(5.5)                      # guarded by the threshold
    assert plan[3].speed_mm_s is None                                 # at press dynamics
    assert plan[4].position[2] == pytest.approx(0.092)                # 8 mm below the contact
    assert plan[4].force_n == pytest.approx(5.5)                      # 3 + 0.5 * (8 - 3)
    assert plan[4].speed_mm_s == 2.0 and plan[4].dynamics_factor == 0.05
    assert plan[5].position[2] == pytest.approx(0.12)
    check_motions(plan, cal, settings)
    assert "at 2 mm/s until Fz > 5.50 N" in plan[4].describe()
    # the old press: no slow part, the approach ends at the hover height
    old = plan_touch(cal, 1, TouchPose(depth_mm=0.5), TouchSettings(press_speed_mm_s=None))
    assert old[3].position[2] == pytest.approx(0.12) and old[4].speed_mm_s is None
    # an approach height over the hover height is capped at the hover height
    far = plan_touch(cal, 1, TouchPose(), TouchSettings(approach_mm=50.0))
    assert far[3].position[2] == pytest.approx(0.12)
    # settings errors are pydantic's (ValueError), located by the protocol loader in a file
    with pytest.raises(ValueError, match=r"press_speed_mm_s\s+Input should be greater than 0"):
        TouchSettings(press_speed_mm_s=0.0)
    with pytest.raises(ValueError, match=r"approach_mm\s+Input should be greater than or equal"):
        TouchSettings(approach_mm=-1.0)


def test_force_threshold_ends_of_the_range():
    cal = calibrate_from_poses(POSES)
    settings = TouchSettings(force_range_n=(2.0, 6.0), max_force_n=6.0)
    low = plan_touch(cal, 0, TouchPose(depth_mm=0.2), settings)[4].force_n
    high = plan_touch(cal, 0, TouchPose(depth_mm=0.8), settings)[4].force_n
    assert (low, high) == (2.0, 6.0)


def test_limits_refuse_before_moving():
    cal = calibrate_from_poses(POSES, margin=0.05)
    settings = TouchSettings()
    far = plan_touch(cal, 4, TouchPose(y_mm=60.0), settings)   # 0.16 + 0.06 > 0.16 + 0.05
    with pytest.raises(ArmLimitError, match=r"platform 4, motion 'travel'.*y = 0.2200 m is above"):
        check_motions(far, cal, settings)
    fast = TouchSettings(dynamics_factor=0.5, max_dynamics_factor=0.3)
    with pytest.raises(ArmLimitError, match=r"dynamics factor 0\.5"):
        check_motions(plan_touch(cal, 0, TouchPose(), fast), cal, fast)
    # a settings error (pydantic's ValidationError is a ValueError; from a protocol file it
    # becomes a located "file: line N: arm: ..." error)
    with pytest.raises(ValueError, match="exceeds max_force_n"):
        TouchSettings(force_range_n=(3.0, 20.0), max_force_n=15.0)
    deep = TouchSettings(max_press_mm=50.0)                      # 0.1 - 0.05 < 0.1 - 0.02
    with pytest.raises(ArmLimitError, match=r"motion .descend..*below the workspace minimum"):
        check_motions(plan_touch(cal, 2, TouchPose(), deep), cal, deep)


def test_dry_run_arm_prints_and_never_connects(capsys):
    cal = calibrate_from_poses(POSES)
    lines: list[str] = []
    arm = FrankaArm(cal, dry_run=True, echo=lines.append)
    image = np.zeros((240, 320, 3), np.uint8)
    _reading, duration = arm.touch(
        3, TouchPose(), lambda: TactileReading(image, 1.25, {"fabric": "F1", "pose": {},
                                                            "source": "test"}))
    assert duration == 1.25 and len(lines) == 6 and "descend" in lines[4]
    with pytest.raises(ArmError, match="dry run does not connect"):
        _ = arm.robot


@pytest.mark.parametrize("yaw", [-30.0, 12.5, 90.0])
def test_yaw_quaternion_matches_scipy(yaw):
    # reference: scipy.spatial.transform.Rotation, a base-frame z rotation applied on the left
    q = Rotation.from_euler("xyz", [170, 5, 20], degrees=True).as_quat()
    ours = np.array(yaw_quaternion(tuple(q), yaw))
    expected = (Rotation.from_euler("z", yaw, degrees=True) * Rotation.from_quat(q)).as_quat()
    assert min(np.abs(ours - expected).max(), np.abs(ours + expected).max()) < 1e-12


def test_calibration_file_round_trip_and_located_errors(tmp_path):
    cal = calibrate_from_poses(POSES, hover_height=0.025, robot="172.16.0.2")
    path = write_calibration(tmp_path / "cal.yaml", cal)
    back = load_calibration(path)
    assert back.robot == "172.16.0.2" and back.hover_height == 0.025
    assert back.surface(4) == pytest.approx((0.5, 0.16, 0.1))
    # workspace: +-0.10 m around the platforms, 0.02 below, 0.025 + 0.15 above
    assert back.workspace.min == pytest.approx((0.4, -0.26, 0.08))
    assert back.workspace.max == pytest.approx((0.6, 0.26, 0.275))
    text = path.read_text()
    broken = tmp_path / "broken.yaml"
    broken.write_text(text.replace("hover_height: 0.025", "hover_height: -1"))
    with pytest.raises(ProtocolError, match=r"broken.yaml: line \d+: hover_height"):
        load_calibration(broken)
    outside = tmp_path / "outside.yaml"
    outside.write_text(text.replace("max: [0.6,", "max: [0.45,", 1))  # max x below 0.5
    with pytest.raises(ProtocolError, match=r"platform 0: contact position x = 0\.5000 m is above"):
        load_calibration(outside)


def test_interactive_calibration_reads_a_pose_per_enter():
    poses = iter(POSES)
    prompts: list[str] = []

    def ask(prompt: str) -> str:
        prompts.append(prompt)
        return ""

    cal = calibrate_interactive(lambda: next(poses), ask=ask, echo=lambda _l: None)
    assert len(prompts) == 5 and "platform 0" in prompts[0]
    assert cal.surface(2) == pytest.approx((0.5, 0.0, 0.1))
    with pytest.raises(CalibrationError, match="cancelled"):
        calibrate_interactive(lambda: POSES[0], ask=lambda _p: "q", echo=lambda _l: None)


def test_protocol_franka_needs_calibration_and_dry_run_cli(tmp_path, capsys):
    from tart.cli import main

    write_calibration(tmp_path / "cal.yaml", calibrate_from_poses(POSES, hover_height=0.02))
    base = ("kind: robot-run\nname: hw\nseed: 0\n"
            "layouts: {random: {trials: 3, fabrics: [F01, F02, F03, F04]}}\n"
            "strategies: [random]\nbudgets: [6]\nsensor: {kind: gelsight}\n")
    bad = tmp_path / "bad.yaml"
    bad.write_text(base + "arm: {kind: franka}\n")
    assert main(["robot", "run", str(bad), "--dry-run"]) == 2
    assert "needs 'calibration'" in capsys.readouterr().err
    good = tmp_path / "good.yaml"
    good.write_text(base + "arm: {kind: franka, calibration: cal.yaml, max_yaw_deg: 20}\n")
    assert main(["robot", "run", str(good), "--dry-run"]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 5 * 6 + 1  # first trial's five touches of six motions, then a summary
    # platform 0 is at x = 0.5 m; a pose moves it at most 5 mm (PoseLimits.max_offset_mm)
    hover = re.search(r"platform 0 hover +to x=([-+0-9.]+) y=([-+0-9.]+) z=\+0\.1200", out[1])
    assert hover is not None, out[1]
    assert abs(float(hover.group(1)) - 0.5) <= 0.005 and abs(float(hover.group(2)) + 0.16) <= 0.005
    assert "15 initial touches of 3 trial(s)" in out[-1]
    assert not (tmp_path / "robot-output").exists()


def test_calibrate_cli_errors(tmp_path, capsys):
    pytest.importorskip("franky")
    from tart.cli import main

    out = tmp_path / "cal.yaml"
    # nothing listens on this loopback address: a one-line connection error, no file
    assert main(["robot", "calibrate", "--host", "127.0.0.77", "--out", str(out)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "cannot connect to the robot at 127.0.0.77" in err[0]
    assert not out.exists()
    out.write_text("keep me")
    assert main(["robot", "calibrate", "--host", "127.0.0.77", "--out", str(out)]) == 2
    assert "pass --force" in capsys.readouterr().err and out.read_text() == "keep me"


class _StallingRobot:
    """A stand-in for ``franky.Robot`` whose upward moves stop ``short`` metres early.

    Only what :class:`FrankaArm` touches on a lift: the pose, ``move`` and
    ``recover_from_errors``. ``stalls`` is how many moves stop short before one
    arrives.
    """

    def __init__(self, z: float, safe_z: float, stalls: int, short: float = 0.003):
        self.z, self.safe_z, self.stalls, self.short = z, safe_z, stalls, short
        self.moves = self.recoveries = 0
        self.relative_dynamics_factor = 1.0

    @property
    def current_cartesian_state(self):
        from types import SimpleNamespace
        pose = SimpleNamespace(translation=[0.5, -0.16, self.z], quaternion=list(DOWN))
        return SimpleNamespace(pose=SimpleNamespace(end_effector_pose=pose))

    def move(self, _motion) -> None:
        self.moves += 1
        self.z = self.safe_z - self.short if self.moves <= self.stalls else self.safe_z

    def recover_from_errors(self) -> None:
        self.recoveries += 1

    def set_collision_behavior(self, *_args) -> None:
        pass


def test_a_lift_that_stops_short_is_tried_again_then_refused():
    pytest.importorskip("franky")
    from robot.core.errors import TouchAbortedError

    cal = calibrate_from_poses(POSES, hover_height=0.02)  # safe height 0.12 m
    # one early stop: recovered and lifted again from where it stopped
    robot = _StallingRobot(z=0.1, safe_z=0.12, stalls=1)
    arm = FrankaArm(cal, robot=robot)
    arm._moved = True
    arm.park()
    assert robot.moves == 2 and robot.z == pytest.approx(0.12)
    assert [e["reached"][2] for e in arm.log] == pytest.approx([0.117, 0.12])
    # two early stops: the arm is not trusted to travel over the platforms
    robot = _StallingRobot(z=0.1, safe_z=0.12, stalls=2)
    arm = FrankaArm(cal, robot=robot)
    arm._moved = True
    with pytest.raises(TouchAbortedError, match=r"z = 0\.1170 m, short of the safe height "
                                                r"0\.1200 m, twice"):
        arm.park()
    # a stop within the 1 mm tolerance is a finished lift
    robot = _StallingRobot(z=0.1, safe_z=0.12, stalls=5, short=0.0005)
    arm = FrankaArm(cal, robot=robot)
    arm._moved = True
    arm.park()
    assert robot.moves == 1
