"""Fuzzy-switched impedance force control over adaptive terminal sliding mode, seed 003."""

from __future__ import annotations

import math
from dataclasses import dataclass

from grasplab.controllers.interface import N_SENSED, SENSED_DOA, Command, Observation
from grasplab.controllers.pd import SliderPdParams
from grasplab.controllers.spec import param

# Projection bounds of a-hat and b-hat as multiples of their initial values, a standard
# addition to eqs. 31-34 (projection onto a range that holds the true value never raises the
# Lyapunov function). Without it the laws drift under what eq. 20 leaves out (the 40 Hz
# velocity filter, stiction, the encoder steps), and b-hat scales the loop gain (beta_per_s).
A_HAT_RANGE = (1.25, 0.0)
B_HAT_RANGE = (0.5, 2.0)
ENCODER_COUNTS = 255  # the IH2's 8-bit slider reading: one count is drive_max / 255
SETTLED = 0.9  # 'firm' and 'still' together this much: the contact has loaded, k_e holds
LOST_CONTACT_S = 0.05  # a contact without any force reading this long has ended
SPEED_TAU_S = 0.02  # low-pass of the motion cue: one encoder step is a 0.2 m/s spike
ACC_TAU_S = 0.005  # low-pass of the reference acceleration of u_c (eq. 30's r'')


@dataclass(frozen=True)
class ImpedanceParams(SliderPdParams):
    # Impedance layer, eqs. 2-16, in slider form: fingertip force (N) against slider metres.
    kt_n_per_m: float = param(3000.0, lo=100.0, hi=1e5, unit="N/m", doc="k_t, stiffness (eq. 2)")
    bt_ns_per_m: float = param(150.0, lo=1.0, hi=1e4, unit="N s/m", doc="b_t, damping (eq. 2)")
    eta_w: float = param(0.01, lo=0.0, hi=1.0, unit="", doc="eta, gain of w(t) (eq. 16)")
    w_common: float = param(
        1.0,
        lo=0.0,
        hi=1.0,
        unit="",
        doc="share of the grasp's mean force error in w(t) (0: each finger's own, as seed 003)",
    )
    approach_m: float = param(
        0.001, lo=0.0, hi=0.005, unit="m", doc="free-space reference past the touch point"
    )
    ke0_n_per_m: float = param(
        1500.0, lo=100.0, hi=1e5, unit="N/m", doc="prior environment stiffness k_e (eq. 8)"
    )
    ke_tau_s: float = param(
        0.05, lo=0.001, hi=5.0, unit="s", doc="memory of the k_e fit while loading (eq. 8)"
    )
    # Fuzzy mode observer: force relative to its reference, slider speed.
    rho_light: float = param(0.3, lo=0.01, hi=1.0, unit="", doc="f/f_r that is fully 'light'")
    rho_firm: float = param(0.7, lo=0.02, hi=2.0, unit="", doc="f/f_r from which it is 'firm'")
    v_still_mps: float = param(
        0.005, lo=0.0, hi=0.1, unit="m/s", doc="slider speed under which the drive is 'still'"
    )
    v_moving_mps: float = param(
        0.02, lo=0.001, hi=0.2, unit="m/s", doc="slider speed over which it is 'moving'"
    )
    # Adaptive terminal sliding mode position loop, eqs. 21-34, tuned for 0.5 ms ticks and an
    # 8-bit encoder (one count, 0.098 mm, moves s = c e^(3/5) by about 0.03 m/s):
    # - c = 8: eq. 22 gives t_s = p/(c (p-q)) |e0|^(2/5) = 20 ms for a 1 mm error.
    # - delta = 0.03 m/s: the layer holds errors under a count, which the encoder cannot
    #   resolve, so eqs. 31-34 do not integrate its steps; T_fm-hat sat(s/delta) is then
    #   about the PD's 20 N per count inside it.
    # - beta = 1500/s: b-hat beta is the force per unit of s outside the layer; from about
    #   7500 N s/m on, the slider chatters against the 40 Hz velocity filter (measured), and
    #   b-hat's projection (at most 2 b_0) keeps it under 3000.
    c_tsm: float = param(
        8.0, lo=0.01, hi=1000.0, unit="m^(1-q/p)/s", doc="c, sliding surface gain (eq. 21)"
    )
    p_tsm: float = param(5.0, lo=1.0, hi=15.0, unit="", doc="p, odd, q < p (eq. 21)")
    q_tsm: float = param(3.0, lo=1.0, hi=15.0, unit="", doc="q, odd, q < p (eq. 21)")
    beta_per_s: float = param(1500.0, lo=0.0, hi=1e5, unit="1/s", doc="beta of u_c (eq. 30)")
    delta_mps: float = param(
        0.03, lo=1e-4, hi=1.0, unit="m/s", doc="delta, boundary layer of s (eq. 25)"
    )
    v_eps_mps: float = param(
        0.005, lo=1e-5, hi=0.1, unit="m/s", doc="speed that saturates sgn(x') (eqs. 24, 33)"
    )
    a0_ns_per_m: float = param(
        -2000.0, lo=-1e4, hi=0.0, unit="N s/m", doc="initial a-hat, drive damping (eq. 20)"
    )
    b0_kg: float = param(1.0, lo=0.01, hi=20.0, unit="kg", doc="initial b-hat, drive mass")
    tc0_n: float = param(0.0, lo=0.0, hi=200.0, unit="N", doc="initial T_c-hat (eq. 19)")
    tfm0_n: float = param(
        20.0, lo=0.0, hi=200.0, unit="N", doc="initial T_fm-hat: eq. 23's bound T_s - T_c"
    )
    eta1: float = param(1e6, lo=0.0, hi=1e9, unit="N s^2/m^3", doc="eta_1 of a-hat (eq. 31)")
    eta2: float = param(1.0, lo=0.0, hi=1e4, unit="kg s^2/m^2", doc="eta_2 of b-hat (eq. 32)")
    eta3: float = param(5e4, lo=0.0, hi=1e6, unit="N/m", doc="eta_3 of T_c-hat (eq. 33)")
    eta4: float = param(200.0, lo=0.0, hi=1e6, unit="N/m", doc="eta_4 of T_fm-hat (eq. 34)")
    t_max_n: float = param(
        60.0, lo=1.0, hi=250.0, unit="N", doc="projection bound of T_c-hat and T_fm-hat"
    )
    u_max_n: float = param(250.0, lo=1.0, hi=250.0, unit="N", doc="motor force limit")
    # Plain PD for the drives without a fingertip sensor (ring/little, thumb A/A).


