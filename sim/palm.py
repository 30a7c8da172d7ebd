"""The hand's MJCF around its fingers (sim.fingers): the forearm and the wrist, the palm with
the drives' sliders and cables, the thumb on its A/A hinge, the tendons and the motors."""

from __future__ import annotations

import math
from collections.abc import Mapping

from grasplab.sim.fingers import Place, finger_xml, stiction_xml
from grasplab.sim.hand import (
    DRIVE_FINGERS,
    HAND_CONAFFINITY,
    HAND_CONTYPE,
    WRIST_AXIS,
    HandParams,
)


def _v(x: tuple[float, ...] | list[float]) -> str:
    return " ".join(f"{c:.6g}" for c in x)


def _thumb_quat(back_deg: float) -> tuple[float, float, float, float]:
    """Orientation of the thumb's local frame: local +x along the open thumb, local +y
    flexion axis, so that flexing swings the tip toward the fingers (+x)."""
    b = math.radians(back_deg)
    # Columns: local x = (-sin b, 0, -cos b), local y = (0, -1, 0), local z = (-cos b, 0, sin b).
    m = [
        [-math.sin(b), 0.0, -math.cos(b)],
        [0.0, -1.0, 0.0],
        [-math.cos(b), 0.0, math.sin(b)],
    ]
    # Rotation matrix (rows = world axes, columns = local axes) to a wxyz quaternion.
    tr = m[0][0] + m[1][1] + m[2][2]
    if tr > 0:
        s = math.sqrt(tr + 1.0) * 2
        return (0.25 * s, (m[2][1] - m[1][2]) / s, (m[0][2] - m[2][0]) / s, (m[1][0] - m[0][1]) / s)
    i = max(range(3), key=lambda k: m[k][k])
    j, k = (i + 1) % 3, (i + 2) % 3
    s = math.sqrt(1.0 + m[i][i] - m[j][j] - m[k][k]) * 2
    q = [0.0, 0.0, 0.0, 0.0]
    q[0] = (m[k][j] - m[j][k]) / s
    q[i + 1] = 0.25 * s
    q[j + 1] = (m[j][i] + m[i][j]) / s
    q[k + 1] = (m[k][i] + m[i][k]) / s
    return (q[0], q[1], q[2], q[3])


