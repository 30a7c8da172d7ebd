"""The FSR fingertip sensors of seed 000: force to voltage (eq. 11, Table 1) and back."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from grasplab.core.fixedmath import acos, log10, pow10
from grasplab.core.jit import kernel
from grasplab.core.register import Uses, assumed, calibrated, declare, paper

# Table 1's sensitivities S_m, thumb, index, middle, V/N.
TABLE1_SENSITIVITY_V_PER_N = (0.31, 0.35, 0.27)
# Table 1's RMSE of each calibration fit, thumb, index, middle, V: the scatter of the
# fingertip-sensor-cap structure about eq. 11 (sim.variability draws it per trial).
TABLE1_RMSE_V = (0.0438, 0.0446, 0.0575)
# The Interlink 400's "circular active area with a diameter of 5.08 mm" (seed 000), m.
FSR_ACTIVE_RADIUS_M = 0.00254
# The force over which S_m is read: the paper calibrated "over the range [0.2-8] N", and
# S_m = (V(0) - V(8 N)) / 8 N, the drop from the unloaded bridge to the range's top.
SENSITIVITY_SPAN_N = 8.0
# The bridge resistance R_w (eq. 11), not printed: calibrated to Table 1's S_m, one R_w for
# the three bridges (fit_bridge_resistance; `grasplab calibrate` fits it again).
BRIDGE_RESISTANCE_OHM = declare(
    "fsr.bridge_resistance",
    1513.0,
    "ohm",
    calibrated(
        "seed 000 Table 1's S_m (0.31, 0.35, 0.27 V/N) read as (V(0) - V(8 N)) / 8 N through "
        "eq. 11, one R_w for the three bridges, least squares (grasplab calibrate)"
    ),
)


@dataclass(frozen=True)
class FsrCalibration:
    """Seed 000 eq. 11: V_out = c / (R_w + 10^(a log10 F + b)) - d, constants from Table 1,
    R_w the calibrated BRIDGE_RESISTANCE_OHM."""

    a: float
    b: float
    c: float
    d: float
    r_w_ohm: float = BRIDGE_RESISTANCE_OHM

    def sensitivity(self) -> float:
        """Table 1's S_m as the paper reads it: (V(0) - V(8 N)) / 8 N, V/N."""
        return (self.voltage(0.0) - self.voltage(SENSITIVITY_SPAN_N)) / SENSITIVITY_SPAN_N

    def row(self) -> tuple[float, float, float, float, float]:
        """The constants in the order the kernels take them (a, b, c, d, R_w)."""
        return (self.a, self.b, self.c, self.d, self.r_w_ohm)

    def voltage(self, force_n: float) -> float:
        """Eq. 11. Zero force gives the unloaded voltage c / R_w - d."""
        return fsr_voltage(np.array(self.row()), force_n)

    def force(self, voltage_v: float) -> float:
        """Eq. 11 solved for F: the controller's calibration from voltage back to force."""
        return fsr_force(np.array(self.row()), voltage_v)


@kernel
def fsr_voltage(cal: np.ndarray, force_n: float) -> float:
    """Seed 000 eq. 11, V_out = c / (R_w + 10^(a log10 F + b)) - d, with cal = (a, b, c, d,
    R_w) (FsrCalibration.row)."""
    a, b, c, d, r_w = cal[0], cal[1], cal[2], cal[3], cal[4]
    if force_n <= 0.0:
        return c / r_w - d
    return c / (r_w + pow10(a * log10(force_n) + b)) - d


@kernel
def fsr_force(cal: np.ndarray, voltage_v: float) -> float:
    """Eq. 11 solved for F (the calibration from voltage back to force); 0 where the
    voltage is at or past the unloaded one."""
    a, b, c, d, r_w = cal[0], cal[1], cal[2], cal[3], cal[4]
    denom = c / (voltage_v + d) - r_w if voltage_v + d > 0 else 0.0
    if denom <= 0.0:
        return 0.0
    return pow10((log10(denom) - b) / a)


@kernel
def fsr_read(
    cal: np.ndarray,
    noise_v: float,
    threshold_n: float,
    range_n: float,
    force_n: float,
    noise: float,
    offset_v: float,
) -> float:
    """One FSR sample (FsrParams.read): the force on the sensor through eq. 11, the bridge's
    offset (drift included) and voltage noise, and the calibration back to force, with the
    discrimination threshold and saturation."""
    v = fsr_voltage(cal, min(force_n, range_n)) + noise_v * noise
    v += offset_v
    f = fsr_force(cal, v)
    if f < threshold_n:
        return 0.0
    return min(f, range_n)


