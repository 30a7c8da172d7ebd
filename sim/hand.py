"""The IH2-style hand built in code: palm, five two-phalanx fingers, tendon sliders, springs.

Dimensions are those of an adult hand (the IH2 is human-sized; seed 000 Figure 4). In the palm
frame the palm faces -z, fingers point along +x and flex toward -z, the index on the +y side;
the thumb stands upright off the middle of the palm and flexes toward the fingers, its
abduction/adduction hinge along the palm's long axis. The scene turns the hand on its side
(palm vertical), as the IH2 holds the cup and the highlighter in seed 000 Figure 8.

Each flexion drive is a slider pulling a tendon over the MCP and PIP pulleys, so once its
slack is taken up x_s = slack + r1 q1 + r2 q2 (seed 000 eq. 9 with q0 = 0). The tendon is a cable: a
one-sided limit behind a series spring (tendon and silicone-cap compliance), slack when the
fingers are pushed closed. Preloaded torsion springs open the fingers (T_e of seed 000 eq. 10).

The sensed pads (thumb, index, middle) wear silicone caps (seed 000 Fig. 4b): each pad is a
body on a sprung, damped normal slide and two shear slides over the distal phalanx, and the
FSR under it reads the cap's spring force (sim.tick.sense_hand).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from grasplab.core.register import Uses, assumed, calibrated, declare
from grasplab.sim.drive import DriveFriction

# Contact filtering: the hand touches only the object; see sim/scene.py for the other bits.
# The transmission fitted to seed 000 Table 3 (sim.kinematics; `grasplab calibrate` fits it
# again and says whether the shipped values are the fit).
KINEMATICS_FIT = (
    "seed 000 Table 3's slider positions where the fingers stop on the four objects (index "
    "and thumb, one least squares with the other kinematic entries; grasplab calibrate)"
)
HAND_CONTYPE, HAND_CONAFFINITY = 1, 2
# A giving wall's plates (sim.scene._wall_xml) meet only the sensed pads, which carry this bit.
WALL_CONAFFINITY = 16


@dataclass(frozen=True)
class Finger:
    """One two-phalanx finger.

    Attributes:
        name: finger name (thumb, index, middle, ring, little).
        base_m: MCP hinge position in the palm frame, m.
        proximal_m: proximal phalanx length, MCP to PIP, m.
        distal_m: distal phalanx length, PIP to tip centre, m.
        radius_m: phalanx radius, m.
    """

    name: str
    base_m: tuple[float, float, float]
    proximal_m: float
    distal_m: float
    radius_m: float


def _default_fingers() -> tuple[Finger, ...]:
    return (
        Finger("index", (0.045, 0.027, -0.004), 0.045, 0.032, 0.0085),
        Finger("middle", (0.045, 0.009, -0.004), 0.048, 0.034, 0.0085),
        Finger("ring", (0.045, -0.009, -0.004), 0.045, 0.032, 0.0080),
        Finger("little", (0.043, -0.027, -0.004), 0.036, 0.027, 0.0075),
    )


@dataclass(frozen=True)
class HandParams:
    """Every dimension, mass and drive constant of the hand (SI units)."""

    palm_half_m: tuple[float, float, float] = (0.045, 0.040, 0.012)
    fingers: tuple[Finger, ...] = field(default_factory=_default_fingers)
    thumb: Finger = Finger("thumb", (0.0, 0.018, -0.012), 0.035, 0.030, 0.0095)
    thumb_metacarpal_m: float = 0.018
    """Fixed thumb segment from the A/A hinge down to the thumb MCP, m."""
    thumb_back_deg: float = 0.0
    """Open thumb angle behind the vertical, toward the wrist, deg."""
    thumb_aa_range_deg: tuple[float, float] = (-10.0, 60.0)
    mcp_range_deg: float = 95.0
    pip_range_deg: float = 100.0
    pulley_mcp_m: float = declare(
        "hand.pulley_r1",
        0.00954,
        "m",
        calibrated(KINEMATICS_FIT),
    )
    """r1, MCP pulley radius of the index, middle, ring and little (seed 000 eq. 9), m."""
    pulley_pip_m: float = declare(
        "hand.pulley_r2",
        0.007155,
        "m",
        calibrated(f"r1 * 0.75 (r2 < r1, as in the IH2; the ratio assumed); {KINEMATICS_FIT}"),
    )
    """r2, their PIP pulley radius (seed 000 eq. 9), m."""
    thumb_pulley_scale: float = declare(
        "hand.thumb_pulley_scale",
        1.79,
        "",
        calibrated(KINEMATICS_FIT),
    )
    """The thumb's pulleys over the fingers' (the IH2's thumb flexes through its own
    transmission)."""
    tendon_slack_m: float = declare(
        "hand.tendon_slack",
        0.00561,
        "m",
        calibrated(f"{KINEMATICS_FIT}, less the PD's stop past the touch"),
    )
    """Slider travel from encoder 0 (totally open) before a tendon is taut: seed 000 eq. 9
    with q0 = 0 reads x_s = slack + r1 q1 + r2 q2 once the finger moves, m."""
    spring_per_pulley_nm_per_rad_m: float = 2.5
    """K: MCP spring stiffness per metre of pulley radius, k1 = K r1, N m/rad/m."""
    pip_curl_ratio: float = declare(
        "hand.pip_curl_ratio",
        0.3,
        "",
        assumed("the free closure path q2 = c q1 is not given; MCP leads, as a pinch does"),
    )
    """c: the unloaded finger closes along q2 = c q1 (MCP leads, as a pinching finger does,
    so the pads meet low and facing each other)."""
    spring_preload_rad: float = 0.5
    """Spring rest angle beyond full extension: preload torque k_i * this at q = 0, rad."""
    slider_travel_m: float = declare(
        "hand.slider_travel",
        0.025,
        "m",
        assumed("seed 000 gives encoder counts (0-255), not millimetres; Table 3's 20 mm fits"),
    )
    """Slider travel from fully open (encoder 0) to fully closed (encoder 255), m."""
    slider_mass_kg: float = 1.0
    """Motor and lead-screw inertia reflected onto the slider, kg."""
    slider_top_speed_mps: float = declare(
        "hand.slider_top_speed",
        0.125,
        "m/s",
        assumed(
            "not given; the geared drive's speed at its force limit, checked against seed "
            "000's 'around 0.5 s to reach a steady position' (grasplab calibrate)"
        ),
    )
    """The slider's top speed: the motor's limit over the drive's back-EMF and viscous
    damping reflected onto the slider (slider_damping_ns_per_m), m/s."""
    motor_force_max_n: float = declare(
        "hand.motor_force_max",
        120.0,
        "N",
        calibrated(
            "seed 000's FSR 400 range of 20 N (the forces it measured lay inside it): the "
            "largest limit, in 10 N steps, at which no sensed fingertip's stall force on seed "
            "000's sturdy objects passes 20 N (grasplab calibrate, check drives.stall_force)"
        ),
    )
    """Each flexion drive's force limit on its slider, N."""
    friction: DriveFriction = field(default_factory=DriveFriction)
    cable_stiffness_n_per_m: float = declare(
        "hand.tendon_stiffness",
        20000.0,
        "N/m",
        assumed("the tendons' stiffness is not given; about 3 N/mm at a tip, the caps apart"),
    )
    """Series compliance of the tendon, a spring between the slider and the tendon's end
    (about 3 N/mm at the fingertip; the silicone cap's is its own, cap_normal_n_per_m), N/m."""
    cable_damping_ns_per_m: float = 30.0
    cable_mass_kg: float = 0.05
    aa_armature_kgm2: float = 2e-4
    aa_damping_nms: float = 0.05
    aa_torque_max_nm: float = 3.0
    joint_friction_nm: float = 0.01
    """Dry friction of each finger joint (tendon over its pulley, bushing), N m. It also
    stiffens the underactuated finger's free mode, in which a pinched object could roll
    the pad along with it."""
    stiction_impedance: float = 0.9999
    """d of MuJoCo's frictionloss constraint on every joint (sliders, thumb A/A, finger
    joints). The constraint is soft: under a load F below the friction level a joint does
    not stick but creeps at v = F (1 - d) t_c / (2 M), t_c its time constant (MuJoCo's floor,
    2 timesteps = 1 ms, is used) and M the joint's inertia. With MuJoCo's defaults (d 0.9,
    t_c 20 ms) a finger joint (M about 2e-5 kg m^2) creeps at 0.25 rad/s under 5 mN m and a
    slider (1 kg) at 3 cm/s under 30 N: stopped fingers roll along the object and the grip
    relaxes, the drives are backdrivable. At 0.9999 the creep is 1e-5 rad/s and 2 um/s:
    dry friction that sticks, as the IH2's joints and its non-backdrivable drives do."""
    cap_normal_n_per_m: float = declare(
        "hand.cap_stiffness",
        16000.0,
        "N/m",
        assumed(
            "seed 000's caps are silicone, no grade given: Shore A 30 (E 1.14 MPa by Gent's "
            "relation), 2.5 mm thick over a 35 mm^2 patch, k = E A / t; scanned over Shore "
            "A 20-40 and 2-3 mm"
        ),
        uses=Uses(field="cap_stiffness_n_per_m"),
        scan=(5000.0, 16000.0, 25000.0),
    )
    """k_n: the silicone cap's stiffness normal to the pad, N/m."""
    cap_shear_ratio: float = declare(
        "hand.cap_shear_ratio",
        1.0 / 3.0,
        "",
        assumed("silicone is incompressible: shear modulus G = E / 3, so k_t = k_n / 3"),
    )
    """k_t / k_n: the cap's stiffness across the pad over its normal one."""
    cap_mass_kg: float = declare(
        "hand.cap_mass",
        0.003,
        "kg",
        assumed(
            "1 g of silicone (a 2.5 mm cap over a fingertip) and 2 g of joint armature: "
            "MuJoCo's joint springs are explicit, and this keeps the cap's mode stable"
        ),
    )
    """The cap's moving mass, 1 g of silicone and 2 g of joint armature: MuJoCo integrates
    joint springs explicitly, and at 25 N/mm this keeps the cap's mode at omega dt <= 1.5,
    inside the semi-implicit step's bound of 2 (the caps weigh 1 g; the armature is numerical)."""
    cap_damping_ratio: float = declare(
        "hand.cap_damping_ratio",
        0.5,
        "",
        assumed("not given; silicone's loss settles the cap's mode in a few cycles"),
    )
    """The cap mode's damping ratio: silicone's loss settles it in a few cycles; its slow
    creep is the FSR's lag (sim.sensors.FsrParams.lag_s)."""
    phalanx_density_kg_m3: float = 1100.0
    pad_radius_ratio: float = 0.97
    """Distal pad (the contact capsule) radius over its phalanx's."""
    palm_mass_kg: float = 0.35
    pad_friction: tuple[float, float, float] = (1.0, 0.005, 0.0001)
    wrist_kp_nm_per_rad: float = declare(
        "hand.wrist_kp",
        400.0,
        "N m/rad",
        assumed("seed 001's wrist servo is not given; stiff enough to follow the 5 deg sine"),
        uses=Uses(when=("shake",)),
    )
    wrist_kv_nms: float = 8.0

    def cap_damping_ns_per_m(self, stiffness_n_per_m: float) -> float:
        """The damping that gives a cap slide of this stiffness cap_damping_ratio, N s/m."""
        return 2.0 * self.cap_damping_ratio * math.sqrt(stiffness_n_per_m * self.cap_mass_kg)

    @property
    def slider_damping_ns_per_m(self) -> float:
        """Back-EMF and viscous damping of the geared drive reflected onto the slider: the
        motor's limit over the top speed, N s/m."""
        return self.motor_force_max_n / self.slider_top_speed_mps

    def pulleys(self, finger: str) -> tuple[float, float]:
        """(r1, r2) of a finger's MCP and PIP pulleys, m."""
        scale = self.thumb_pulley_scale if finger == "thumb" else 1.0
        return (self.pulley_mcp_m * scale, self.pulley_pip_m * scale)

    def slider_m(self, finger: str, q1: float, q2: float | None = None) -> float:
        """Slider position that just takes up the finger's tendon at joint angles q1, q2
        (seed 000 eq. 9 with q0 = 0 behind the slack; q2 = c q1, the free closure path,
        when None), m."""
        r1, r2 = self.pulleys(finger)
        return self.tendon_slack_m + r1 * q1 + r2 * (self.pip_curl_ratio * q1 if q2 is None else q2)

    def mcp_reach_rad(self, finger: str) -> float:
        """The furthest MCP angle the drive can pull the finger to on its free path: its
        travel past the slack, or the joint's range, whichever ends first, rad."""
        free = self.slider_travel_m - self.tendon_slack_m
        return min(free / self.slider_per_mcp_m(finger), math.radians(self.mcp_range_deg))

    def slider_per_mcp_m(self, finger: str) -> float:
        """Slider travel per radian of MCP flexion on the free closure path (seed 000 eq. 9
        with q2 = c q1: x_s = slack + (r1 + c r2) q1), m/rad."""
        r1, r2 = self.pulleys(finger)
        return r1 + r2 * self.pip_curl_ratio


