"""Where each sensed pad's FSR sits: at the point where the planned grasp first touches it;
and where a giving wall (sim.objects.Wall) meets each pad, at the same touch.

Seed 000 mounts one FSR 400 (a 5.08 mm active disc) on each sensed distal phalanx under a
silicone cap, and its grasps were sensed: the objects met the fingertips on their sensors.
It does not say where on the pad that was. The lab centres each FSR where its pad touches the
object at the plan's touch pose, the object at its planned place and orientation (not the
trial's varied one: the sensor is on the hand), so what moves a contact off the sensor is what
happens in the trial: the placement and tilt the trial draws, the fingers' rolling as they
squeeze, a push. The cap's slides follow the pad's normal there (sim.fingers._cap_xml).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from grasplab.core.register import assumed, declare
from grasplab.sim import vec3
from grasplab.sim.fingers import Place
from grasplab.sim.hand import SENSED
from grasplab.sim.mjcf import scene_xml
from grasplab.sim.objects import ObjectSpec
from grasplab.sim.scene import GraspPlan, SceneConfig
from grasplab.sim.surfaces import SkinPlace

FSR_PLACE = declare(
    "hand.fsr_place",
    "planned touch",
    "",
    assumed(
        "seed 000 does not say where on the pad its FSRs sit; its grasps were sensed, so each "
        "is centred where the planned grasp first touches its pad"
    ),
)


Axis = tuple[float, float, float]


Touch = tuple[dict[str, Place], dict[str, Axis], dict[str, SkinPlace]]


def touch_places(cfg: SceneConfig, plan: GraspPlan) -> Touch:
    """At the plan's touch pose, the object where the plan puts it (upright):

    Returns:
        each sensed pad's FSR: the pad's nearest point to the object, and the pad's outward
        normal there, in the distal body's frame;
        and, for an object whose wall gives, the wall's inward normal where each pad meets
        it (the cylinder's radial direction at the object's nearest point), in the object's
        frame (empty for a rigid object);
        and, for a soft object built with a skin (soft_model "skin"), where each pad meets
        its surface and the surface's outward normal there, in the object's frame.
    """
    m = mujoco.MjModel.from_xml_string(scene_xml(cfg, plan))
    d = mujoco.MjData(m)
    c = cfg.hand.pip_curl_ratio
    curls = {
        "index": (plan.finger_curl_rad, plan.finger_pip_rad),
        "middle": (plan.finger_curl_rad, plan.finger_pip_rad),
        "thumb": (plan.thumb_curl_rad, plan.thumb_pip_rad),
    }
    for f, (q1, q2) in curls.items():
        d.joint(f"{f}_mcp").qpos = q1
        d.joint(f"{f}_pip").qpos = c * q1 if q2 is None else q2
    d.joint("thumb_aa").qpos = plan.thumb_aa_rad
    mujoco.mj_kinematics(m, d)
    palm = d.body("palm")
    centre = vec3.add(palm.xpos, vec3.rotate(palm.xmat, plan.object_pos_palm_m))
    obj = m.joint("object_free")
    qadr = int(m.jnt_qposadr[obj.id])
    d.qpos[qadr : qadr + 3] = centre
    d.qpos[qadr + 3 : qadr + 7] = (1.0, 0.0, 0.0, 0.0)
    mujoco.mj_kinematics(m, d)
    target = m.geom("object_geom").id
    places: dict[str, Place] = {}
    walls: dict[str, Axis] = {}
    skins: dict[str, SkinPlace] = {}
    skin = cfg.obj.skin is not None and cfg.soft_model == "skin"
    for f in SENSED:
        pad = m.geom(f"{f}_pad").id
        fromto = np.zeros(6)
        mujoco.mj_geomDistance(m, d, pad, target, 0.05, fromto)
        if cfg.obj.wall is not None:  # the object is upright: its frame is the world's
            rx, ry = float(fromto[3] - centre[0]), float(fromto[4] - centre[1])
            radial = math.hypot(rx, ry)
            walls[f] = (-rx / radial, -ry / radial, 0.0)
        if skin:  # the object is upright: its frame is the world's
            skins[f] = _surface_place(cfg.obj, vec3.sub(fromto[3:6], centre))
        body = d.body(f"{f}_dist")
        local = vec3.rotate_back(body.xmat, vec3.sub(fromto[:3], body.xpos))
        # The capsule's axis runs along local +x from 0 to its length: the outward normal
        # is from the nearest axis point to the surface point.
        length = 2.0 * float(m.geom_size[pad, 1])
        axis_x = min(max(float(local[0]), 0.0), length)
        n = (float(local[0]) - axis_x, float(local[1]), float(local[2]))
        norm = math.sqrt(n[0] ** 2 + n[1] ** 2 + n[2] ** 2)
        unit = (n[0] / norm, n[1] / norm, n[2] / norm)
        places[f] = ((float(local[0]), float(local[1]), float(local[2])), unit)
    return places, walls, skins


def _surface_place(o: ObjectSpec, p: Axis) -> SkinPlace:
    """A point of the object's surface (object frame) and its outward normal there."""
    if o.shape == "sphere":
        n = vec3.unit(p)
        return vec3.scale(n, o.size_m[0]), n
    if o.shape == "box":  # the face the point lies on
        k = max(range(3), key=lambda i: abs(p[i]) / o.size_m[i])
        s = [math.copysign(1.0, p[i]) if i == k else 0.0 for i in range(3)]
        q = [s[i] * o.size_m[i] if i == k else p[i] for i in range(3)]
        return (q[0], q[1], q[2]), (s[0], s[1], s[2])
    raise ValueError(f"object {o.name!r}: a skin on a {o.shape} is not built")
