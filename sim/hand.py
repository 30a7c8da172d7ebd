"""The IH2-style hand's parameters and names: palm, five two-phalanx fingers, tendon sliders,
springs (sim.fingers and sim.palm build its MJCF from them).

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
from dataclasses import dataclass, field

from grasplab.core.register import Uses, assumed, calibrated, declare
from grasplab.core.signals import SENSED_NAMES
from grasplab.sim.drive import DriveFriction

# The transmission fitted to seed 000 Table 3 (sim.kinematics; `grasplab calibrate` fits it
# again and says whether the shipped values are the fit).
KINEMATICS_FIT = (
    "seed 000 Table 3's slider positions where the fingers stop on the four objects (index "
    "and thumb, one least squares with the other kinematic entries; grasplab calibrate)"
)
# Contact filtering: the hand touches only the object; see sim/scene.py for the other bits.
HAND_CONTYPE, HAND_CONAFFINITY = 1, 2
# A giving wall's plates (sim.surfaces.wall_xml) meet only the sensed pads, which carry this bit.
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


SENSED = SENSED_NAMES  # the fingers with an FSR under a silicone cap (core.signals)
FINGER_NAMES = ("thumb", "index", "middle", "ring", "little")
# Tendon routing: drive name -> fingers it pulls (ring and little share one slider).
DRIVE_FINGERS = {
    "index": ("index",),
    "middle": ("middle",),
    "thumb": ("thumb",),
    "ring_little": ("ring", "little"),
}
# Slider joints in the order of DOA_NAMES (thumb A/A is a hinge, not a slider).
DRIVE_JOINTS = ("slider_index", "slider_middle", "slider_thumb", "thumb_aa", "slider_ring_little")
