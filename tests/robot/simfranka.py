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

The platforms are gel-like by default (:class:`GelPad`): each box carries a pad on
a vertical slide joint with a linear spring, so the force on the sensor rises over
millimetres, ``stiffness_n_per_mm`` newtons per millimetre of indentation, until the
pad is compressed by its ``thickness_mm`` and bottoms out on the box. The spring's
stiffness is an assumption about the GelSight Mini's elastomer, not a measurement; see
:data:`GEL` and ``docs/robot-hardware.md``. ``simulated_franka(gel=None)`` gives the
old scene: bare boxes whose contact is far stiffer than a gel (tens of newtons within a
fraction of a millimetre).

One correction to franky-sim's server (:func:`_hold_on_disconnect`): when a client
hung up, it replaced the joint targets it was holding by the measured joint angles. Its
arm reaches a Cartesian target only because the held targets carry an offset that
balances the difference between its model's gravity and MuJoCo's, so without it the
arm sagged 4-11 mm within a few tens of milliseconds of every disconnect (the cause of
the flaky "ends at the safe height" checks: ``tart robot run`` closes the arm, and the
last sample either beat the sag or did not). A real Franka holds its pose when the
client lets go; so does the patched server.

The robot's TCP position is sampled every 10 ms into :attr:`SimFranka.trajectory`, with
the contact force on it at that step (:meth:`SimFranka.forces`).
"""

from __future__ import annotations

import contextlib
import dataclasses
import threading
import xml.etree.ElementTree as ET
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

PLATFORM_X = 0.5
PLATFORM_YS = (-0.16, -0.08, 0.0, 0.08, 0.16)
PLATFORM_TOP = 0.10
PLATFORM_HALF = (0.03, 0.03, 0.05)
SAMPLE_S = 0.010  # simulated seconds between two trajectory samples (10 steps of 1 ms)
TCP_ABOVE_CONTACT = 0.0089
"""Height (m) of franky-sim's TCP above a surface its fingertips just touch (gel facing down),
measured in this scene: where the force along z, extrapolated from 1 and 2 mm deeper, is zero."""


@dataclass(frozen=True)
class GelPad:
    """A gel-like pad on top of each platform: a sprung slab on a vertical slide joint.

    The pad's top is at :data:`PLATFORM_TOP` (where the bare box's top was), the box
    under it is ``thickness_mm`` lower. Pressing the pad down by ``d`` mm takes
    ``stiffness_n_per_mm * d`` newtons (plus ``damping_n_s_per_mm`` times the speed)
    until it reaches the box (the joint's range), where it is as stiff as the bare box.
    The pad has gravity compensation, so at rest it presses on nothing.
    """

    stiffness_n_per_mm: float = 5.0
    thickness_mm: float = 4.0
    damping_n_s_per_mm: float = 0.1
    mass_kg: float = 0.2


GEL = GelPad()
"""The default pad: 5 N/mm over 4 mm. An assumption, stated in docs/robot-hardware.md:
a silicone elastomer of Young's modulus about 0.07 MPa (a Shore 00-30 silicone such as
Ecoflex 00-30, whose datasheet gives a 100 % modulus of 10 psi) over the Mini's
18.6 x 14.3 mm sensing area and about 4 mm thick, E * A / h = 0.07 MPa * 266 mm^2 /
4 mm = 4.7 N/mm, rounded to 5."""


@dataclass
class SimFranka:
    hostname: str
    platform_geoms: set[int]
    sim: object = None
    model: object = None
    trajectory: list[tuple[float, float, float, float]] = field(default_factory=list)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def positions(self) -> np.ndarray:
        """TCP positions (n x 3, base frame, m), one per :data:`SAMPLE_S` of simulated time."""
        with self.lock:
            return np.array(self.trajectory, dtype=float).reshape(-1, 4)[:, :3]

    def forces(self) -> np.ndarray:
        """The contact force along z on the robot (N) at the same samples."""
        with self.lock:
            return np.array(self.trajectory, dtype=float).reshape(-1, 4)[:, 3]

    def sample_count(self) -> int:
        """Trajectory samples so far: simulated time in units of :data:`SAMPLE_S`."""
        with self.lock:
            return len(self.trajectory)


def _contact_sensing_class():
    import mujoco
    from franky_sim.mujoco_simulator import FrankaMujocoRobot

    class ContactSensingRobot(FrankaMujocoRobot):
        platform_geoms: frozenset[int] = frozenset()
        pads: ClassVar[dict[int, tuple[int, int]]] = {}  # pad geom -> (joint, its dof)
        touched: ClassVar[dict[int, float]] = {}  # pad geom -> time of its last contact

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
                pad = contact.geom1 if on1 else contact.geom2
                if pad in self.pads:
                    self.touched[pad] = data.time
                    continue
                mujoco.mj_contactForce(model, data, i, wrench)
                # the contact frame's rows are its axes; the force acts on geom2
                world = contact.frame.reshape(3, 3).T @ wrench[:3]
                force += world if on1 else -world
            # a pad in touch (now or within the last 20 ms: box-box contacts drop out for
            # single steps) pushes back with what it transmits to its platform: its spring,
            # its damper and, pressed flat, its joint limit
            for pad, (joint, dof) in self.pads.items():
                if data.time - self.touched.get(pad, -1.0) > 0.02:
                    continue
                push = data.qfrc_spring[dof] + data.qfrc_damper[dof]
                limit = (data.efc_type == mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT) & \
                    (data.efc_id == joint)
                push += data.efc_force[limit].sum()
                force[2] += max(0.0, float(push))
            return dataclasses.replace(
                state, O_F_ext_hat_K=(float(force[0]), float(force[1]), float(force[2]),
                                      0.0, 0.0, 0.0))

    return ContactSensingRobot


def _add_platform(scene, worldbody, i: int, y: float, gel: GelPad | None) -> None:
    """Platform ``i``: a box whose top (or whose pad's top) is at :data:`PLATFORM_TOP`."""
    drop = 0.0 if gel is None else gel.thickness_mm / 1000.0
    body = ET.SubElement(worldbody, "body", name=f"platform{i}",
                         pos=f"{PLATFORM_X} {y} {PLATFORM_TOP - drop - PLATFORM_HALF[2]}")
    size = " ".join(str(v) for v in PLATFORM_HALF)
    if gel is None:
        # the old scene: a bare box, its contact a little softened (still tens of N per mm)
        ET.SubElement(body, "geom", name=f"platform{i}_geom", type="box", size=size,
                      rgba="0.8 0.7 0.5 1", solref="0.03 1")
        return
    ET.SubElement(body, "geom", name=f"platform{i}_geom", type="box", size=size,
                  rgba="0.8 0.7 0.5 1")
    half = drop / 2.0
    # the pad's centre sits half its thickness above the box top; it slides down by at most
    # its thickness, against a linear spring (N/m, N s/m); its contact with the hand is made
    # stiff (impedance close to 1) so the spring sets most of the compliance
    pad = ET.SubElement(body, "body", name=f"platform{i}_gel",
                        pos=f"0 0 {PLATFORM_HALF[2] + half}", gravcomp="1")
    ET.SubElement(pad, "joint", name=f"platform{i}_gel_joint", type="slide", axis="0 0 1",
                  range=f"{-drop} 0", limited="true",
                  stiffness=str(gel.stiffness_n_per_mm * 1000.0),
                  damping=str(gel.damping_n_s_per_mm * 1000.0))
    # a disc, not a box: box-on-box contacts with the fingertips chatter (the pad bounced
    # between them at a standstill, +-0.7 N); the disc holds a steady force (+-0.1 N)
    ET.SubElement(pad, "geom", name=f"platform{i}_pad", type="cylinder",
                  size=f"{PLATFORM_HALF[0]} {half}", mass=str(gel.mass_kg),
                  rgba="0.3 0.6 0.9 1", solref="0.02 1", solimp="0.95 0.99 0.0005")
    # the joint's range, not a contact, stops the pad at the box (MuJoCo does not filter a
    # child from a parent that is welded to the world)
    ET.SubElement(scene.find("contact"), "exclude", body1=f"platform{i}",
                  body2=f"platform{i}_gel")


def surface_calibration(hostname: str | None = None, hover_height: float = 0.02,
                        error_m: float = 0.0):
    """A calibration whose contacts are where the fingertips touch the platforms (plus
    ``error_m``), as a careful operator would record them, without guiding."""
    from robot.arm.calibration import calibrate_from_poses

    return calibrate_from_poses(
        [((PLATFORM_X, y, PLATFORM_TOP + TCP_ABOVE_CONTACT + error_m), (1.0, 0.0, 0.0, 0.0))
         for y in PLATFORM_YS], hover_height=hover_height, robot=hostname)


def _hold_on_disconnect(server) -> None:
    """Keep holding the last joint targets when a client disconnects (see the module
    docstring); the very first reset (no targets yet) still holds the measured angles."""
    reset = server._reset_state

    def _reset_state() -> None:
        held = server._FrankaRobotServer__holding_q
        reset()
        if held is not None:
            server._FrankaRobotServer__holding_q = held

    server._reset_state = _reset_state


@contextlib.contextmanager
def simulated_franka(gel: GelPad | None = GEL) -> Iterator[SimFranka]:
    """Start franky-sim (MuJoCo, headless, loopback only) with the platforms; stop it after.

    ``gel`` puts a :class:`GelPad` on every platform; ``None`` gives bare, stiff boxes.
    """
    import mujoco
    from franky_sim import SimulationServer
    from franky_sim.mujoco_simulator import MujocoSimulator

    with MujocoSimulator() as sim:
        robot = sim.add_robot()
        robot.__class__ = _contact_sensing_class()
        for i, y in enumerate(PLATFORM_YS):
            _add_platform(sim.scene, sim.worldbody, i, y, gel)
        # loopback only: 127.0.0.1 first, then other 127.x addresses if it is taken
        candidates = ["127.0.0.1"] + [f"127.0.0.{k}" for k in range(2, 40)]
        with SimulationServer(sim, hostname_candidates=candidates) as server:
            geoms = {mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_GEOM, f"platform{i}_{part}")
                     for i in range(5) for part in ("geom", "pad")}
            geoms.discard(-1)
            type(robot).platform_geoms = frozenset(geoms)
            pads = {}
            for i in range(5 if gel is not None else 0):
                joint = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_JOINT,
                                          f"platform{i}_gel_joint")
                pad = mujoco.mj_name2id(sim.model, mujoco.mjtObj.mjOBJ_GEOM, f"platform{i}_pad")
                pads[pad] = (joint, int(sim.model.jnt_dofadr[joint]))
            type(robot).pads, type(robot).touched = pads, {}
            handle = SimFranka(robot.hostname, geoms, sim, sim.model)
            for robot_server in server.robot_servers:
                _hold_on_disconnect(robot_server)
            steps = [0]

            def record(_sim) -> None:
                steps[0] += 1
                if steps[0] % round(SAMPLE_S * 1000) == 0:
                    state = robot.state
                    pose = state.O_T_EE
                    with handle.lock:
                        handle.trajectory.append((pose[12], pose[13], pose[14],
                                                  state.O_F_ext_hat_K[2]))

            sim.register_post_step_callback(record)
            server.run_async()
            try:
                yield handle
            finally:
                server.running = False
