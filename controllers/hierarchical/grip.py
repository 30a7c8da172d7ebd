"""Seed 001's grasp model on plain numbers: grip strength (eq. 4), resultant (eq. 6), the
partition of eq. 8, and the object position alpha_o of Fig. 5."""

from __future__ import annotations

import math
from collections.abc import Sequence

FINGERS = (1, 2)  # index and middle among the sensed tips (thumb is 0)


def grip_strength(f_thumb: float, f_fingers: Sequence[float]) -> float:
    """Eq. 4: g = 2/3 f_th + 1/3 (f_ind + f_mid), the most likely grip given the readings.

    With n opposing fingers the same derivation (equal noise per tip, f_IM's variance n
    times the thumb's) gives g = (n f_th + sum f_fingers) / (n + 1); n = 2 is eq. 4, n = 1
    (a bi-digital pinch) the plain mean of thumb and index."""
    n = len(f_fingers)
    return (n * f_thumb + sum(f_fingers)) / (n + 1)


def resultant(f_thumb: float, f_fingers: Sequence[float]) -> float:
    """Eq. 6: u(f) = f_ind + f_mid - f_th; u > 0 pushes the object toward the thumb."""
    return sum(f_fingers) - f_thumb


def partition(g_star: float, u_star: float, n_fingers: int = 2) -> tuple[float, float]:
    """Eq. 8: the references solving u(f) = u*, g(f) = g*, f_ind = f_mid (eq. 7).

    Returns:
        (f_th, f_finger): f_th = g* - u*/3 and f_ind = f_mid = g*/2 + u*/3 for n = 2; for
        n opposing fingers f_th = g* - u*/(n + 1), f_finger = g*/n + u*/(n + 1).
    """
    return g_star - u_star / (n_fingers + 1), g_star / n_fingers + u_star / (n_fingers + 1)


def u_limits(g_star: float, f_min: float, n_fingers: int = 2) -> tuple[float, float]:
    """The u* range in which eq. 8 keeps every reference at or above f_min."""
    lo = (n_fingers + 1) * (f_min - g_star / n_fingers)
    hi = (n_fingers + 1) * (g_star - f_min)
    return (lo, hi) if lo <= hi else (0.0, 0.0)


def object_angle(
    centre_x_m: float,
    centre_z_m: float,
    a_xz: tuple[float, float],
    b_xz: tuple[float, float],
) -> float:
    """Fig. 5: alpha_o, the angle between OC_o and OA in the palm x-z plane, O midway between
    A (a_xz, the middle finger's base) and B (b_xz, the thumb's; see HandGeometry).

    Signed so that it grows as C_o moves from A toward B, the direction eq. 6's u > 0 moves
    the object: 0 with C_o on OA, pi on OB; a pinched object sits on the palmar side of AB,
    at about 1.2-1.7 rad.
    """
    ax, az = a_xz
    bx, bz = b_xz
    ox, oz = 0.5 * (ax + bx), 0.5 * (az + bz)
    a = math.atan2(az - oz, ax - ox) - math.atan2(centre_z_m - oz, centre_x_m - ox)
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def centroid(points: Sequence[Sequence[float]]) -> tuple[float, float, float]:
    """C_o: the centroid of the contact triangle (Fig. 5); of the segment in a pinch."""
    n = len(points)
    return (
        sum(p[0] for p in points) / n,
        sum(p[1] for p in points) / n,
        sum(p[2] for p in points) / n,
    )
