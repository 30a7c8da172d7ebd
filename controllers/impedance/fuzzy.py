"""Seed 003's fuzzy mode observer: contact degree mu from the force and the motion."""

from __future__ import annotations

from grasplab.controllers.impedance.params import ImpedanceParams


def _ramp(x: float, lo: float, hi: float) -> float:
    """0 below lo, 1 above hi, linear between."""
    if x <= lo:
        return 0.0
    if x >= hi:
        return 1.0
    return (x - lo) / (hi - lo)


Memberships = tuple[float, float, float, float, float]


def fuzzy_contact(rho: float, speed_mps: float, p: ImpedanceParams) -> tuple[float, Memberships]:
    """Degree of contact from a force cue and a motion cue (zero-order Sugeno, product AND).

    rho = f / f_r is fuzzified into zero / light / firm (triangles on 0, rho_light, rho_firm,
    a partition of unity), the slider speed into still / moving. Rules:
        zero -> free (0)    light & moving -> 0.5 (touching, still closing)
        firm -> contact (1) light & still  -> contact (1)
    Returns mu in [0, 1] and the memberships (zero, light, firm, still, moving).
    """
    zero = 1.0 - _ramp(rho, 0.0, p.rho_light)
    firm = _ramp(rho, p.rho_light, p.rho_firm)
    light = 1.0 - zero - firm
    moving = _ramp(speed_mps, p.v_still_mps, p.v_moving_mps)
    still = 1.0 - moving
    # The rule weights sum to one, so the weighted mean is the plain sum.
    mu = light * still + 0.5 * light * moving + firm
    return mu, (zero, light, firm, still, moving)
