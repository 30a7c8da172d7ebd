"""Seed 003's grasping force control: fuzzy-switched impedance over adaptive terminal sliding
mode, one sensed finger per flexion slider."""

from __future__ import annotations

import math

from grasplab.controllers.impedance.fuzzy import Memberships, fuzzy_contact
from grasplab.controllers.impedance.impedance import (
    StiffnessEstimator,
    equivalent_stiffness,
    impedance_rate,
    reference_position,
    w_update,
)
from grasplab.controllers.impedance.params import (
    ACC_TAU_S,
    ENCODER_COUNTS,
    LOST_CONTACT_S,
    SETTLED,
    SPEED_TAU_S,
    ImpedanceParams,
)
from grasplab.controllers.impedance.smc import SmcEstimates, smc_adapt, smc_force
from grasplab.controllers.interface import Law
from grasplab.core.signals import N_SENSED, SENSED_DOA, Command, Observation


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


class ImpedanceController(Law):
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
    params: ImpedanceParams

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