# --- impedance layer, eqs. 2-16 -------------------------------------------------------------
# On the slider axis flexion is positive: the paper's penetration theta_e - theta is our
# x - x_e, and its force error tau_e - tau_r enters with the opposite sign, as f_r - f.


def equivalent_stiffness(kt: float, ke: float) -> float:
    """k_eq = (1/k_t + 1/k_e)^-1, eq. 5."""
    return kt * ke / (kt + ke)


def equivalent_stiffness_measured(kt: float, f: float, depth_m: float) -> float:
    """k_eq = k_t tau_e / (k_t (theta_e - theta) + tau_e), eq. 9, from a force f at depth_m."""
    return kt * f / (kt * depth_m + f)


def reference_position(x_e: float, f_r: float, k_eq: float) -> float:
    """theta_r = theta_e - tau_r / k_eq, eqs. 7 and 10: past x_e by f_r / k_eq."""
    return x_e + f_r / k_eq


def impedance_rate(
    x_c: float, x_ref: float, v_ref: float, f: float, w: float, kt: float, bt: float
) -> float:
    """d x_c / dt from the one impedance equation of both modes (eqs. 2, 11, 15):

        b_t (e' - w) + k_t e = -f,   e = x_c - x_ref

    Free space: x_ref is the plan's reference and w = 0, compliant tracking (eq. 2).
    Contact: x_ref = theta_r of eq. 10 (v_ref = 0, as theta_r' = 0 there), which holds f = f_r
    if k_e is right; w of eq. 16 takes up what a wrong or changing k_e leaves (eq. 15; eq. 15
    itself is this equation's k_t -> 0 limit). Then x_c = x_r - f/k_t: the force pushes the
    command back by the finger's own compliance, as in eq. 4.
    """
    return v_ref + w + (-f - kt * (x_c - x_ref)) / bt


