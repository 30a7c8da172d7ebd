"""The DC-motor slider drive: the nonlinear friction of seed 003 eq. 19 and the encoder."""

from __future__ import annotations

import math
from dataclasses import dataclass

from grasplab.core.fixedmath import exp
from grasplab.core.jit import kernel

ENCODER_COUNTS = 255  # the IH2 reports 0 (open) .. 255 (closed) over the travel


@dataclass(frozen=True)
class DriveFriction:
    """Seed 003 eq. 19: T_f(v) = T_c sgn(v) + (T_s - T_c) exp(-alpha |v|) sgn(v).

    The static level T_s is MuJoCo's joint frictionloss (a constraint, so the drive sticks
    exactly and holds up to T_s: with T_s above the tendon loads the fingers make, the drive
    is not backdrivable, as the IH2's are). While moving, assist_force() adds back
    (T_s - T_c)(1 - exp(-alpha |v|)) sgn(v), so the total is eq. 19.

    Attributes:
        static_n: T_s on the sliders, N.
        coulomb_n: T_c on the sliders, N.
        alpha_s_per_m: alpha on the sliders, s/m.
        aa_static_nm: T_s on the thumb A/A hinge, N m.
        aa_coulomb_nm: T_c on the thumb A/A hinge, N m.
        aa_alpha_s_per_rad: alpha on the thumb A/A hinge, s/rad.
    """

    static_n: float = 60.0
    coulomb_n: float = 40.0
    alpha_s_per_m: float = 40.0
    aa_static_nm: float = 0.4
    aa_coulomb_nm: float = 0.25
    aa_alpha_s_per_rad: float = 2.0


def friction_force(t_s: float, t_c: float, alpha: float, v: float) -> float:
    """Seed 003 eq. 19, the full friction opposing motion at speed v (zero at rest)."""
    if v == 0.0:
        return 0.0
    return math.copysign(t_c + (t_s - t_c) * exp(-alpha * abs(v)), v)


@kernel
def assist_force(t_s: float, t_c: float, alpha: float, v: float) -> float:
    """Force that, added to a constant frictionloss T_s, leaves eq. 19 while moving."""
    return math.copysign((t_s - t_c) * (1.0 - exp(-alpha * abs(v))), v)


def encoder_counts(pos_m: float, travel_m: float) -> int:
    """Slider position to the IH2's 8-bit reading, 0 fully open to 255 fully closed."""
    c = round(pos_m / travel_m * ENCODER_COUNTS)
    return min(max(c, 0), ENCODER_COUNTS)


@kernel
def encoder_reading(x: float, lo: float, span: float) -> float:
    """What the drive's encoder reports for position x: x on the 8-bit grid of [lo, lo +
    span], clamped to its ends (sliders: lo 0 and span their travel, m; thumb A/A: its
    joint range, rad)."""
    c = round((x - lo) / span * ENCODER_COUNTS)
    c = 0 if c < 0 else ENCODER_COUNTS if c > ENCODER_COUNTS else c
    return lo + c * span / ENCODER_COUNTS


def counts_to_m(counts: int, travel_m: float) -> float:
    return counts * travel_m / ENCODER_COUNTS
