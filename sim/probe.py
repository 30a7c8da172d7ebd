"""The probe: seed 000's "thin, cylindrical probe" on a KUKA arm, as a tool body in the scene
on three servoed slides (sim.perturb.ProbeArm), and its strokes in the world."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from grasplab.core.register import Uses, assumed, declare
from grasplab.sim import vec3
from grasplab.sim.objects import ObjectSpec
from grasplab.sim.perturb import DIRECTIONS, ProbeArm, ProbePush
from grasplab.sim.scene import OBJ_CONTYPE, PROBE_CONTYPE

PROBE_RADIUS_M = 0.003
PROBE_PARK_M = (0.3, 0.3, 0.05)  # where the probe waits between pushes, away from the hand
PROBE_JOINTS = ("probe_x", "probe_y", "probe_z")  # the tool's slides; z along its shaft
# Its contacts: the arm's control mode is not given.
PROBE_FRICTION = declare(
    "probe.friction",
    0.2,
    "",
    assumed("not given; a smooth metal or plastic probe tip"),
    uses=Uses(when=("push",)),
)
PROBE_CONTACT_S = declare(
    "probe.contact_timeconst",
    0.02,
    "s",
    assumed("the arm's stiffness is not given; MuJoCo's default, about 3 N/mm on the egg"),
    uses=Uses(when=("push",)),
)


def _v3(v: tuple[float, float, float]) -> str:
    return " ".join(f"{x:.6g}" for x in v)


def _probe_joints_xml() -> str:
    """The arm's tool frame: three slides along the body's own axes, which Probe turns so
    that its z points back along each push (the shaft behind the tip)."""
    axes = ("1 0 0", "0 1 0", "0 0 1")
    joints = zip(PROBE_JOINTS, axes, strict=True)
    return "\n      ".join(f'<joint name="{n}" type="slide" axis="{a}"/>' for n, a in joints)


def probe_actuators_xml(arm: ProbeArm) -> str:
    """The arm's Cartesian impedance on each slide (sim.perturb.ProbeArm): a spring-damper
    to the commanded point, force-limited."""
    k, d, f = arm.stiffness_n_per_m, arm.damping_ns_per_m, arm.force_limit_n
    return "\n    ".join(
        f'<position name="{n}" joint="{n}" kp="{k:.6g}" kv="{d:.6g}" forcelimited="true" '
        f'forcerange="{-f:.6g} {f:.6g}"/>'
        for n in PROBE_JOINTS
    )


def probe_body_xml(arm: ProbeArm) -> str:
    """The tool: a capsule on its three slides, parked away from the hand, its weight
    compensated (the arm carries it)."""
    return f"""<body name="probe" pos="{_v3(PROBE_PARK_M)}" gravcomp="1">
      {_probe_joints_xml()}
      <geom name="probe_geom" type="capsule" fromto="0 0 0 0 0 0.08" size="{PROBE_RADIUS_M}"
            contype="{PROBE_CONTYPE}" conaffinity="{OBJ_CONTYPE}" rgba="0.2 0.4 0.9 1"
            condim="3" friction="{PROBE_FRICTION} 0.005 0.0001" priority="3"
            solref="{PROBE_CONTACT_S:.6g} 1" mass="{arm.mass_kg:.6g}"/>
    </body>"""


class Probe:
    """The probe in one world: each push's start and stroke, the arm's travel and force.

    Args:
        model, data: the world's.
        object_body: the object's body id.
        obj: the object (where its faces are).
    """

    def __init__(
        self, model: mujoco.MjModel, data: mujoco.MjData, object_body: int, obj: ObjectSpec
    ) -> None:
        m = model
        self.model, self.data = model, data
        self._obj_body, self._obj = object_body, obj
        self._body = m.body("probe").id
        joints = [m.joint(j).id for j in PROBE_JOINTS]
        self._qpos = np.array([int(m.jnt_qposadr[j]) for j in joints])
        self._dofs = np.array([int(m.jnt_dofadr[j]) for j in joints])
        self._act = np.array([m.actuator(j).id for j in PROBE_JOINTS])
        self.origin: np.ndarray | None = None  # where the push started
        self.reset()

    def reset(self) -> None:
        """Parked, with nothing measured."""
        self.park()
        self.u = np.zeros(3)  # the unit direction the push moves along
        self.travel_max_m = 0.0  # the most of travel_m and force_n over the trial
        self.force_max_n = 0.0

    def push(self, p: ProbePush, t: float) -> bool:
        """Command the arm along the push's stroke (sim.perturb.ProbeArm: the tool follows
        through its spring-damper, so it lags and stalls against a grasp that resists); True
        while the push is still going on."""
        m, d = self.model, self.data
        if self.origin is None:
            u0 = np.array(DIRECTIONS[p.direction])
            a = np.array([u0[1], u0[2], u0[0]]) if abs(u0[2]) < 0.9 else np.array([1.0, 0, 0])
            b = np.cross(u0, a)
            u = u0 + math.tan(p.tilt_rad[0]) * a + math.tan(p.tilt_rad[1]) * b
            u /= vec3.norm(u)  # not np.linalg.norm: BLAS's digits differ by CPU (sim.vec3)
            # Start gap_m short of the object's face along u, offset across it.
            o = self._obj
            ext = abs(u0[0]) * o.half_extent(0) + abs(u0[1]) * o.half_extent(1)
            ext += abs(u0[2]) * o.half_extent(2)
            centre = d.xpos[self._obj_body]
            start = centre - u * (ext + PROBE_RADIUS_M + p.gap_m)
            start = start + p.offset_m[0] * a + p.offset_m[1] * b
            self.origin, self.u = start, u
            # The tool frame: its z (the shaft, behind the tip) onto -u; it pushes along -z.
            quat = np.zeros(4)
            mujoco.mju_quatZ2Vec(quat, -u)
            m.body_pos[self._body] = start
            m.body_quat[self._body] = quat
            d.qpos[self._qpos] = 0.0
            d.qvel[self._dofs] = 0.0
        if t >= p.end_s:
            self.park()
            return False
        act = self._act
        d.ctrl[act] = 0.0
        d.ctrl[act[2]] = -p.travel(t)
        self.travel_m = -float(d.qpos[self._qpos[2]])
        self.force_n = -float(d.actuator_force[act[2]])
        self.travel_max_m = max(self.travel_max_m, self.travel_m)
        self.force_max_n = max(self.force_max_n, self.force_n)
        return True

    def park(self) -> None:
        """The probe back to its place away from the hand, at rest."""
        m, d = self.model, self.data
        m.body_pos[self._body] = PROBE_PARK_M
        m.body_quat[self._body] = (1.0, 0.0, 0.0, 0.0)
        d.qpos[self._qpos] = 0.0
        d.qvel[self._dofs] = 0.0
        d.ctrl[self._act] = 0.0
        self.origin = None
        self.travel_m = 0.0  # how far the probe's tip has moved along the push, m
        self.force_n = 0.0  # the arm's force along the push, N