def w_update(w: float, force_error_n: float, eta: float, bt: float) -> float:
    """w(t) = w(t - T_s) + eta (tau_e - tau_r)(t - T_s) / b_t, eq. 16, with force_error_n
    = f_r - f on our axis (a force below the reference pushes the finger further in)."""
    return w + eta * force_error_n / bt


class StiffnessEstimator:
    """Environment stiffness k_e from tau_e = k_e (theta_e - theta), eq. 8, for one finger.

    One reading gives k_e = f / d (d = x - x_e), but an 8-bit encoder step is a third of the
    depth of a light grip, so this is the least-squares fit of eq. 8 over a fading memory:
    k_e = sum(f d) / sum(d^2).
    """

    def __init__(self, ke0: float) -> None:
        self.ke0 = ke0
        self.reset()

    def reset(self) -> None:
        self.sum_fd = 0.0
        self.sum_dd = 0.0
        self.ke = self.ke0

    def update(
        self, f: float, depth_m: float, dt: float, tau_s: float, min_depth_m: float, weight: float
    ) -> float:
        """Add one reading with weight in [0, 1] (0: the estimate holds); depths under
        min_depth_m (one encoder count) carry no information."""
        if weight > 0.0 and depth_m >= min_depth_m and f > 0.0:
            lam = math.exp(-weight * dt / tau_s)
            self.sum_fd = lam * self.sum_fd + weight * f * depth_m
            self.sum_dd = lam * self.sum_dd + weight * depth_m * depth_m
            self.ke = self.sum_fd / self.sum_dd
        return self.ke


# --- fuzzy mode observer ------------------------------------------------------------------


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


# --- adaptive terminal sliding mode, eqs. 19-34 ---------------------------------------------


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


# --- the controller -----------------------------------------------------------------------


class _Finger:
    """The per-finger state of both layers."""

    def __init__(self, p: ImpedanceParams) -> None:
        self.stiffness = StiffnessEstimator(p.ke0_n_per_m)
        self.k_eq = equivalent_stiffness(p.kt_n_per_m, p.ke0_n_per_m)
        self.est = SmcEstimates(p.a0_ns_per_m, p.b0_kg, p.tc0_n, p.tfm0_n)
        self.x_c = 0.0  # impedance output: the slider reference, m
        self.v_c = 0.0  # its rate, m/s
        self.acc_c = 0.0  # its low-passed rate of change, m/s^2
        self.w = 0.0  # w(t), eq. 16, m/s
        self.x_e = 0.0  # theta_e: slider position at contact onset, m
        self.x_touch = 0.0  # theta_e of the last contact, where free space ends, m
        self.touching = False
        self.loaded = False  # the contact has been 'firm' and 'still': k_e holds
        self.unloaded_s = 0.0  # time without a force reading while touching, s
        self.speed = 0.0  # low-passed |x'|, the motion cue, m/s
        self.mu = 0.0  # contact degree from the fuzzy observer
        self.memberships: Memberships = (1.0, 0.0, 0.0, 1.0, 0.0)
        self.s = 0.0  # sliding variable of eq. 21, m/s