# How far the silicone cap spreads a contact's load over the FSR. A point load through the
# 2.5 mm layer (hand.cap_stiffness) at about 45 degrees, with its 1-2 mm contact patch at 1 N
# on Shore A 30, reaches about 4 mm; a moulded cap that bears on the sensor as a shell spreads
# it over the pad. The lab's pads are capsules, straight along their length, so a contact on
# one wanders along it with the object's placement far more than on a rounded fingertip (2 mm
# of placement moves the thumb's contact on the egg 8 mm): the default reads a contact anywhere
# on the distal pad (half its 32 mm length), and the scan shows what a narrower spread does.
LOAD_SPREAD_RADIUS_M = declare(
    "fsr.load_spread_radius",
    0.016,
    "m",
    assumed(
        "not given, and nothing in seed 000 calibrates it: a moulded cap bearing on the FSR "
        "from the whole distal pad (half its length); scanned down to the pad's half-width "
        "(8 mm), a point load through the 2.5 mm layer (4 mm) and no spread (2.54 mm)"
    ),
    uses=Uses(field="fsr_load_spread_m"),
    scan=(0.00254, 0.004, 0.008, 0.016),
)


# What the FSR reads of the load on its cap. A flat sensor reads the load normal to itself;
# on the lab's straight (capsule) pads a contact wanders round the tip with the object's
# placement and the fingers' roll, where the load on a rounded fingertip's sensor would stay
# near its normal, so by default the FSR reads the cap's load normal to the contact, and the
# scan runs the flat sensor's reading too.
FSR_READS = declare(
    "fsr.reads",
    "contact",
    "",
    assumed(
        "what an FSR under a cap reads of a slanted load is not given: the cap's load normal "
        "to the contact (a contact that wanders round the capsule pads' tip is not charged as "
        "a slant); scanned against the load along the sensor's own normal ('sensor')"
    ),
    uses=Uses(field="fsr_reads"),
    scan=("contact", "sensor"),
)
READINGS = ("contact", "sensor")

# What the laws' fingertip force is read from: seed 000's FSRs under silicone caps, or (seed
# 003's HIT hand) "four force/torque sensors (measuring the grasping force of each finger
# except little finger), which is mounted at the base of finger" (sec. III). The base sensor
# is MuJoCo's force sensor at the proximal phalanx's joint (sim.sensing.HandSensors): the force
# the palm exerts on the whole finger, less the finger's own weight (a sensor tared at rest),
# its magnitude through a first-order low-pass and white noise. A finger's tendon acts as a
# joint torque, which the base's force does not carry.
#
# Or (seed 002's KTHand) "a tactile sensor on every phalanx", the forces "for all the links of
# each finger" summed ("links"): MuJoCo's contact sensor over each sensed finger's subtree
# against the object, the normal forces of its LINK_CONTACTS strongest contacts summed, through
# the paper's simulated 0.1 s low-pass.
FORCE_SENSORS = ("fsr", "base-ft", "links")
LINK_CONTACTS = 6  # a finger's two phalanges and its pad meet a round object at a few points
LINKS_FILTER_S = declare(
    "links.filter",
    0.1,
    "s",
    paper(
        "seed 002 sec. VII-B: 'the low pass filter for the sensor signal has a time constant "
        "of ... 0.1 s in the simulations'"
    ),
    uses=Uses(when=("links",)),
)
FT_NOISE_N = declare(
    "ft.noise",
    0.02,
    "N",
    assumed(
        "seed 003 gives no figure: a miniature strain-gauge sensor's noise, 0.1 % of a 20 N range"
    ),
    uses=Uses(field="ft_noise_n", when=("base-ft",)),
    scan=(0.0, 0.02, 0.1),
)
FT_BANDWIDTH_HZ = declare(
    "ft.bandwidth",
    100.0,
    "Hz",
    assumed(
        "seed 003 gives none: a strain-gauge amplifier's low-pass, above the grasp's "
        "dynamics and under the 2 kHz loop's Nyquist rate"
    ),
    uses=Uses(field="ft_bandwidth_hz", when=("base-ft",)),
    scan=(30.0, 100.0, 300.0),
)
FT_THRESHOLD_N = declare(
    "ft.threshold",
    0.4,
    "N",
    calibrated(
        "seed 003 gives no contact threshold: the next 0.1 N above the base sensors' "
        "free-space peak (0.36 N, the finger's inertia while the PD closes on air at full "
        "speed; grasplab calibrate), so that a free finger reads no contact (the laws take "
        "any reading above zero for a touch)"
    ),
    uses=Uses(field="ft_threshold_n", when=("base-ft",)),
    scan=(0.2, 0.4, 0.6),
)


@dataclass(frozen=True)
class BaseFtParams:
    """The finger-base force sensors (FORCE_SENSORS' "base-ft").

    Attributes:
        noise_n: white noise of each reading, N (1 sigma).
        bandwidth_hz: the first-order low-pass of each reading, Hz.
        threshold_n: readings below it are zero (no contact), N.
    """

    noise_n: float = FT_NOISE_N
    bandwidth_hz: float = FT_BANDWIDTH_HZ
    threshold_n: float = FT_THRESHOLD_N

    def alpha(self, dt: float) -> float:
        """The low-pass's step per tick of dt."""
        tau = 1.0 / (2.0 * math.pi * self.bandwidth_hz)
        return dt / (tau + dt)


