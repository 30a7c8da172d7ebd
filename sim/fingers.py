"""Each finger's MJCF: two phalanges on sprung hinges, and a sensed finger's pad on its silicone
cap over the FSR (sim.hand's parameters; sim.palm attaches the fingers to the palm)."""

from __future__ import annotations

import math

from grasplab.sim.hand import (
    HAND_CONAFFINITY,
    HAND_CONTYPE,
    SENSED,
    WALL_CONAFFINITY,
    Finger,
    HandParams,
)


def _v(x: tuple[float, ...] | list[float]) -> str:
    return " ".join(f"{c:.6g}" for c in x)


def stiction_xml(p: HandParams) -> str:
    """Joint attributes that make frictionloss stick (HandParams.stiction_impedance)."""
    d = p.stiction_impedance
    return f'solreffriction="0.001 1" solimpfriction="{d:.6g} {d:.6g} 0.001"'


def pad_point(u: float, length_m: float, radius_m: float) -> tuple[tuple[float, ...], ...]:
    """A point on a distal pad (a capsule along the distal body's +x from 0 to length) and
    its outward normal, in the distal body's frame: u <= 1 on the palmar (-z) face at
    u * length; beyond 1 round the tip's cap, the normal turned u - 1 rad toward the tip."""
    s, psi = (u, 0.0) if u <= 1.0 else (1.0, u - 1.0)
    n = (math.sin(psi), 0.0, -math.cos(psi))
    return (s * length_m + radius_m * n[0], 0.0, radius_m * n[2]), n


Place = tuple[tuple[float, float, float], tuple[float, float, float]]
"""Where an FSR sits: a point on the distal pad and the pad's outward normal there, in the
distal body's frame (sim.caps.fsr_places)."""


def default_place(p: HandParams, f: Finger) -> Place:
    """An FSR placed 0.7 along the pad's palmar face (before a grasp places it)."""
    point, n = pad_point(0.7, f.distal_m, f.radius_m * p.pad_radius_ratio)
    return (point[0], point[1], point[2]), (n[0], n[1], n[2])


def _unit(v: tuple[float, float, float]) -> tuple[float, float, float]:
    norm = math.sqrt(sum(c * c for c in v))
    return (v[0] / norm, v[1] / norm, v[2] / norm)


def _cap_xml(p: HandParams, f: Finger, place: Place, pad_geom: str) -> str:
    """The silicone cap: the pad geom on a body that slides along the FSR's normal and
    across it, sprung and damped, over the distal phalanx (rigid, its mass in a geom that
    does not collide). The FSR site sits at place, the slides along its normal n (pressed
    in: positive) and two directions across it (toward the tip, and n x that)."""
    r_pad = f.radius_m * p.pad_radius_ratio
    point, n = place
    inward = (-n[0], -n[1], -n[2])
    dot = n[0]  # the tip's direction (the pad's +x) less its part along n
    tip = (1.0 - dot * n[0], -dot * n[1], -dot * n[2]) if abs(dot) < 0.99 else (0.0, 0.0, 1.0)
    t1 = _unit(tip)
    t2 = (n[1] * t1[2] - n[2] * t1[1], n[2] * t1[0] - n[0] * t1[2], n[0] * t1[1] - n[1] * t1[0])
    k_n = p.cap_normal_n_per_m
    k_t = k_n * p.cap_shear_ratio
    c_n, c_t = p.cap_damping_ns_per_m(k_n), p.cap_damping_ns_per_m(k_t)
    arm = p.cap_mass_kg - 0.001  # the cap's 1 g is its geom's; the rest is armature
    # Every slide starts at rest (qpos 0): the pad sits where the rigid pad did. No range:
    # MuJoCo's joint limits are soft on a 3 g body, and the springs carry every load the
    # hand meets (20 N presses a cap 1.25 mm, within its 2.5 mm).
    slides = (
        (f"{f.name}_cap_n", inward, k_n, c_n),
        (f"{f.name}_cap_t1", t1, k_t, c_t),
        (f"{f.name}_cap_t2", t2, k_t, c_t),
    )
    joints = "".join(
        f"""
          <joint name="{name}" type="slide" axis="{_v(axis)}" limited="false"
                 stiffness="{k:.6g}" damping="{c:.6g}" armature="{arm:.6g}"/>"""
        for name, axis, k, c in slides
    )
    return f"""
        <geom name="{f.name}_phalanx" type="capsule" fromto="0 0 0 {f.distal_m} 0 0"
              size="{r_pad * 0.9:.6g}" density="{p.phalanx_density_kg_m3}" contype="0"
              conaffinity="0" group="3"/>
        <site name="{f.name}_fsr" pos="{_v(point)}" size="0.00254"/>
        <body name="{f.name}_cap">{joints}
          {pad_geom}
        </body>"""


