"""The whole scene's MJCF: the hand (sim.palm), the object (sim.surfaces) on its support, the
probe (sim.probe), the floor and the sensors (sim.sensordata).

Physics settings are those DESIGN.md measured to hold a friction grasp: 0.5 ms step,
implicitfast, elliptic cones with impratio 10-100, condim 4 pads with priority, solref 0.004.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from grasplab.sim.fingers import Place
from grasplab.sim.objects import WALL_MASS_KG, ObjectSpec
from grasplab.sim.palm import hand_actuators_xml, hand_body_xml, hand_tendons_xml
from grasplab.sim.probe import probe_actuators_xml, probe_body_xml
from grasplab.sim.scene import (
    FLOOR_CONTYPE,
    FREE_AWAY_M,
    HAND_POS_M,
    HAND_QUAT,
    OBJ_CONTYPE,
    SUPPORT_FRICTION,
    SUPPORT_HALF_M,
    GraspPlan,
    SceneConfig,
)
from grasplab.sim.sensordata import sensors_xml
from grasplab.sim.surfaces import (
    SKIN_TILE_MASS_KG,
    Axis,
    SkinPlace,
    object_geom_xml,
    skin_excludes_xml,
    skin_tiles,
    skin_xml,
    wall_excludes_xml,
    wall_xml,
)


def _v4(q: tuple[float, float, float, float]) -> str:
    return " ".join(f"{c:.8g}" for c in q)


def _placement_quat(yaw_deg: float, tilt_deg: float) -> tuple[float, float, float, float]:
    """The object's orientation: turned yaw about the vertical, then tilted about world x."""
    y, t = math.radians(yaw_deg) / 2.0, math.radians(tilt_deg) / 2.0
    # q_tilt (about x) * q_yaw (about z), wxyz.
    cy, sy, ct, st = math.cos(y), math.sin(y), math.cos(t), math.sin(t)
    return (ct * cy, st * cy, -st * sy, ct * sy)


def _lowest_point_m(o: ObjectSpec, tilt_deg: float) -> float:
    """How far below its centre the object reaches when tilted about a horizontal axis."""
    t = math.radians(tilt_deg)
    if o.shape == "sphere":
        return o.size_m[0]
    if o.shape == "cylinder":
        r, h = o.size_m[0], o.size_m[1]
        return h * math.cos(t) + r * abs(math.sin(t))
    if o.shape == "box":
        return o.size_m[2] * math.cos(t) + o.size_m[1] * abs(math.sin(t))
    a, c = o.size_m[1], o.size_m[2]  # ellipsoid semi-axes across (y) and along (z) the tilt
    return math.sqrt((c * math.cos(t)) ** 2 + (a * math.sin(t)) ** 2)


def scene_xml(
    cfg: SceneConfig,
    plan: GraspPlan,
    fsr: Mapping[str, Place] | None = None,
    walls: Mapping[str, Axis] | None = None,
    skins: Mapping[str, SkinPlace] | None = None,
) -> str:
    """MJCF of the whole scene; the object starts at its planned place, welded to the palm.
    fsr: where each sensed pad's FSR sits (sim.caps.touch_places; default_place without);
    walls: where a giving wall meets each sensed pad (the same; a rigid wall without);
    skins: where each sensed pad meets a soft object's skin (the same; soft_model "skin")."""
    p = cfg.hand
    o = cfg.obj
    walls = walls if o.wall is not None and walls else None
    skins = skins if o.skin is not None and cfg.soft_model == "skin" and skins else None
    tiles = sum(len(skin_tiles(o, place)) for place in skins.values()) if skins else 0
    mass = o.mass_kg * cfg.mass_scale - (WALL_MASS_KG * len(walls) if walls else 0.0)
    mass -= SKIN_TILE_MASS_KG * tiles
    # Palm frame to world: a quarter turn about x, (x, y, z) -> (x, -z, y).
    ox, oy, oz = plan.object_pos_palm_m
    away = FREE_AWAY_M if cfg.start == "free" else (0.0, 0.0, 0.0)
    px = HAND_POS_M[0] + ox + cfg.offset_m[0] + away[0]
    py = HAND_POS_M[1] - oz + cfg.offset_m[1] + away[1]
    pz = HAND_POS_M[2] + oy + cfg.offset_m[2] + away[2]
    fr = o.friction * cfg.friction_scale
    quat = _placement_quat(cfg.yaw_deg, cfg.tilt_deg)
    sx, sy, sz = SUPPORT_HALF_M
    # The support's top meets the object's lowest point (the object may be tilted).
    support_z = pz - _lowest_point_m(o, cfg.tilt_deg) - sz
    return f"""
<mujoco model="grasplab_{o.name}_{cfg.grasp}">
  <compiler angle="radian" autolimits="true"/>
  <!-- Newton at tolerance 1e-8: the loosest at which a hold's forces converge (4 mN from
       1e-10; 1e-6 moves them 0.9 N and takes more iterations a step, not fewer); a step
       takes 2.5-2.8 iterations on average, at most 26, so the cap of 100 never binds. The
       convex collision's 35 iterations end on their tolerance: 20 give the same depths to
       2 nm, and no measurable time (the curves: app.batch.bench.convergence). -->
  <option timestep="0.0005" integrator="implicitfast" cone="elliptic" tolerance="1e-8"
          impratio="{cfg.impratio:g}" noslip_iterations="{cfg.noslip_iterations}"/>
  <visual><global offwidth="640" offheight="480"/></visual>
  <worldbody>
    <light pos="0 0 1.5" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="0.6 0.6 0.01" contype="{FLOOR_CONTYPE}"
          conaffinity="{OBJ_CONTYPE}" rgba="0.85 0.85 0.8 1"/>
    {hand_body_xml(p, HAND_POS_M, HAND_QUAT, fsr, base_sites=cfg.force_sensor == "base-ft")}
    <body name="object" pos="{px:.6g} {py:.6g} {pz:.6g}" quat="{_v4(quat)}">
      <freejoint name="object_free"/>
      {object_geom_xml(o, fr, mass)}{wall_xml(o, fr, walls) if walls else ""}{
        skin_xml(o, fr, skins) if skins else ""
    }
    </body>
    <body name="support" mocap="true" pos="{px:.6g} {py:.6g} {support_z:.6g}">
      <geom name="support_geom" type="box" size="{sx} {sy} {sz}" contype="{FLOOR_CONTYPE}"
            conaffinity="{OBJ_CONTYPE}" friction="{SUPPORT_FRICTION} 0.005 0.0001"
            rgba="0.5 0.45 0.4 1"/>
    </body>
    {probe_body_xml(cfg.probe)}
  </worldbody>
  {wall_excludes_xml(walls) if walls else ""}{skin_excludes_xml(skins) if skins else ""}
  <tendon>{hand_tendons_xml(p)}
  </tendon>
  <equality>
    <weld name="hold" body1="object" body2="palm" solref="0.004 1"/>
  </equality>
  <actuator>
    {hand_actuators_xml(p)}
    {probe_actuators_xml(cfg.probe)}
  </actuator>
  <sensor>
    {sensors_xml(walls, cfg.force_sensor, skin=bool(skins))}
  </sensor>
</mujoco>"""