class ImpedanceController:
    """Seed 003's grasping force control, one sensed finger per flexion slider:

    1. A fuzzy observer rates contact mu in [0, 1] from the finger's force and motion.
    2. One position-based impedance (eqs. 2, 11, 15) turns the force error into the slider
       reference x_c: about the plan's reference in free space, about theta_r of eq. 10
       (from the k_e estimate, eqs. 8-9) with the adaptive w(t) of eq. 16 in contact, the
       two blended by mu.
    3. An adaptive terminal sliding mode law (eqs. 21-34) drives the slider onto x_c against
       the drive's eq. 19 friction, adapting a, b, T_c and T_fm online.

    Ring/little and thumb A/A, which carry no sensor, get a plain PD to their plan references,
    as do sensed fingers outside the grasp. Slip prevention (seed 000's e_s, which seed 003
    does not have) raises the force references.
    """

    name = "impedance"
    params_type = ImpedanceParams

    slip_input = "force"

    def __init__(self, params: ImpedanceParams | None = None) -> None:
        self.params = params or ImpedanceParams()
        self._cmd = Command()
        self.reset()

    def reset(self) -> None:
        self.fingers = [_Finger(self.params) for _ in range(N_SENSED)]
        self._ref_prev: list[float] | None = None
        self._common_err = 0.0
        self._cmd = Command()

    def state(self) -> dict[str, object]:
        """Modes, memberships, k_e, w(t) and the sliding mode estimates, per finger."""
        fs = self.fingers
        m = [f.memberships for f in fs]
        return {
            "mode": ["contact" if f.mu >= 0.5 else "free" for f in fs],
            "contact_mu": [f.mu for f in fs],
            "force_zero": [x[0] for x in m],
            "force_light": [x[1] for x in m],
            "force_firm": [x[2] for x in m],
            "motion_still": [x[3] for x in m],
            "motion_moving": [x[4] for x in m],
            "k_e_n_per_m": [f.stiffness.ke for f in fs],
            "k_eq_n_per_m": [f.k_eq for f in fs],
            "x_e_m": [f.x_e for f in fs],
            "w_mps": [f.w for f in fs],
            "x_c_m": [f.x_c for f in fs],
            "s_mps": [f.s for f in fs],
            "a_hat_ns_per_m": [f.est.a for f in fs],
            "b_hat_kg": [f.est.b for f in fs],
            "tc_hat_n": [f.est.tc for f in fs],
            "tfm_hat_n": [f.est.tfm for f in fs],
        }

    def step(self, obs: Observation, dt: float) -> Command:
        # Scalar Python on lists, as the other laws: at 2 kHz numpy's per-call cost on 3- and
        # 5-element arrays dominates.
        p = self.params
        ref = obs.drive_ref.tolist()
        ref_prev = self._ref_prev if self._ref_prev is not None else ref
        pos = obs.drive_pos.tolist()
        vel = obs.drive_vel.tolist()
        force = obs.force_n.tolist()
        # Slip prevention raises the references it tightens (SlipLayer; seed 003 has none).
        raised = obs.slip_force_n.tolist()
        force_ref = [r + s for r, s in zip(obs.force_ref_n.tolist(), raised, strict=True)]
        active = obs.sensed_active.tolist()
        drive_max = obs.drive_max.tolist()
        travel = [m if m > 0.0 else 0.025 for m in drive_max]
        fingers = [(k, fg, SENSED_DOA[k]) for k, fg in enumerate(self.fingers) if active[k]]
        for k, fg, d in fingers:
            self._observe(fg, force[k], force_ref[k], pos[d], vel[d], travel[d], dt)
        # The grasp's mean force error over the fingers in contact, weighted by their mu.
        mu_sum = sum(fg.mu for _, fg, _ in fingers)
        err_sum = sum(fg.mu * (force_ref[k] - force[k]) for k, fg, _ in fingers)
        self._common_err = err_sum / mu_sum if mu_sum > 0.0 else 0.0
        target = list(ref)
        out = p.drive_forces(obs, target)
        grav, elastic = obs.gravity_drive.tolist(), obs.elastic_drive.tolist()
        tip_to_drive = obs.tip_to_drive.tolist()
        for k, fg, d in fingers:
            if self._ref_prev is None:
                fg.x_c = pos[d]
            v_d = (ref[d] - ref_prev[d]) / dt
            self._impedance(fg, force[k], force_ref[k], ref[d], v_d, dt)
            if not 0.0 <= fg.x_c <= travel[d]:
                fg.x_c = min(max(fg.x_c, 0.0), travel[d])
                fg.v_c = 0.0
            load_n = grav[d] + elastic[d] + tip_to_drive[k] * force[k]
            out[d] = self._slider_force(fg, pos[d], vel[d], travel[d], load_n, dt)
            target[d] = fg.x_c
        self._ref_prev = ref
        self._cmd.drive_force[:] = out
        self._cmd.drive_target[:] = target
        return self._cmd

    def _observe(
        self, fg: _Finger, f: float, f_r: float, x: float, v: float, travel: float, dt: float
    ) -> None:
        """Fuzzy mode, contact bookkeeping and the k_e estimate for one finger."""
        p = self.params
        fg.speed += (dt / SPEED_TAU_S) * (abs(v) - fg.speed)
        rho = f / f_r if f_r > 0.0 else (1.0 if f > 0.0 else 0.0)
        fg.mu, fg.memberships = fuzzy_contact(rho, fg.speed, p)
        count = travel / ENCODER_COUNTS
        self._track_contact(fg, f, x, count, dt)
        if not fg.touching:
            return
        # Eq. 8 assumes a fixed theta_e. Once the object hangs in the fingers it moves with
        # them, and a secant k_e that kept adapting would make eq. 10 follow the finger's own
        # depth: a per-finger force integrator that walks the object to one side. So k_e
        # learns while the contact first loads (depth and force rise together, the impact
        # included) and holds once the contact is 'firm' and 'still'.
        _, _, firm, still, _ = fg.memberships
        if firm * still >= SETTLED:
            fg.loaded = True
        learn = 0.0 if fg.loaded else 1.0 - firm * still
        ke = fg.stiffness.update(f, x - fg.x_e, dt, p.ke_tau_s, count, learn)
        fg.k_eq = equivalent_stiffness(p.kt_n_per_m, ke)

    def _impedance(
        self, fg: _Finger, f: float, f_r: float, x_d: float, v_d: float, dt: float
    ) -> None:
        """One step of the impedance (eqs. 2, 10, 11, 15) and of w(t) (eq. 16)."""
        p = self.params
        mu = fg.mu
        x_r = reference_position(fg.x_e, f_r, fg.k_eq) if fg.touching else x_d
        # Free space: the plan's reference, or where the finger last touched if further (a
        # finger that lost its contact closes again instead of opening).
        x_free = max(x_d, fg.x_touch) + p.approach_m
        x_ref = (1.0 - mu) * x_free + mu * x_r
        kt, bt = p.kt_n_per_m, p.bt_ns_per_m
        # w acts for the whole contact, not scaled by mu: a dip of the force toward 'light'
        # must not take back the closure that w has learnt (that would drop the force further).
        w = fg.w if fg.touching else 0.0
        rate = impedance_rate(fg.x_c, x_ref, (1.0 - mu) * v_d, f, w, kt, bt)
        fg.acc_c += (dt / ACC_TAU_S) * ((rate - fg.v_c) / dt - fg.acc_c)
        fg.v_c = rate
        fg.x_c += rate * dt
        if mu > 0.0:
            # Eq. 16 on the finger's own error blended with the grasp's mean error: per-finger
            # integrators also integrate the opposing fingers' disagreement, which moves the
            # free object as a whole toward one side (the parallel law has the same fix).
            err = (1.0 - p.w_common) * (f_r - f) + p.w_common * self._common_err
            fg.w = w_update(fg.w, err, mu * p.eta_w, bt)

    def _slider_force(
        self, fg: _Finger, x: float, v: float, travel: float, load_n: float, dt: float
    ) -> float:
        """The sliding mode law (eq. 24) onto x_c, and its adaptation (eqs. 31-34)."""
        p = self.params
        count = travel / ENCODER_COUNTS
        so = smc_force(fg.est, fg.x_c - x, fg.v_c - v, v, fg.v_c, fg.acc_c, count, load_n, p)
        fg.s = so.s
        if -p.u_max_n < so.force_n < p.u_max_n:
            smc_adapt(fg.est, so, v, fg.v_c, dt, p)
            return so.force_n
        # The motor saturates: what acts is not the law's force, and the estimates would
        # learn the wrong plant (the usual adaptive anti-windup).
        return math.copysign(p.u_max_n, so.force_n)

    @staticmethod
    def _track_contact(fg: _Finger, f: float, x: float, count: float, dt: float) -> None:
        """Contact onset sets theta_e (where the FSR first reads; its 0.2 N floor is under one
        encoder count of depth). A bounce is not the end: that takes LOST_CONTACT_S without
        any reading, or the slider backing off past theta_e."""
        if f > 0.0:
            fg.unloaded_s = 0.0
            if not fg.touching:
                fg.touching = True
                fg.loaded = False
                fg.x_e = fg.x_touch = x
            return
        if not fg.touching:
            return
        fg.unloaded_s += dt
        if fg.unloaded_s >= LOST_CONTACT_S or x < fg.x_e - count:
            fg.touching = False
            fg.w = 0.0
            fg.stiffness.reset()
