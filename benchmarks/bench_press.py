"""The press against franky-sim: force overshoot and press time, old press on the stiff
scene against the new press on the gel-like scene.

Run:  PYTHONPATH=. python benchmarks/bench_press.py [--touches 20] [--all]

For each configuration, ``--touches`` presses of the five platforms in turn, with force
thresholds spread evenly over ``force_range_n`` (3-8 N), through the real franky client
(the scene and the force estimate are those of ``tests/robot/simfranka.py``). Printed per
configuration: the overshoot ``peak force / threshold`` (median, max), the force at capture
over the threshold (median), the depth below the calibrated contact, the press time (the
approach and the descent with its stop) and the whole touch (travel to lift), each in
wall-clock and simulated seconds: franky-sim runs slower than real time on a loaded machine,
so the simulated seconds are the ones to compare across loads).

- ``before``: the old scene (bare boxes, ``solref 0.03 1``) and the old press (the whole
  descent at ``press_dynamics_factor`` 0.05 from the hover height), the force limit raised
  so that every press is measured instead of aborted;
- ``after``: the gel-like scene (:data:`tests.robot.simfranka.GEL`: 5 N/mm over 4 mm, an
  assumption, see docs/robot-hardware.md) and the new press (fast to 2 mm above the
  contact, then 2 mm/s);
- with ``--all`` also the two crossings and press speeds of 1, 4 and 8 mm/s on the gel.

Touch settings otherwise as the defaults, except dwell 0.1 s and travel dynamics 0.3.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np


def press_series(gel, settings, touches: int) -> list[dict]:
    from robot.arm.franka import FrankaArm
    from robot.sensors.interface import TactileReading, TouchPose
    from tests.robot.simfranka import SAMPLE_S, simulated_franka, surface_calibration

    image = np.zeros((240, 320, 3), np.uint8)
    rows = []
    with simulated_franka(gel=gel) as sim:
        cal = surface_calibration(sim.hostname)
        arm = FrankaArm(cal, settings=settings)
        simulated_motion: dict[str, float] = {}
        move = arm._move

        def timed_move(motion, attempt):  # simulated seconds of each motion, by name
            before = sim.sample_count()
            try:
                move(motion, attempt)
            finally:
                simulated_motion[motion.name] = (sim.sample_count() - before) * SAMPLE_S

        arm._move = timed_move
        for k in range(touches):
            platform = k % 5
            depth = 0.2 + 0.6 * k / max(1, touches - 1)  # thresholds across the range
            before, samples = len(arm.log), sim.sample_count()
            reading, duration = arm.touch(
                platform, TouchPose(depth_mm=depth),
                lambda: TactileReading(image, 0.0, {"fabric": "F", "pose": {}, "source": "b"}))
            simulated = (sim.sample_count() - samples) * SAMPLE_S
            press_sim = simulated_motion.get("approach", 0.0) + simulated_motion["descend"]
            parts = {e["motion"]: e["seconds"] for e in arm.log[before:]}
            meta = reading.metadata
            rows.append({"threshold": meta["force_threshold_n"], "peak": meta["peak_force_n"],
                         "capture": meta["force_n"], "depth": meta["depth_mm"],
                         "stop": meta["force_at_stop_n"],
                         "press_s": parts.get("approach", 0.0) + parts["descend"],
                         "press_sim_s": press_sim, "touch_s": duration,
                         "touch_sim_s": simulated})
        arm.close()
    return rows


def summary(name: str, rows: list[dict]) -> None:
    ratio = [r["peak"] / r["threshold"] for r in rows]
    capture = [r["capture"] / r["threshold"] for r in rows]
    stop = [r["stop"] / r["threshold"] for r in rows]
    print(f"{name}: n={len(rows)}  peak/threshold median {statistics.median(ratio):.2f} "
          f"max {max(ratio):.2f}  (peak max {max(r['peak'] for r in rows):.1f} N)  "
          f"at-stop/threshold median {statistics.median(stop):.2f} max {max(stop):.2f}  "
          f"capture/threshold median {statistics.median(capture):.2f}  depth median "
          f"{statistics.median(r['depth'] for r in rows):.2f} mm  press median "
          f"{statistics.median(r['press_s'] for r in rows):.2f} s wall, "
          f"{statistics.median(r['press_sim_s'] for r in rows):.2f} s simulated  touch median "
          f"{statistics.median(r['touch_s'] for r in rows):.2f} s wall, "
          f"{statistics.median(r['touch_sim_s'] for r in rows):.2f} s simulated", flush=True)


def main() -> None:
    import os

    from robot.arm.franka import TouchSettings
    from tests.robot.simfranka import GEL

    parser = argparse.ArgumentParser()
    parser.add_argument("--touches", type=int, default=20)
    parser.add_argument("--all", action="store_true")
    args = parser.parse_args()
    common = dict(dwell_s=0.1, dynamics_factor=0.3)
    # the old press: no approach, the whole descent at press_dynamics_factor; no limit
    old = TouchSettings(press_speed_mm_s=None, max_force_n=1000.0, **common)
    new = TouchSettings(**common)
    print(f"load average before: {os.getloadavg()}")
    started = time.perf_counter()
    configs = [("before: stiff scene, old press", None, old),
               ("after:  gel scene,   new press", GEL, new)]
    if args.all:
        configs += [("stiff scene, new press", None, TouchSettings(max_force_n=1000.0, **common)),
                    ("gel scene,   old press", GEL, TouchSettings(press_speed_mm_s=None,
                                                                  max_force_n=1000.0, **common))]
        configs += [(f"gel scene, new press at {v:g} mm/s", GEL,
                     TouchSettings(press_speed_mm_s=v, max_force_n=1000.0, **common))
                    for v in (1.0, 4.0, 8.0)]
    for name, gel, settings in configs:
        summary(name, press_series(gel, settings, args.touches))
    print(f"load average after: {os.getloadavg()}; {time.perf_counter() - started:.0f} s")


if __name__ == "__main__":
    main()