def hand_body_xml(
    p: HandParams,
    pos_m: tuple[float, float, float],
    quat: tuple[float, float, float, float],
    fsr: Mapping[str, Place] | None = None,
    base_sites: bool = False,
) -> str:
    """The hand subtree: wrist hinge, palm, four fingers and the thumb chain. fsr: where
    each sensed pad's FSR sits (default_place for a finger it leaves out); base_sites: a site
    at each sensed finger's MCP joint, for a force sensor at its base (sim.sensors)."""
    hx, hy, hz = p.palm_half_m
    col = f'contype="{HAND_CONTYPE}" conaffinity="{HAND_CONAFFINITY}"'
    fsr = fsr or {}
    fingers = "".join(
        finger_xml(p, f, f.base_m, place=fsr.get(f.name), base_site=base_sites) for f in p.fingers
    )
    t = p.thumb
    lo, hi = p.thumb_aa_range_deg
    q = _thumb_quat(p.thumb_back_deg)
    thumb_chain = finger_xml(
        p,
        t,
        (0.0, 0.0, -p.thumb_metacarpal_m),
        f'quat="{_v(q)}"',
        place=fsr.get("thumb"),
        base_site=base_sites,
    )
    sliders = "".join(
        f"""
      <body name="slider_{n}" pos="{-hx * 0.5:.6g} {y:.6g} 0">
        <joint name="slider_{n}" type="slide" axis="-1 0 0" range="0 {p.slider_travel_m}"
               armature="{p.slider_mass_kg}" damping="{p.slider_damping_ns_per_m}"
               frictionloss="{p.friction.static_n}" {stiction_xml(p)}/>
        <geom type="box" size="0.004 0.003 0.003" contype="0" conaffinity="0" mass="0.002"
              rgba="0.3 0.3 0.35 1" group="3"/>
        <body name="cable_{n}">
          <joint name="cable_{n}" type="slide" axis="-1 0 0" range="-0.03 0.03"
                 stiffness="{p.cable_stiffness_n_per_m}" armature="{p.cable_mass_kg}"
                 damping="{p.cable_damping_ns_per_m}"/>
          <geom type="sphere" size="0.002" contype="0" conaffinity="0" mass="0.001"
                group="3"/>
        </body>
      </body>"""
        for n, y in (("index", 0.027), ("middle", 0.009), ("thumb", 0.018), ("ring_little", -0.018))
    )
    return f"""
  <body name="forearm" pos="{_v(pos_m)}" quat="{_v(quat)}">
    <geom name="forearm_geom" type="capsule" fromto="-0.20 0 0 -0.07 0 0" size="0.025"
          contype="0" conaffinity="0" rgba="0.55 0.55 0.6 1" mass="0.5"/>
    <body name="hand" pos="-0.045 0 0">
      <joint name="wrist" type="hinge" axis="{_v(WRIST_AXIS)}" range="-0.5 0.5" damping="0.05"/>
      <body name="palm" pos="{hx} 0 0">
        <geom name="palm_geom" type="box" size="{hx} {hy} {hz}" mass="{p.palm_mass_kg}"
              {col} condim="4" friction="{_v(p.pad_friction)}" priority="1"
              rgba="0.6 0.62 0.68 1"/>
        <site name="palm_site" pos="0 0 0" size="0.003"/>
        {sliders}
        {fingers}
        <body name="thumb_base" pos="{_v(t.base_m)}">
          <joint name="thumb_aa" type="hinge" axis="1 0 0"
                 range="{math.radians(lo):.6g} {math.radians(hi):.6g}"
                 armature="{p.aa_armature_kgm2}" damping="{p.aa_damping_nms}"
                 frictionloss="{p.friction.aa_static_nm}" {stiction_xml(p)}/>
          <geom name="thumb_meta" type="capsule" fromto="0 0 0 0 0 {-p.thumb_metacarpal_m}"
                size="{t.radius_m * 1.1:.6g}" density="{p.phalanx_density_kg_m3}" {col}
                rgba="0.7 0.7 0.74 1"/>
          {thumb_chain}
        </body>
      </body>
    </body>
  </body>"""


def hand_tendons_xml(p: HandParams) -> str:
    """Fixed tendons r1 q1 + r2 q2 - (x_s + stretch) >= -slack, slack when above, one per
    finger; the stretch is the series spring behind the slider."""
    out = []
    lo = -p.tendon_slack_m
    for drive, fingers in DRIVE_FINGERS.items():
        for f in fingers:
            r1, r2 = p.pulleys(f)
            out.append(
                f"""
    <fixed name="tendon_{f}" limited="true" range="{lo:.6g} 1" solreflimit="0.002 1"
           solimplimit="0.95 0.99 0.001">
      <joint joint="slider_{drive}" coef="-1"/>
      <joint joint="cable_{drive}" coef="-1"/>
      <joint joint="{f}_mcp" coef="{r1:.6g}"/>
      <joint joint="{f}_pip" coef="{r2:.6g}"/>
    </fixed>"""
            )
    return "".join(out)


def hand_actuators_xml(p: HandParams) -> str:
    """DC motors on the four sliders and the thumb A/A hinge (order of DOA_NAMES), and the
    wrist servo that the shake perturbation drives."""
    fmax = p.motor_force_max_n
    tmax = p.aa_torque_max_nm
    motors = [
        ("index", "slider_index", fmax),
        ("middle", "slider_middle", fmax),
        ("thumb_fe", "slider_thumb", fmax),
        ("thumb_aa", "thumb_aa", tmax),
        ("ring_little", "slider_ring_little", fmax),
    ]
    lines = [
        f'<motor name="motor_{n}" joint="{j}" ctrllimited="true" ctrlrange="{-m:g} {m:g}"/>'
        for n, j, m in motors
    ]
    lines.append(
        f'<position name="wrist_servo" joint="wrist" kp="{p.wrist_kp_nm_per_rad}" '
        f'kv="{p.wrist_kv_nms}" ctrlrange="-0.5 0.5" ctrllimited="true"/>'
    )
    return "\n    ".join(lines)
