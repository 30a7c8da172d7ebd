"""Seed 003's adaptive terminal sliding mode slider control with friction compensation,
eqs. 19-34."""

from __future__ import annotations

import math
from dataclasses import dataclass

from grasplab.controllers.impedance.params import A_HAT_RANGE, B_HAT_RANGE, ImpedanceParams


def sat(x: float) -> float:
    """S_sat of eq. 26."""
    return x if -1.0 < x < 1.0 else math.copysign(1.0, x)


def sliding_surface(e: float, e_dot: float, c: float, q: float, p: float) -> float:
    """s = c e^(q/p) + e', eq. 21 (e^(q/p) with odd p, q keeps the sign of e)."""
    return c * math.copysign(abs(e) ** (q / p), e) + e_dot


def s_delta(s: float, delta: float) -> float:
    """s_Delta = s - delta sat(s / delta), eq. 25: zero inside the boundary layer."""
    return s - delta * sat(s / delta)


@dataclass
class SmcEstimates:
    """a-hat, b-hat, T_c-hat and T_fm-hat of eq. 24 for one drive."""

    a: float
    b: float
    tc: float
    tfm: float


@dataclass(frozen=True)
class SmcOutput:
    force_n: float
    s: float
    s_delta: float
    u_c: float


def smc_force(
    est: SmcEstimates,
    e: float,
    e_dot: float,
    v: float,
    v_ref: float,
    acc_ref: float,
    e_floor: float,
    load_n: float,
    p: ImpedanceParams,
) -> SmcOutput:
    """Slider force of the adaptive terminal sliding mode law, eqs. 21, 24, 25, 30.

    Plant (eq. 20 on the slider): b x'' = a x' + U - T_f(x') - load, with e = x_d - x
    (eq. 18). Adapted to this hand:
    - a is negative: the paper's eq. 17 writes +omega/T; the drive's back-EMF opposes motion.
    - sgn(s_Delta) in eq. 24 is sat(s/delta), the boundary layer of eqs. 25-27: the same
      outside the layer, continuous inside it, so encoder steps do not make the force chatter.
    - sgn(x') is sat(x_d'/v_eps), the direction of the reference's motion: near rest the 8-bit
      encoder's velocity is a train of count spikes, each with an error step of the other
      sign, which drove eq. 33's T_c-hat to zero in the sim; while tracking, the two agree.
    - e^((q-p)/p) in u_c (the derivative of c e^(q/p), eqs. 29-30) is singular at e = 0; the
      error is floored at one encoder count, under which the encoder cannot see it.
    - load_n, the tendon load the hand's model knows (T_g + T_e + J^T f), is fed forward;
      what it misses is a disturbance that T_fm-hat bounds with eq. 23's.
    """
    r = p.q_tsm / p.p_tsm
    s = sliding_surface(e, e_dot, p.c_tsm, p.q_tsm, p.p_tsm)
    sd = s_delta(s, p.delta_mps)
    gain = p.c_tsm * r * max(abs(e), e_floor) ** (r - 1.0)
    u_c = -gain * e_dot - acc_ref - p.beta_per_s * sd  # eq. 30
    u = (
        -est.a * v
        - est.b * u_c
        + est.tc * sat(v_ref / p.v_eps_mps)
        + est.tfm * sat(s / p.delta_mps)
        + load_n
    )  # eq. 24
    return SmcOutput(u, s, sd, u_c)


def smc_adapt(
    est: SmcEstimates, out: SmcOutput, v: float, v_ref: float, dt: float, p: ImpedanceParams
) -> None:
    """One Euler step of the adaptive laws, eqs. 31-34, projected onto physical ranges.

    With V = b s_D^2/2 + sum of (true - estimate)^2 / (2 eta_i), eqs. 31-34 cancel every
    estimation-error term of dV/dt and leave dV/dt <= -b beta s_D^2 (eq. 34's term covers
    eq. 23's bound): the estimates stay bounded and s reaches the boundary layer.
    """
    sd = out.s_delta
    if sd == 0.0:
        return
    a_lo, a_hi = A_HAT_RANGE[0] * p.a0_ns_per_m, A_HAT_RANGE[1] * p.a0_ns_per_m
    est.a = min(max(est.a - p.eta1 * v * sd * dt, a_lo), a_hi)  # eq. 31
    b_lo, b_hi = B_HAT_RANGE[0] * p.b0_kg, B_HAT_RANGE[1] * p.b0_kg
    est.b = min(max(est.b - p.eta2 * out.u_c * sd * dt, b_lo), b_hi)  # eq. 32
    tc = est.tc + p.eta3 * sd * sat(v_ref / p.v_eps_mps) * dt  # eq. 33
    est.tc = min(max(tc, 0.0), p.t_max_n)
    est.tfm = min(est.tfm + p.eta4 * abs(sd) * dt, p.t_max_n)  # eq. 34