def finger_xml(
    p: HandParams,
    f: Finger,
    pos: tuple[float, ...],
    quat: str = "",
    place: Place | None = None,
    base_site: bool = False,
) -> str:
    """Two bodies, MCP and PIP hinges about local y; phalanges along local +x; a sensed
    finger's pad on its silicone cap (_cap_xml), its FSR at place (default_place if None);
    with base_site, a sensed finger's site at its MCP joint (its base force sensor)."""
    mcp = f"{f.name}_mcp"
    pip = f"{f.name}_pip"
    # k1 = K r1 and k2 = K r2 / c with rest angles -p and -c p make the unloaded finger
    # close along q2 = c q1 (c = pip_curl_ratio): r_i F = k_i (q_i - ref_i) for both joints.
    c = p.pip_curl_ratio
    r1, r2 = p.pulleys(f.name)
    k1 = p.spring_per_pulley_nm_per_rad_m * r1
    k2 = p.spring_per_pulley_nm_per_rad_m * r2 / c
    ref1, ref2 = -p.spring_preload_rad, -p.spring_preload_rad * c
    col = f'contype="{HAND_CONTYPE}" conaffinity="{HAND_CONAFFINITY}"'
    pad_fr = _v(p.pad_friction)
    r = f.radius_m
    sensed = f.name in SENSED
    # A cap weighs its 1 g of silicone; the phalanx under it is _cap_xml's.
    inertia = 'mass="0.001"' if sensed else f'density="{p.phalanx_density_kg_m3}"'
    pad_col = col
    if sensed:  # it also meets a giving wall's plates
        pad_col = f'contype="{HAND_CONTYPE | WALL_CONAFFINITY}" conaffinity="{HAND_CONAFFINITY}"'
    pad = f"""<geom name="{f.name}_pad" type="capsule" fromto="0 0 0 {f.distal_m} 0 0"
              size="{r * p.pad_radius_ratio:.6g}" {inertia} {pad_col}
              condim="4"
              friction="{pad_fr}" priority="1" solref="0.004 1" solimp="0.95 0.99 0.001"
              rgba="0.85 0.72 0.62 1"/>"""
    pad = _cap_xml(p, f, place or default_place(p, f), pad) if sensed else pad
    # The tip site (the controllers' fingertip point) sits on the palmar (-z local) face.
    base = ""
    if base_site and sensed:
        base = f'<site name="{f.name}_base" pos="0 0 0" size="0.002"/>\n      '
    return f"""
    <body name="{f.name}_prox" pos="{_v(pos)}" {quat}>
      <joint name="{mcp}" type="hinge" axis="0 1 0" range="0 {math.radians(p.mcp_range_deg):.6g}"
             stiffness="{k1:.6g}" springref="{ref1:.6g}" damping="0.002"
             frictionloss="{p.joint_friction_nm:.6g}" {stiction_xml(p)}
             armature="1e-5"/>
      {base}<geom name="{f.name}_prox_geom" type="capsule" fromto="0 0 0 {f.proximal_m} 0 0"
            size="{r}" density="{p.phalanx_density_kg_m3}" {col} condim="4"
            friction="{pad_fr}" priority="1" rgba="0.75 0.75 0.78 1"/>
      <body name="{f.name}_dist" pos="{f.proximal_m} 0 0">
        <joint name="{pip}" type="hinge" axis="0 1 0" range="0 {math.radians(p.pip_range_deg):.6g}"
               stiffness="{k2:.6g}" springref="{ref2:.6g}" damping="0.002"
               frictionloss="{p.joint_friction_nm:.6g}" {stiction_xml(p)}
               armature="1e-5"/>
        {pad}
        <site name="{f.name}_tip" pos="{f.distal_m * 0.7:.6g} 0 {-r:.6g}" size="0.002"/>
      </body>
    </body>"""
