"""Seed 003's impedance law, fuzzy switch and adaptive sliding mode: equations by hand, then
the sim."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np
import pytest

from grasplab.controllers.impedance import (
    A_HAT_RANGE,
    B_HAT_RANGE,
    ImpedanceController,
    ImpedanceParams,
    SmcEstimates,
    SmcOutput,
    StiffnessEstimator,
    equivalent_stiffness,
    equivalent_stiffness_measured,
    fuzzy_contact,
    impedance_rate,
    reference_position,
    s_delta,
    sat,
    sliding_surface,
    smc_adapt,
    smc_force,
    w_update,
)
from grasplab.controllers.pd import pd_drive_forces
from grasplab.core.params import param_infos
from grasplab.core.signals import INDEX, MIDDLE, RING_LITTLE, THUMB_AA, THUMB_FE, Observation

DT = 0.0005
P = ImpedanceParams()


# --- impedance layer ---------------------------------------------------------------------


def test_equivalent_stiffness_eq5_equals_eq9_at_a_reading_of_eq8() -> None:
    # k_t = 3000, k_e = 1000 N/m: k_eq = (1/3000 + 1/1000)^-1 = 750 N/m (eq. 5).
    assert equivalent_stiffness(3000.0, 1000.0) == pytest.approx(750.0)
    # The same environment read once: 0.5 N at 0.5 mm (eq. 8). Eq. 9:
    # 3000 * 0.5 / (3000 * 0.0005 + 0.5) = 1500 / 2 = 750 N/m.
    assert equivalent_stiffness_measured(3000.0, 0.5, 0.0005) == pytest.approx(750.0)


def test_reference_position_eq7_lies_past_contact_by_fr_over_keq() -> None:
    # x_r = x_e + f_r / k_eq = 8 mm + 0.6 / 750 m = 8.8 mm.
    assert reference_position(0.008, 0.6, 750.0) == pytest.approx(0.0088)


def test_impedance_relation_for_a_force_error() -> None:
    # b_t (x_c' - w) + k_t (x_c - x_ref) = -f with x_c - x_ref = 0.2 mm, f = 0.5 N,
    # w = 2 mm/s, k_t = 3000, b_t = 150:
    # x_c' = 0.002 + (-0.5 - 3000 * 0.0002) / 150 = 0.002 - 1.1 / 150 = -5.3333 mm/s.
    rate = impedance_rate(0.0090, 0.0088, 0.0, 0.5, 0.002, 3000.0, 150.0)
    assert rate == pytest.approx(0.002 - 1.1 / 150.0, abs=1e-12)


def test_impedance_against_a_spring_settles_at_eq6_force_error() -> None:
    # Finger on an environment f = k_e (x - x_e), x = x_c (stiff inner loop), no w.
    # Equilibrium: f = k_eq (x_r - x_e); eq. 6's force error f_r - f
    # = k_eq (f_r/k_e + f_r/k_t - (x_r - x_e)) = 750 (0.6e-3 + 0.2e-3 - 0.6e-3) = 0.15 N.
    kt, bt, ke, x_e, f_r = 3000.0, 150.0, 1000.0, 0.008, 0.6
    x_r = x_e + 0.0006  # a reference 0.2 mm short of eq. 7's 0.8 mm
    x_c = x_e
    for _ in range(20000):  # 10 s against a 25 ms time constant
        f = ke * max(x_c - x_e, 0.0)
        x_c += DT * impedance_rate(x_c, x_r, 0.0, f, 0.0, kt, bt)
    assert f_r - ke * (x_c - x_e) == pytest.approx(0.15, abs=1e-9)
    # With eq. 7's reference the error is zero: x_r = x_e + f_r / k_eq.
    x_r = reference_position(x_e, f_r, equivalent_stiffness(kt, ke))
    for _ in range(20000):
        f = ke * max(x_c - x_e, 0.0)
        x_c += DT * impedance_rate(x_c, x_r, 0.0, f, 0.0, kt, bt)
    assert ke * (x_c - x_e) == pytest.approx(f_r, abs=1e-9)


def test_w_update_eq16_one_step() -> None:
    # w(t) = w(t - T_s) + eta (f_r - f) / b_t = 1 mm/s + 0.01 * 0.2 / 150.
    assert w_update(0.001, 0.2, 0.01, 150.0) == pytest.approx(0.001 + 0.002 / 150.0, abs=1e-15)


def _contact_obs() -> Observation:
    """Thumb alone in the grasp, touching: 0.9 N against a 1.2 N reference, still."""
    obs = Observation()
    obs.drive_pos[:] = [0.0, 0.0, 0.002, 0.0, 0.0]
    obs.drive_ref[:] = [0.0, 0.0, 0.0015, 0.0, 0.0]
    obs.force_n[:] = [0.9, 0.0, 0.0]
    obs.force_ref_n[:] = [1.2, 0.0, 0.0]
    obs.sensed_active[:] = [True, False, False]
    obs.drive_active[:] = [False, False, True, True, False]
    obs.drive_max[:] = [0.025, 0.025, 0.025, 1.05, 0.025]
    return obs


def test_controller_runs_eq16_in_contact_and_the_gain_reaches_it() -> None:
    obs = _contact_obs()
    c = ImpedanceController(dataclasses.replace(P, eta_w=0.02))
    c.step(obs, DT)
    # rho = 0.9 / 1.2 = 0.75 >= rho_firm: fully 'firm', mu = 1, so one step of eq. 16 with
    # the thumb's error (it is the only finger in contact, so the grasp's mean error is
    # its own): w = 0.02 * (1.2 - 0.9) / 150 = 4e-5 m/s.
    assert c.state()["contact_mu"] == [1.0, 0.0, 0.0]
    assert c.fingers[0].w == pytest.approx(0.02 * 0.3 / 150.0, abs=1e-15)
    off = ImpedanceController(dataclasses.replace(P, eta_w=0.0))
    off.step(obs, DT)
    assert off.fingers[0].w == 0.0


def test_stiffness_estimate_eqs8_9_recovers_a_known_stiffness() -> None:
    # Synthetic loading of a 1200 N/m environment from 0 to 1 mm, one reading a tick.
    est = StiffnessEstimator(3000.0)
    count = 0.025 / 255
    for i in range(400):
        depth = 0.001 * i / 400
        est.update(1200.0 * depth, depth, DT, 0.05, count, 1.0)
    assert est.ke == pytest.approx(1200.0, rel=1e-12)
    # Eq. 9 from the estimate agrees with eq. 5.
    assert equivalent_stiffness_measured(3000.0, 1200.0 * 0.001, 0.001) == pytest.approx(
        equivalent_stiffness(3000.0, est.ke)
    )


def test_stiffness_estimate_forgets_with_its_memory_and_holds_at_weight_zero() -> None:
    # n1 readings of 1000 N/m, then n2 of 2000 N/m, all at 0.5 mm. With lambda = exp(-dt/tau)
    # the fit is (k1 S_old + k2 S_new) / (S_old + S_new), S_new = sum_{j<n2} lambda^j and
    # S_old = lambda^n2 sum_{j<n1} lambda^j.
    tau, d, n1, n2 = 0.05, 0.0005, 200, 100
    est = StiffnessEstimator(3000.0)
    for _ in range(n1):
        est.update(1000.0 * d, d, DT, tau, 1e-4, 1.0)
    for _ in range(n2):
        est.update(2000.0 * d, d, DT, tau, 1e-4, 1.0)
    lam = math.exp(-DT / tau)
    s_new = (1 - lam**n2) / (1 - lam)
    s_old = lam**n2 * (1 - lam**n1) / (1 - lam)
    assert est.ke == pytest.approx((1000.0 * s_old + 2000.0 * s_new) / (s_old + s_new))
    held = est.ke
    est.update(5000.0 * d, d, DT, tau, 1e-4, 0.0)  # weight 0: the estimate holds
    est.update(5000.0 * 5e-5, 5e-5, DT, tau, 1e-4, 1.0)  # under one count: no information
    assert est.ke == held


def test_controller_learns_ke_while_the_contact_loads_and_holds_it_once_settled() -> None:
    c = ImpedanceController(dataclasses.replace(P, ke0_n_per_m=3000.0))
    obs = _contact_obs()
    x_e = 0.002
    # (depth, force): onset, loading ('light' and 'firm' halves), settled ('firm', still),
    # then the object gives way by 0.8 mm at the same force.
    for depth, f in ((0.0, 0.3), (0.0004, 0.6), (0.0008, 1.2), (0.0016, 1.2)):
        obs.drive_pos[THUMB_FE] = x_e + depth
        obs.force_n[0] = f
        c.step(obs, DT)
        if depth == 0.0004:
            # One reading in the fit: k_e = f / d = 0.6 / 0.4 mm = 1500 N/m (eq. 8).
            assert c.fingers[0].stiffness.ke == pytest.approx(1500.0)
    assert c.fingers[0].x_e == x_e
    assert c.fingers[0].loaded
    assert c.fingers[0].stiffness.ke == pytest.approx(1500.0)  # held, not 1.2 / 1.6 mm


# --- fuzzy observer ----------------------------------------------------------------------


@pytest.mark.parametrize(
    ("rho", "speed", "memberships", "mu"),
    [
        # rho = 0.15: zero = light = 0.5; speed 12.5 mm/s: still = moving = 0.5.
        # mu = light*still*1 + light*moving*0.5 + firm*1 = 0.25 + 0.125 = 0.375.
        (0.15, 0.0125, (0.5, 0.5, 0.0, 0.5, 0.5), 0.375),
        # rho = 0.5: light = firm = 0.5; still: mu = 0.5 + 0.5 = 1.
        (0.5, 0.0, (0.0, 0.5, 0.5, 1.0, 0.0), 1.0),
        # The same force while closing fast: mu = 0.5 * 0.5 + 0.5 = 0.75.
        (0.5, 0.05, (0.0, 0.5, 0.5, 0.0, 1.0), 0.75),
        # No force: free space however the finger moves.
        (0.0, 0.0, (1.0, 0.0, 0.0, 1.0, 0.0), 0.0),
        (1.2, 0.1, (0.0, 0.0, 1.0, 0.0, 1.0), 1.0),
    ],
)
def test_fuzzy_memberships_and_contact_degree(
    rho: float, speed: float, memberships: tuple[float, ...], mu: float
) -> None:
    got_mu, got = fuzzy_contact(rho, speed, P)
    assert got == pytest.approx(memberships, abs=1e-12)
    assert got_mu == pytest.approx(mu, abs=1e-12)


# --- adaptive terminal sliding mode ------------------------------------------------------


def test_sliding_surface_eq21_and_boundary_layer_eqs25_26() -> None:
    # s = c e^(3/5) + e' = 8 * (1e-4)^0.6 - 0.01 = 8 * 10^-2.4 - 0.01 = 0.0218486 m/s.
    assert sliding_surface(1e-4, -0.01, 8.0, 3.0, 5.0) == pytest.approx(0.0218486, abs=1e-7)
    # Odd p and q keep the sign of e.
    assert sliding_surface(-1e-4, 0.0, 8.0, 3.0, 5.0) == pytest.approx(-0.0318486, abs=1e-7)
    assert sat(0.5) == 0.5 and sat(2.0) == 1.0 and sat(-3.0) == -1.0
    assert s_delta(0.02, 0.03) == 0.0  # inside the layer
    assert s_delta(0.05, 0.03) == pytest.approx(0.02)
    assert s_delta(-0.05, 0.03) == pytest.approx(-0.02)


def test_sliding_mode_force_eq24_by_hand() -> None:
    est = SmcEstimates(a=-2000.0, b=1.0, tc=40.0, tfm=20.0)
    out = smc_force(est, 2e-4, 0.005, 0.01, 0.02, 0.0, 1e-4, 10.0, P)
    # s = 8 (2e-4)^0.6 + 0.005 = 8 * 0.00603418 + 0.005 = 0.0532734; s_D = s - 0.03.
    assert out.s == pytest.approx(0.0532734, abs=1e-7)
    assert out.s_delta == pytest.approx(0.0232734, abs=1e-7)
    # u_c = -c q/p e^(q/p - 1) e' - r'' - beta s_D
    #     = -8 * 0.6 * (2e-4)^-0.4 * 0.005 - 1500 * 0.0232734
    #     = -144.820 * 0.005 - 34.9101 = -35.6342 m/s^2 (eq. 30).
    assert out.u_c == pytest.approx(-35.6342, abs=1e-3)
    # U = -a v - b u_c + T_c sat(x_d'/v_eps) + T_fm sat(s/delta) + load
    #   = 2000 * 0.01 + 35.6342 + 40 + 20 + 10 = 125.6342 N (eq. 24).
    assert out.force_n == pytest.approx(125.6342, abs=1e-3)


def test_adaptive_laws_eqs31_34_one_step() -> None:
    p = dataclasses.replace(P, eta1=1e6, eta2=1.0, eta3=5e4, eta4=200.0)
    est = SmcEstimates(a=-2000.0, b=1.0, tc=10.0, tfm=20.0)
    out = SmcOutput(force_n=0.0, s=0.04, s_delta=0.01, u_c=5.0)
    smc_adapt(est, out, 0.02, 0.01, DT, p)
    # a' = -eta1 x' s_D:  -2000 - 1e6 * 0.02 * 0.01 * 5e-4 = -2000.1 (eq. 31)
    assert est.a == pytest.approx(-2000.1, abs=1e-9)
    # b' = -eta2 u_c s_D: 1 - 1 * 5 * 0.01 * 5e-4 = 0.999975 (eq. 32)
    assert est.b == pytest.approx(0.999975, abs=1e-12)
    # T_c' = eta3 s_D sgn(x'): 10 + 5e4 * 0.01 * 1 * 5e-4 = 10.25 (eq. 33)
    assert est.tc == pytest.approx(10.25, abs=1e-12)
    # T_fm' = eta4 |s_D|: 20 + 200 * 0.01 * 5e-4 = 20.001 (eq. 34)
    assert est.tfm == pytest.approx(20.001, abs=1e-12)
    # Inside the boundary layer nothing adapts.
    before = dataclasses.replace(est)
    smc_adapt(est, SmcOutput(0.0, 0.02, 0.0, 5.0), 0.02, 0.01, DT, p)
    assert est == before


def test_adaptive_laws_are_projected_onto_physical_ranges() -> None:
    est = SmcEstimates(a=-2000.0, b=1.0, tc=0.1, tfm=59.99)
    out = SmcOutput(force_n=0.0, s=-10.0, s_delta=-10.0, u_c=-1e4)
    smc_adapt(est, out, -1.0, 1.0, DT, P)  # huge errors, all pushing outward
    assert est.tc == 0.0  # T_c-hat never negative
    assert est.tfm == P.t_max_n
    assert est.a == A_HAT_RANGE[0] * P.a0_ns_per_m
    assert est.b == B_HAT_RANGE[0] * P.b0_kg


# Eq. 20 plant with the drive's eq. 19 friction (the sim's values), simulated finely.
A_TRUE, B_TRUE, TC_TRUE, TS_TRUE, ALPHA_TRUE = -2000.0, 1.0, 40.0, 60.0, 40.0
V_TOL = 1e-5  # relative rise of V that 0.1 ms Euler steps make at the layer's edge


def _friction(v: float) -> float:
    if v == 0.0:
        return 0.0
    return math.copysign(TC_TRUE + (TS_TRUE - TC_TRUE) * math.exp(-ALPHA_TRUE * abs(v)), v)


def test_lyapunov_function_never_rises_on_the_ideal_plant() -> None:
    # What eqs. 31-34 guarantee: V = b s_D^2/2 + sum (theta - theta_hat)^2 / (2 eta_i) has
    # dV/dt <= -b beta s_D^2, so V never rises and V(0) - V(T) >= int b beta s_D^2 dt.
    # The reference always moves forward (sgn x' = sgn x_d'), so what eq. 24 leaves is eq.
    # 23's (T_s - T_c) e^(-alpha |x'|) <= 20 N, and T_fm-hat starts at that bound (eta_4 = 0).
    # Time step 0.1 ms, close to the continuous time that the guarantee is about; what the
    # step adds is allowed as V_TOL (a wrong sign in eq. 33 raises V by 8 %).
    p = dataclasses.replace(P, a0_ns_per_m=-1800.0, b0_kg=0.7, tc0_n=20.0, tfm0_n=20.0, eta4=0.0)
    est = SmcEstimates(p.a0_ns_per_m, p.b0_kg, p.tc0_n, p.tfm0_n)

    def lyapunov(sd: float) -> float:
        return (
            0.5 * B_TRUE * sd * sd
            + 0.5 * (A_TRUE - est.a) ** 2 / p.eta1
            + 0.5 * (B_TRUE - est.b) ** 2 / p.eta2
            + 0.5 * (TC_TRUE - est.tc) ** 2 / p.eta3
        )

    dt, sub, omega = 1e-4, 5, 2 * math.pi * 3
    x, v = 0.005, 0.03
    values, dissipated = [], 0.0
    for i in range(5000):
        t = i * dt
        x_d = 0.005 + 0.03 * t + 0.001 * math.sin(omega * t)
        v_d = 0.03 + 0.001 * omega * math.cos(omega * t)
        a_d = -0.001 * omega**2 * math.sin(omega * t)
        out = smc_force(est, x_d - x, v_d - v, v, v_d, a_d, 1e-9, 0.0, p)
        values.append(lyapunov(out.s_delta))
        dissipated += B_TRUE * p.beta_per_s * out.s_delta**2 * dt
        smc_adapt(est, out, v, v_d, dt, p)
        for _ in range(sub):
            v += (A_TRUE * v + out.force_n - _friction(v)) / B_TRUE * (dt / sub)
            x += v * (dt / sub)
    assert max(values) <= values[0] * (1.0 + V_TOL)
    assert values[0] - values[-1] >= dissipated > 0.0
    assert abs(x_d - x) < 1e-4  # tracking within one encoder count


# --- the controller's other drives and its parameters -----------------------------------


def test_unsensed_drives_get_the_plain_pd() -> None:
    obs = _contact_obs()
    obs.drive_pos[:] = [0.001, 0.0, 0.002, 0.2, 0.004]
    obs.drive_ref[:] = [0.0, 0.0, 0.0015, 0.25, 0.005]
    c = ImpedanceController()
    cmd = c.step(obs, DT)
    pd = pd_drive_forces(obs, obs.drive_ref.tolist(), 2.1e5, 1000.0, 4.0, 0.08)
    for d in (INDEX, MIDDLE, THUMB_AA, RING_LITTLE):
        assert cmd.drive_force[d] == pytest.approx(pd[d])
    # The thumb is in the grasp: its slider follows the impedance reference instead.
    assert cmd.drive_target[THUMB_FE] == c.fingers[0].x_c


def test_every_field_is_a_declared_parameter() -> None:
    names = {i.name for i in param_infos(ImpedanceParams)}
    assert names == {f.name for f in dataclasses.fields(ImpedanceParams)}


# --- in the sim ----------------------------------------------------------------------------


@dataclass
class Run:
    outcome: str
    reason: str
    force_ref_n: tuple[float, float, float]
    mean_force_n: np.ndarray  # over the last second
    states: list[dict[str, object]] = field(default_factory=list)  # every 50 ms


def _grasp(obj: str) -> Run:
    from grasplab.app.rig import Rig
    from grasplab.sim.scene import SceneConfig
    from grasplab.sim.world import World

    ctrl = ImpedanceController()
    rig = Rig(World.build(SceneConfig(obj, "tri")), ctrl, safety_factor=3.0)
    rig.slip_enabled = False  # the law's own force tracking, without slip prevention's raise
    forces, states, tick = [], [], 0
    while rig.world.time_s < 4.0:
        rig.tick()
        tick += 1
        if rig.world.time_s >= 3.0:
            forces.append(rig.obs.force_n.copy())
        if tick % 100 == 0:
            states.append(ctrl.state())
    m = rig.recorder.m
    return Run(m.outcome, m.failure_reason, rig.force_ref_n, np.mean(forces, axis=0), states)


@pytest.fixture(scope="module")
def cup() -> Run:
    return _grasp("cup")


@pytest.mark.slow
def test_holds_the_cup_for_3_s_after_release_at_the_asked_forces(cup: Run) -> None:
    assert cup.outcome == "held", cup.reason
    # Force-tracking impedance: the mean force of each finger is its reference, to within
    # half an encoder count (one count moves a fingertip by about 0.3 N).
    assert cup.mean_force_n == pytest.approx(cup.force_ref_n, abs=0.15)


@pytest.mark.slow
def test_holds_the_egg_without_crushing_it() -> None:
    egg = _grasp("egg")
    assert egg.outcome != "crushed", egg.reason
    assert egg.outcome == "held", egg.reason
    assert egg.mean_force_n == pytest.approx(egg.force_ref_n, rel=0.1)


@pytest.mark.slow
def test_fuzzy_observer_goes_from_free_space_to_contact(cup: Run) -> None:
    assert cup.states[0]["mode"] == ["free"] * 3  # t = 50 ms, still closing
    assert all(s["mode"] == ["contact"] * 3 for s in cup.states[-20:])  # the last second


@pytest.mark.slow
def test_tc_hat_heads_for_the_drives_friction(cup: Run) -> None:
    # Eq. 33 adapts T_c-hat on the sliding variable; the projection that keeps it in
    # [0, t_max] is checked on the estimator itself above. What the hold shows, observed and
    # not guaranteed (no persistent excitation): starting from zero, T_c-hat rises on every
    # finger and ends nearer the drive's T_c = 40 N (sim.drive), without passing it by more
    # than it started from.
    tc = np.array([s["tc_hat_n"] for s in cup.states])
    assert (tc[-1] > tc[0]).all()
    assert (np.abs(tc[-1] - 40.0) < 40.0).all()