@kernel
def _lens(r1: float, r2: float, d: float) -> float:
    """The overlap area of two discs of radii r1, r2 whose centres lie d apart, m^2."""
    if d >= r1 + r2:
        return 0.0
    small = min(r1, r2)
    if d <= abs(r1 - r2):
        return math.pi * small * small
    a1 = r1 * r1 * acos((d * d + r1 * r1 - r2 * r2) / (2.0 * d * r1))
    a2 = r2 * r2 * acos((d * d + r2 * r2 - r1 * r1) / (2.0 * d * r2))
    kite = (-d + r1 + r2) * (d + r1 - r2) * (d - r1 + r2) * (d + r1 + r2)
    return a1 + a2 - 0.5 * math.sqrt(kite)


@kernel
def fsr_area_weight(distance_m: float, radius_m: float, spread_m: float) -> float:
    """The share of a contact's load on the cap that the FSR reads when the contact lies
    distance_m from the active disc's centre, relative to a centred contact's (the load of
    the calibration, Table 1): the cap spreads the load evenly over a disc of radius
    spread_m, and the FSR bears the part on its active disc (radius radius_m)."""
    return _lens(spread_m, radius_m, distance_m) / _lens(spread_m, radius_m, 0.0)


# Table 1 of seed 000, in the order thumb, index, middle.
TABLE1 = (
    FsrCalibration(a=1.028, b=2.766, c=4955.0, d=-0.652),
    FsrCalibration(a=0.77, b=2.474, c=8526.0, d=1.491),
    FsrCalibration(a=1.191, b=2.628, c=4233.0, d=-1.423),
)


@dataclass(frozen=True)
class FsrParams:
    """The Interlink 400 FSR as mounted on the IH2 (seed 000, Tactile sensing).

    Attributes:
        noise_v: white voltage noise of the bridge amplifier, V (1 sigma).
        threshold_n: discrimination threshold; readings below it are zero, N.
        range_n: measurement range; the reading saturates there, N.
        lag_s: time constant of the fingertip-sensor-cap response, s. The FSR itself answers
            in under a millisecond, but it sits under a prosthetic silicone cap (seed 000
            Fig. 4b; the paper calibrated "the whole structure made of fingertip-sensor-cap"):
            a viscoelastic layer through which the load reaches the sensor as a first-order
            response. 20 ms is the low end of what soft silicone (Shore A 20-40) shows under
            compression; it is the "delay in the tactile response" with which seed 001
            explains its threshold baseline's overshoot.
        offset_v: voltage offset of each bridge (thumb, index, middle), V: the cap's preload
            and the bridge's balance differ from the calibration's, and the controller's
            calibration does not know it.
        drift_v_per_s: drift of each offset while the trial runs, V/s (FSR creep and
            temperature).
        active_radius_m: the radius of the active disc, centred where the grasp was planned
            to touch (sim.caps); a contact off it is read by the share of its load on the
            disc (fsr_area_weight).
        load_spread_radius_m: the radius over which the cap spreads a contact's load.
        reads: "contact": the cap's load normal to the contact; "sensor": along the FSR's own
            normal (FSR_READS).
    """

    noise_v: float = 0.003
    threshold_n: float = 0.2
    range_n: float = 20.0
    lag_s: float = 0.02
    offset_v: tuple[float, float, float] = (0.0, 0.0, 0.0)
    drift_v_per_s: tuple[float, float, float] = (0.0, 0.0, 0.0)
    calibration: tuple[FsrCalibration, ...] = TABLE1
    active_radius_m: float = FSR_ACTIVE_RADIUS_M
    load_spread_radius_m: float = LOAD_SPREAD_RADIUS_M
    reads: str = FSR_READS

    def read(self, finger: int, true_force_n: float, noise: float, time_s: float = 0.0) -> float:
        """One sample: the force on the sensor (after the cap's lag, see World.sense) through
        eq. 11, offset, drift and voltage noise, and the calibration back to force, with
        threshold and saturation."""
        offset = self.offset_v[finger] + self.drift_v_per_s[finger] * time_s
        cal = np.array(self.calibration[finger].row())
        f = true_force_n
        return fsr_read(cal, self.noise_v, self.threshold_n, self.range_n, f, noise, offset)

    def table(self) -> np.ndarray:
        """The calibrations as rows of (a, b, c, d, R_w), thumb, index, middle."""
        return np.array([c.row() for c in self.calibration])


def fit_bridge_resistance(
    table: tuple[FsrCalibration, ...] = TABLE1,
    targets: tuple[float, ...] = TABLE1_SENSITIVITY_V_PER_N,
) -> tuple[float, list[float]]:
    """The one R_w that brings eq. 11's sensitivities (FsrCalibration.sensitivity) closest to
    Table 1's S_m in least squares, and the sensitivities at it (thumb, index, middle).
    Bounded Brent on one scalar: no BLAS, the same digits on every machine."""
    from dataclasses import replace

    from scipy.optimize import minimize_scalar

    def at(r_w: float) -> list[float]:
        return [replace(c, r_w_ohm=r_w).sensitivity() for c in table]

    def cost(r_w: float) -> float:
        return sum((s - t) ** 2 for s, t in zip(at(r_w), targets, strict=True))

    fit = minimize_scalar(cost, bounds=(200.0, 20_000.0), method="bounded")
    r_w = float(fit.x)
    return r_w, at(r_w)
