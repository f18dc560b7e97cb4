"""The hardware commands: ``tart robot sensor``, ``calibrate`` and ``run --dry-run``.

Registered by :func:`robot.cli.commands.register_hardware`; this module holds what they do.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

from robot.core.errors import ArmError, SensorError
from robot.sensors.interface import TouchPose

if TYPE_CHECKING:
    from robot.runs.plan import PlannedTrial

__all__ = ["dry_run", "dry_run_plan", "run_calibrate", "run_sensor"]


def _open_sensor(args: argparse.Namespace):
    """The GelSight Mini of ``tart robot sensor``: the options checked by the settings model a
    protocol's ``sensor: {kind: gelsight}`` uses (its defaults are the options' defaults)."""
    from pydantic import ValidationError

    from robot.sensors.gelsight import GelSightSettings

    device = args.device
    if device is not None and device.isdigit():
        device = int(device)
    option = {"crop": "--crop", "timeout_s": "--timeout", "device": "--device"}
    try:
        settings = GelSightSettings(kind="gelsight", device=device, crop=args.crop,
                                    timeout_s=args.timeout)
    except ValidationError as exc:
        error = exc.errors()[0]
        name = str(error["loc"][0]) if error["loc"] else ""
        raise SensorError(f"{option.get(name, name)} {error['input']!r}: {error['msg']}") \
            from None
    return settings.build(Path.cwd())


def run_sensor(args: argparse.Namespace) -> int:
    """Snapshot, live preview, or a frame-rate check of the GelSight Mini."""
    from PIL import Image

    from protocols.atomic import atomic_write_bytes

    with _open_sensor(args) as sensor:
        if args.snapshot:
            image = sensor.capture()
            import io

            buffer = io.BytesIO()
            Image.fromarray(image).save(buffer, format="PNG")
            path = atomic_write_bytes(args.snapshot, buffer.getvalue())
            print(f"gelsight {sensor.device}: snapshot {image.shape[1]}x{image.shape[0]} "
                  f"-> {path}")
            return 0
        if args.preview:
            return _preview(sensor, args.frames)
        started = time.perf_counter()
        frame = sensor.read_frame()
        for _ in range(args.frames - 1):
            sensor.read_frame()
        elapsed = time.perf_counter() - started
        image = sensor.capture()
        print(f"gelsight {sensor.device}: raw {frame.shape[1]}x{frame.shape[0]}, "
              f"{args.frames} frames in {elapsed:.2f} s "
              f"({args.frames * (sensor.flush + 1) / max(elapsed, 1e-9):.1f} fps incl. flushed), "
              f"output {image.shape[1]}x{image.shape[0]} RGB, mean {float(image.mean()):.1f}")
    return 0


def _preview(sensor, frames: int) -> int:
    import matplotlib
    import matplotlib.pyplot as plt

    if matplotlib.get_backend().lower() in ("agg", "pdf", "svg", "ps", "cairo", "template"):
        raise SensorError(f"--preview needs a display (matplotlib backend is "
                          f"{matplotlib.get_backend()!r}); use --snapshot FILE instead")
    figure, axis = plt.subplots(num="GelSight Mini preview (close the window to stop)")
    shown = axis.imshow(sensor.capture())
    axis.set_axis_off()
    count = 0
    while plt.fignum_exists(figure.number) and (frames <= 0 or count < frames):
        shown.set_data(sensor.capture())
        plt.pause(0.001)
        count += 1
    return 0


def run_calibrate(args: argparse.Namespace) -> int:
    """Guide the arm to each platform, press Enter; write the calibration file."""
    from robot.arm.calibration import calibrate_interactive, write_calibration
    from robot.arm.franka import franky_module

    franky = franky_module()
    out = Path(args.out)
    if out.exists() and not args.force:
        raise ArmError(f"{out}: exists; pass --force to replace it")
    try:
        robot = franky.Robot(args.host, realtime_config=franky.RealtimeConfig.Ignore)
    except Exception as exc:
        raise ArmError(f"cannot connect to the robot at {args.host}: {exc}") from None

    def read_pose():
        pose = robot.current_cartesian_state.pose.end_effector_pose
        return list(pose.translation), list(pose.quaternion)

    print("Unlock the joints and enable hand guiding (the pilot's guiding button on the "
          "arm); keep the gel facing down.")
    calibration = calibrate_interactive(read_pose, hover_height=args.hover, margin=args.margin,
                                        robot=args.host)
    path = write_calibration(out, calibration)
    low, high = calibration.workspace.min, calibration.workspace.max
    print(f"calibration -> {path} (hover {calibration.hover_height * 1000:.0f} mm; workspace "
          f"x {low[0]:+.3f}..{high[0]:+.3f}, y {low[1]:+.3f}..{high[1]:+.3f}, "
          f"z {low[2]:+.3f}..{high[2]:+.3f} m)")
    return 0


def dry_run_plan(protocol: str | Path, matched_to: str | Path | None = None,
                 echo: Callable[[str], None] = print, overrides: list[str] | None = None
                 ) -> list[tuple[PlannedTrial, TouchPose]]:
    """Plan and check the initial touches of every trial of a protocol; print the first trial's.

    The plan and the poses are those the run will execute
    (:func:`robot.runs.plan.plan_protocol` or :func:`~robot.runs.plan.plan_matched`,
    and :func:`robot.runs.plan.initial_poses` of each trial's seeds, which the trial
    loop draws the same way); the later rounds depend on the images, so only
    their limits are checked when they happen.

    Parameters
    ----------
    protocol
        A ``robot-run`` YAML file or the name of a shipped one.
    matched_to
        Plan the matched runs of this participant data folder instead.
    echo
        Where the motions and the summary are printed.
    overrides
        ``key=value`` protocol overrides (``--set``), as the run would apply.

    Returns
    -------
    list of (PlannedTrial, TouchPose)
        Every checked initial touch, in plan order (empty when no arm moves).
    """
    from robot.arm.franka import FrankaArm, check_motions, plan_touch
    from robot.execution.driver import make_protocol_arm, make_protocol_sensor, protocol_path
    from robot.runs.plan import initial_poses, plan_matched, plan_protocol
    from robot.runs.run_protocol import load_robot_protocol

    path = protocol_path(protocol)
    spec = load_robot_protocol(path, overrides)
    base = path.resolve().parent
    arm = make_protocol_arm(spec, base, dry_run=True)
    if not isinstance(arm, FrankaArm):
        echo(f"{path}: arm is {spec.arm.kind!r}: nothing moves, nothing to plan")
        return []
    fabrics = None
    random = spec.layouts.random
    if matched_to is None and random is not None and not random.fabrics and \
            spec.sensor.kind != "gelsight":  # a data set or catalogue knows its fabrics
        with make_protocol_sensor(spec, base) as sensor:
            fabrics = sensor.fabrics
    plan = (plan_matched(spec, matched_to) if matched_to is not None
            else plan_protocol(spec, base, fabrics=fabrics))
    checked: list[tuple[PlannedTrial, TouchPose]] = []
    for t, planned in enumerate(plan.trials):
        for pose in initial_poses(planned.seeds):
            motions = plan_touch(arm.calibration, int(pose.platform or 0), pose, arm.settings)
            check_motions(motions, arm.calibration, arm.settings)
            checked.append((planned, pose))
            if t == 0:
                for motion in motions:
                    echo(motion.describe())
    echo(f"dry run: {len(checked)} initial touches of {len(plan.trials)} trial(s) planned and "
         f"within the limits (workspace, force <= {arm.settings.max_force_n} N, dynamics <= "
         f"{arm.settings.max_dynamics_factor}); nothing moved")
    return checked


def dry_run(protocol: str | Path, matched_to: str | Path | None = None,
            echo: Callable[[str], None] = print, overrides: list[str] | None = None) -> int:
    """``tart robot run PROTOCOL --dry-run``: :func:`dry_run_plan`, exit status 0."""
    dry_run_plan(protocol, matched_to, echo, overrides)
    return 0
