"""The press against franky-sim's gel-like scene: force kept near its threshold, recorded,
and a force-limit breach on a stiff platform is a fault.

The scene is :mod:`tests.robot.simfranka`'s (a sprung pad on every platform; the bare,
stiff boxes with ``gel=None``). The simulator samples the contact force on the robot every
10 ms of simulated time on its own, outside the code under test: the recorded peaks are
checked against those samples, and the overshoot bound against the threshold the arm was
given.
"""

from __future__ import annotations

import numpy as np
import pytest

franky = pytest.importorskip("franky")
pytest.importorskip("franky_sim")

from robot.arm.franka import FrankaArm, TouchSettings  # noqa: E402
from robot.core.errors import TouchAbortedError  # noqa: E402
from robot.sensors.interface import TactileReading, TouchPose  # noqa: E402
from tests.robot.simfranka import (  # noqa: E402
    PLATFORM_TOP,
    SAMPLE_S,
    TCP_ABOVE_CONTACT,
    simulated_franka,
    surface_calibration,
)

pytestmark = pytest.mark.franka

IMAGE = np.full((240, 320, 3), 7, np.uint8)
OVERSHOOT = 1.5
"""The stated bound: a press's peak force is at most 1.5 times its threshold."""


def capture() -> TactileReading:
    return TactileReading(IMAGE, 0.0, {"fabric": "F01", "pose": {}, "source": "test"})


@pytest.mark.slow
def test_the_gel_scene_gives_newtons_per_millimetre():
    """The harness itself: pressed 1 and 2 mm past first contact, the pad pushes back a few
    newtons per millimetre (a stiff box gives ten times that within a fraction of one)."""
    from tests.robot.simfranka import PLATFORM_X, PLATFORM_YS

    with simulated_franka() as sim:
        robot = franky.Robot(sim.hostname, realtime_config=franky.RealtimeConfig.Ignore)
        robot.relative_dynamics_factor = 0.3
        down = [1.0, 0.0, 0.0, 0.0]
        contact = PLATFORM_TOP + TCP_ABOVE_CONTACT
        forces = []
        # the way down to just above the pad at the arm's usual dynamics (at the presses'
        # 0.05 it took 17.8 s of simulated time), then each depth slowly
        robot.move(franky.CartesianMotion(
            franky.Affine([PLATFORM_X, PLATFORM_YS[1], contact + 0.001], down)))
        for depth_mm in (-1.0, 1.0, 2.0):
            robot.move(franky.CartesianMotion(
                franky.Affine([PLATFORM_X, PLATFORM_YS[1], contact - depth_mm / 1000], down),
                relative_dynamics_factor=0.05))
            # settle for 0.2 s of simulated time, then read the force the gel pushes back with
            start = sim.sample_count()
            while sim.sample_count() < start + 20:
                robot.state  # noqa: B018 - each read waits for the next state
            forces.append(float(robot.state.O_F_ext_hat_K[2]))
    above, one, two = forces
    assert above == 0.0
    assert 2.0 < one < 6.0 and 2.0 < two - one < 6.0, forces


PRESSES = 6
"""Presses across the force range: thresholds 3, 4, ... 8 N, every platform at least once
(twenty took 62 s of wall clock on a quiet machine and 406 s on a loaded one: the
simulator keeps real time only where it gets a core)."""


@pytest.mark.slow
def test_presses_across_the_force_range_stay_near_their_thresholds():
    settings = TouchSettings(dwell_s=0.05, dynamics_factor=0.3)  # default press: 2 mm/s
    low, high = settings.force_range_n
    last = PRESSES - 1
    with simulated_franka() as sim:
        cal = surface_calibration(sim.hostname)
        arm = FrankaArm(cal, settings=settings)
        presses = []
        for k in range(PRESSES):
            start = sim.sample_count()
            depth = 0.2 + 0.6 * k / last  # thresholds 3.0 ... 8.0 N
            reading, _ = arm.touch(k % 5, TouchPose(depth_mm=depth), capture)
            after = arm.position()
            presses.append((reading.metadata, after, sim.forces()[start:]))
    thresholds = [m["force_threshold_n"] for m, _, _ in presses]
    assert thresholds[0] == pytest.approx(low) and thresholds[-1] == pytest.approx(high)
    for k, (meta, after, sampled) in enumerate(presses):
        threshold = low + (high - low) * k / last
        assert meta["force_threshold_n"] == pytest.approx(threshold)
        descent = [e for e in arm.log if e["motion"] == "descend"][k]
        assert descent["contact"], k  # stopped by the force reaction, not the target
        assert after[2] > cal.safe_height - 0.001, k  # lifted to the safe height
        # the simulator's own samples: the gel was pressed up to the threshold, never past
        # the bound, and the arm's recorded peak is at least what the simulator saw. The
        # harness samples every SAMPLE_S (10 ms) while the force rises monotonically at
        # most 6 N/mm (the gel test's bound) x the descent speed, so the last sample before
        # the reaction lies within one sample's rise of the threshold (a brief peak after
        # it can fall between two samples: seen once, 6.37 N sampled for a 6.42 N threshold;
        # on a loaded CI machine 4.979 N for 5.105 N, 0.126 N below it: the force's rise into
        # its peak is not always the nominal slope), so the bound is two samples' nominal rise
        nominal = 6.0 * settings.press_speed_mm_s * SAMPLE_S  # N per sample: 0.12 N at 2 mm/s
        rise = 2 * nominal
        assert threshold - rise < sampled.max() <= OVERSHOOT * threshold, (k, sampled.max())
        assert meta["peak_force_n"] >= 0.97 * sampled.max(), (k, meta["peak_force_n"])
        assert meta["peak_force_n"] <= OVERSHOOT * threshold, (k, meta["peak_force_n"])
        assert meta["peak_force_n"] < settings.max_force_n
        # held at the reached depth: the force at capture is near the threshold, and the
        # sensor is a little below the calibrated contact
        assert 0.6 * threshold < meta["force_n"] <= meta["peak_force_n"], k
        assert 0.0 < meta["depth_mm"] < 4.0, (k, meta["depth_mm"])


def test_a_stiff_platform_is_a_force_limit_breach_not_a_silent_press():
    """Today's scene (bare boxes) with the old press (the whole descent at the press
    dynamics) pressed to tens of newtons; now the arm lifts and the touch aborts."""
    settings = TouchSettings(dwell_s=0.05, dynamics_factor=0.3, press_speed_mm_s=None)
    with simulated_franka(gel=None) as sim:
        cal = surface_calibration(sim.hostname)
        arm = FrankaArm(cal, settings=settings)
        captured = []
        start = sim.sample_count()
        with pytest.raises(TouchAbortedError) as err:
            arm.touch(3, TouchPose(depth_mm=0.5), lambda: captured.append(1) or capture())
        after = arm.position()
        sampled = sim.forces()[start:]
    message = str(err.value)
    assert "\n" not in message and err.value.platform == 3
    assert "over the limit max_force_n = 15 N" in message and "the arm was lifted" in message
    peak = float(message.split("peak force ")[1].split(" N")[0])
    assert peak > 15.0 and sampled.max() > 15.0  # a real breach, seen by the simulator too
    assert not captured  # no image taken at that force
    assert after[2] > cal.safe_height - 0.001
    # not retried: one descent only
    assert sum(e["motion"] == "descend" for e in arm.log) == 1
