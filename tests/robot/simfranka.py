"""A franky-sim MuJoCo Franka on loopback, with five platform boxes, for the arm tests.

franky-sim speaks the real libfranka protocol, so the code under test talks to
it through the real franky client. Two additions, both on the simulator side:

- five platform boxes in the scene (the platforms of the study);
- an external-force estimate. franky-sim reports ``O_F_ext_hat_K`` as zeros
  (it has no estimator), so a franky ``Reaction`` on ``Measure.FORCE_Z`` could
  never fire. :class:`ContactSensingRobot` fills it with the force MuJoCo's
  contact solver applies to the robot where it touches a platform (summed over
  contacts, base frame): the physical contact force, as the real robot's
  estimator approximates it. Pressing down on a platform gives a positive z
  force (the platform pushes the hand up), as on the real robot.

The robot's TCP position is sampled every 10 ms into :attr:`SimFranka.trajectory`.
"""

from __future__ import annotations

import contextlib
import dataclasses
import threading
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

PLATFORM_X = 0.5
PLATFORM_YS = (-0.16, -0.08, 0.0, 0.08, 0.16)
PLATFORM_TOP = 0.10
PLATFORM_HALF = (0.03, 0.03, 0.05)
SAMPLE_S = 0.010  # simulated seconds between two trajectory samples (10 steps of 1 ms)


@dataclass
class SimFranka:
    hostname: str
    platform_geoms: set[int]
    sim: object = None
    model: object = None
    trajectory: list[tuple[float, float, float]] = field(default_factory=list)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def positions(self) -> np.ndarray:
        with self.lock:
            return np.array(self.trajectory, dtype=float)

    def sample_count(self) -> int:
        """Trajectory samples so far: simulated time in units of :data:`SAMPLE_S`."""
        with self.lock:
            return len(self.trajectory)


def _contact_sensing_class():
    import mujoco
    from franky_sim.mujoco_simulator import FrankaMujocoRobot

    class ContactSensingRobot(FrankaMujocoRobot):
        platform_geoms: frozenset[int] = frozenset()

        @property
        def state(self):
            state = super().state
            model, data = self.model, self.data
            if model is None or data is None:
                return state
            force = np.zeros(3)
            wrench = np.zeros(6)
            for i in range(data.ncon):
                contact = data.contact[i]
                on1 = contact.geom1 in self.platform_geoms
                on2 = contact.geom2 in self.platform_geoms
                if on1 == on2:
                    continue
                mujoco.mj_contactForce(model, data, i, wrench)
                # the contact frame's rows are its axes; the force acts on geom2
                world = contact.frame.reshape(3, 3).T @ wrench[:3]
                force += world if on1 else -world
            return dataclasses.replace(
                state, O_F_ext_hat_K=(float(force[0]), float(force[1]), float(force[2]),
                                      0.0, 0.0, 0.0))

    return ContactSensingRobot


@contextlib.contextmanager
def simulated_franka() -> Iterator[SimFranka]:
    """Start franky-sim (MuJoCo, headless, loopback only) with the platforms; stop it after."""
    import mujoco
    from franky_sim import SimulationServer
    from franky_sim.mujoco_simulator import MujocoSimulator

    with MujocoSimulator() as sim:
        robot = sim.add_robot()
        robot.__class__ = _contact_sensing_class()
        for i, y in enumerate(PLATFORM_YS):
            body = ET.SubElement(sim.worldbody, "body", name=f"platform{i}",
                                 pos=f"{PLATFORM_X} {y} {PLATFORM_TOP - PLATFORM_HALF[2]}")
            ET.SubElement(body, "geom", name=f"platform{i}_geom", type="box",
                          size=" ".join(str(v) for v in PLATFORM_HALF), rgba="0.8 0.7 0.5 1",
                          solref="0.03 1")  # compliant, like fabric on a gel
        # loopback only: 127.0.0.1 first, then other 127.x addresses if it is taken
        candidates = ["127.0.0.1"] + [f"127.0.0.{k}" for k in range(2, 40)]
        with SimulationServer(sim, hostname_candidates=candidates) as server:
            geoms = {mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_GEOM, f"platform{i}_geom")
                     for i in range(5)}
            type(robot).platform_geoms = frozenset(geoms)
            handle = SimFranka(robot.hostname, geoms, sim, sim.model)
            steps = [0]

            def record(_sim) -> None:
                steps[0] += 1
                if steps[0] % round(SAMPLE_S * 1000) == 0:
                    pose = robot.state.O_T_EE
                    with handle.lock:
                        handle.trajectory.append((pose[12], pose[13], pose[14]))

            sim.register_post_step_callback(record)
            server.run_async()
            try:
                yield handle
            finally:
                server.running = False