# Seed 001 shakes "one of the wrist joints" (S001:L206) without saying which: the hinge about
# the palm's y axis, world z with the hand on its side (the fidelity audit's control runs held
# the tennis ball about either axis).
WRIST_AXIS: tuple[float, float, float] = declare(
    "hand.wrist_axis",
    (0.0, 1.0, 0.0),
    "palm frame",
    assumed("seed 001 shakes 'one of the wrist joints' without naming it; the palm's y axis"),
    uses=Uses(when=("shake",)),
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


def _stiction(p: HandParams) -> str:
    """Joint attributes that make frictionloss stick (HandParams.stiction_impedance)."""
    d = p.stiction_impedance
    return f'solreffriction="0.001 1" solimpfriction="{d:.6g} {d:.6g} 0.001"'


SENSED = ("thumb", "index", "middle")  # the fingers with an FSR under a silicone cap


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


def _finger_xml(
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
             frictionloss="{p.joint_friction_nm:.6g}" {_stiction(p)}
             armature="1e-5"/>
      {base}<geom name="{f.name}_prox_geom" type="capsule" fromto="0 0 0 {f.proximal_m} 0 0"
            size="{r}" density="{p.phalanx_density_kg_m3}" {col} condim="4"
            friction="{pad_fr}" priority="1" rgba="0.75 0.75 0.78 1"/>
      <body name="{f.name}_dist" pos="{f.proximal_m} 0 0">
        <joint name="{pip}" type="hinge" axis="0 1 0" range="0 {math.radians(p.pip_range_deg):.6g}"
               stiffness="{k2:.6g}" springref="{ref2:.6g}" damping="0.002"
               frictionloss="{p.joint_friction_nm:.6g}" {_stiction(p)}
               armature="1e-5"/>
        {pad}
        <site name="{f.name}_tip" pos="{f.distal_m * 0.7:.6g} 0 {-r:.6g}" size="0.002"/>
      </body>
    </body>"""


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
        _finger_xml(p, f, f.base_m, place=fsr.get(f.name), base_site=base_sites) for f in p.fingers
    )
    t = p.thumb
    lo, hi = p.thumb_aa_range_deg
    q = _thumb_quat(p.thumb_back_deg)
    thumb_chain = _finger_xml(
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
               frictionloss="{p.friction.static_n}" {_stiction(p)}/>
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
                 frictionloss="{p.friction.aa_static_nm}" {_stiction(p)}/>
          <geom name="thumb_meta" type="capsule" fromto="0 0 0 0 0 {-p.thumb_metacarpal_m}"
                size="{t.radius_m * 1.1:.6g}" density="{p.phalanx_density_kg_m3}" {col}
                rgba="0.7 0.7 0.74 1"/>
          {thumb_chain}
        </body>
      </body>
    </body>
  </body>"""


# Tendon routing: drive name -> fingers it pulls (ring and little share one slider).
DRIVE_FINGERS = {
    "index": ("index",),
    "middle": ("middle",),
    "thumb": ("thumb",),
    "ring_little": ("ring", "little"),
}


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


# Slider joints in the order of DOA_NAMES (thumb A/A is a hinge, not a slider).
DRIVE_JOINTS = ("slider_index", "slider_middle", "slider_thumb", "thumb_aa", "slider_ring_little")
FINGER_NAMES = ("thumb", "index", "middle", "ring", "little")
