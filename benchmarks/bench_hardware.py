"""Speed of the hardware path: GelSight frame processing and touches on the simulated Franka.

Run:  PYTHONPATH=. python benchmarks/bench_hardware.py [--touches 5] [--no-arm]

1. ``crop_resize`` (crop 0.15, resize to 320x240, BGR->RGB) per frame at the
   GelSight Mini's full resolution (3280x2464) and at 640x480: it must stay well
   under the 40 ms between two frames at 25 fps.
2. ``GelSightSensor.capture`` (flush 2 + read + process) from a lossless video file.
3. With franky and franky-sim installed: touches of the five platforms through the
   real franky client (travel, hover, rotate, press to the force threshold, dwell,
   lift), wall-clock seconds per touch and its parts.
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np


def bench_frames() -> None:
    import cv2

    from robot.sensors.gelsight import GelSightSensor, crop_resize

    rng = np.random.default_rng(0)
    for w, h in ((3280, 2464), (640, 480)):
        frame = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
        crop_resize(frame)
        times = []
        for _ in range(20):
            t = time.perf_counter()
            crop_resize(frame)
            times.append(time.perf_counter() - t)
        print(f"crop_resize {w}x{h}: median {1000 * statistics.median(times):.2f} ms/frame")
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "gel.avi"
        writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"FFV1"), 25, (640, 480))
        for k in range(64):
            writer.write(rng.integers(0, 256, (480, 640, 3), dtype=np.uint8) // (1 + k % 3))
        writer.release()
        with GelSightSensor(str(path), flush=2) as sensor:
            times = []
            for _ in range(20):
                t = time.perf_counter()
                sensor.capture()
                times.append(time.perf_counter() - t)
        print(f"capture (flush 2 + read + process) 640x480 FFV1 file: median "
              f"{1000 * statistics.median(times):.2f} ms")


def bench_arm(touches: int) -> None:
    try:
        import franky  # noqa: F401
        import franky_sim  # noqa: F401
    except ImportError:
        print("franky / franky-sim not installed: arm benchmark skipped")
        return
    from robot.arm.franka import FrankaArm, TouchSettings
    from robot.sensors.interface import TactileReading, sample_pose
    from tests.robot.simfranka import simulated_franka, surface_calibration

    image = np.zeros((240, 320, 3), np.uint8)
    with simulated_franka() as sim:
        # contacts where the fingertips touch the (gel-like) platforms, no hand guiding here
        cal = surface_calibration(hover_height=0.02)
        settings = TouchSettings(dwell_s=0.1, dynamics_factor=0.3)
        arm = FrankaArm(cal, host=sim.hostname, settings=settings)
        rng = np.random.default_rng(0)
        rows = []
        for k in range(touches):
            platform = k % 5
            before = len(arm.log)
            reading, duration = arm.touch(
                platform, sample_pose(rng, platform=platform),
                lambda: TactileReading(image, 0.0, {"fabric": "F", "pose": {}, "source": "b"}))
            parts = {e["motion"]: e["seconds"] for e in arm.log[before:]}
            rows.append((platform, duration, parts, reading.metadata))
        arm.close()
    for platform, duration, parts, meta in rows:
        print(f"touch platform {platform}: {duration:.2f} s (" +
              ", ".join(f"{k} {v:.2f}" for k, v in parts.items()) +
              f"), threshold {meta['force_threshold_n']:.2f} N, Fz at stop "
              f"{meta['force_at_stop_n']:.1f} N, peak {meta['peak_force_n']:.1f} N")
    print(f"median touch {statistics.median(r[1] for r in rows):.2f} s (dwell 0.1 s, "
          "dynamics 0.3 travel / 0.05 approach, 2 mm/s over the last 2 mm)")


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--touches", type=int, default=5)
    parser.add_argument("--no-arm", action="store_true")
    args = parser.parse_args()
    bench_frames()
    if not args.no_arm:
        bench_arm(args.touches)


if __name__ == "__main__":
    main()
