"""Hierarchical grasp control of seed 001 (Fig. 6): finger force PIDs (Fig. 3), the
object-position PID (eqs. 6-8) and the stable-pose layer (sec. II-D)."""

from __future__ import annotations

import math

import numpy as np

from grasplab.controllers.hierarchical.grip import (
    FINGERS,
    centroid,
    grip_strength,
    object_angle,
    partition,
    resultant,
    u_limits,
)
from grasplab.controllers.hierarchical.params import HierarchicalParams
from grasplab.controllers.hierarchical.pose import (
    bounds_penalty,
    contact_offsets,
    contact_penalty,
    pose_features,
)
from grasplab.controllers.interface import Law, add_tip_loads, dead_zone, force_correction
from grasplab.controllers.posegmm import PoseModel
from grasplab.core.signals import (
    N_DOA,
    N_SENSED,
    RING_LITTLE,
    SENSED_DOA,
    THUMB_AA,
    Command,
    Observation,
)

POSE_EVERY = 10  # ticks between pose-layer updates: the kinematic terms change every 5 ms


class HierarchicalController(Law):
    """Seed 001 Fig. 6 on the slider hand.

    Low level (Fig. 3): one PID per sensed finger on its fingertip force; the paper's PID
    drives motor voltage, here its output is a slider correction x_f added to the plan's
    reference, which the inner slider PD tracks (the drives are not backdrivable, so force
    is commanded through position, as in controllers.parallel). The slider force also
    carries the J^T f load term of seed 000 eq. 10.

    High level (Fig. 6): a PID on the object position error alpha_o^r - alpha_o gives u*,
    partitioned with the grip strength g* into the finger references by eq. 8. Once it runs,
    each finger's integral acts on its own error (the paper's per-finger PIDs): a u* off
    the equilibrium u_eq makes the opposing loops push the object along the closing path,
    and the high-level integral finds the u* that holds alpha_o at its reference. Before it
    runs, nothing closes that differential mode, and the integrals see the grip error
    g* - g alone (see _force_loops). In a power grasp
    (ring and little closed, the palm holding the object) alpha_o does not move with u:
    u* stays 0, as seed 001 treats precision grasps only.

    Pose layer (sec. II-D): with a PoseModel, alpha_o^r and the thumb A/A target move at
    ref_rate toward R* = E[R | L] (GMR) while L lies near the demonstrations. The
    pose-quality indexes eta_B (eq. 10) and eta_C (eq. 11) are computed every 5 ms from the
    current pose; with a model, also the pose's distance from R* and eq. 9's likelihood.

    Slip prevention (seed 000's e_s) raises the finger force references after eq. 8.
    """

    name = "hierarchical"
    params_type = HierarchicalParams
    slip_input = "force"
    hands_over = True
    uses_pose_model = True
    params: HierarchicalParams

    def __init__(
        self, params: HierarchicalParams | None = None, pose_model: PoseModel | None = None
    ) -> None:
        self.pose_model = pose_model
        super().__init__(params)

    def set_pose_model(self, model: PoseModel | None) -> None:
        self.pose_model = model

    def reset(self) -> None:
        self._cmd = Command()
        self._tick = 0
        self.force_integral = [0.0] * N_SENSED  # int (f^r - f) dt, N s
        self.x_f = [0.0] * N_SENSED  # force PIDs' slider corrections, m
        self._f_prev = [0.0] * N_SENSED
        self._df = [0.0] * N_SENSED  # filtered df/dt, N/s
        self._touching = [False] * N_SENSED
        self.force_ref = [0.0] * N_SENSED  # f^r from eq. 8, N
        self.g = 0.0  # eq. 4 on the readings
        self.g_star = 0.0
        self.u = 0.0  # eq. 6 on the readings
        self.u_star = 0.0
        self.alpha_o = 0.0
        self.alpha_ref = 0.0
        self._alpha_prev: float | None = None
        self._dalpha = 0.0
        self.alpha_integral = 0.0  # int (alpha^r - alpha) dt, rad s
        self.engaged_s: float | None = None  # when the high-level loop started
        self._alpha_base = 0.0  # alpha_o^r before the sine, rate-limited toward its goal
        self._alpha_latched = 0.0  # alpha_o when the high-level loop started
        self._model_goal: float | None = None  # the GMM's alpha_o*, while it steers
        self._aa_offset = 0.0  # thumb A/A target minus the plan's, rad
        self.eta_b: float | None = None
        self.eta_c: float | None = None
        self.pose_error: float | None = None
        self.pose_loglik: float | None = None
        self.r_star: dict[str, float] | None = None
        self.query_sigma: float | None = None

    def handover(self, obs: Observation, last: Command) -> None:
        """Take over a live grasp without a jump: seed each force integral so that x_f
        reproduces the previous law's slider target at the current force error (u* = 0);
        the high-level loop then starts from the object's present alpha_o."""
        p = self.params
        active = obs.sensed_active.tolist()
        force = obs.force_n.tolist()
        refs = obs.force_ref_n.tolist()
        fingers = [k for k in FINGERS if active[k]]
        if not (active[0] and fingers) or p.kfi_m_per_ns <= 0.0:
            return
        self.g_star = p.grip_n or grip_strength(refs[0], [refs[k] for k in fingers])
        f_th, f_fi = partition(self.g_star, 0.0, len(fingers))
        lim = p.xf_max_m
        for k in [0, *fingers]:
            d = SENSED_DOA[k]
            x = max(-lim, min(lim, float(last.drive_target[d] - obs.drive_ref[d])))
            ref = max(f_th if k == 0 else f_fi, p.f_min_n)
            self.force_integral[k] = (x - p.kfp_m_per_n * (ref - force[k])) / p.kfi_m_per_ns
            self.x_f[k] = x
            self._touching[k] = force[k] > 0.0
            self._f_prev[k] = force[k]

    def state(self) -> dict[str, object]:
        """The law's internal state, for the live readouts."""
        return {
            "g_n": self.g,
            "g_star_n": self.g_star,
            "u_n": self.u,
            "u_star_n": self.u_star,
            "alpha_o_rad": self.alpha_o,
            "alpha_ref_rad": self.alpha_ref,
            "force_ref_n": list(self.force_ref),
            "x_f_m": list(self.x_f),
            "engaged": self.engaged_s is not None,
            "engaged_s": self.engaged_s,
            "eta_B": self.eta_b,
            "eta_C_m": self.eta_c,
            "pose_error": self.pose_error,
            "pose_loglik": self.pose_loglik,
            "alpha_star_rad": self.r_star.get("alpha_o") if self.r_star is not None else None,
            "pose_query_sigma": self.query_sigma,
        }

    def step(self, obs: Observation, dt: float) -> Command:
        # Scalar Python on lists, as in controllers.parallel: numpy's per-call cost on 3- and
        # 5-element arrays dominates a 2 kHz step.
        p = self.params
        active = obs.sensed_active.tolist()
        force = obs.force_n.tolist()
        tips = obs.tip_pos_palm_m.tolist()
        fingers = [k for k in FINGERS if active[k]]
        n = len(fingers)
        precision = active[0] and n > 0 and not bool(obs.drive_active[RING_LITTLE])
        refs_in = obs.force_ref_n.tolist()
        if n:
            self.g = grip_strength(force[0], [force[k] for k in fingers])
            self.u = resultant(force[0], [force[k] for k in fingers])
            # g* = 0: the lab's grip slider sets force_ref_n; eq. 4 on those references is
            # the grip strength they ask for (grip_refs' thumb T, fingers T/2 give g* = T).
            self.g_star = p.grip_n or grip_strength(refs_in[0], [refs_in[k] for k in fingers])
            c = centroid([tips[0]] + [tips[k] for k in fingers])
            hand = obs.hand
            self.alpha_o = object_angle(c[0], c[2], hand.middle_base_xz_m, hand.thumb_base_xz_m)
        if self._tick % POSE_EVERY == 0:
            self._pose_layer(obs, tips, active, dt * POSE_EVERY)
        self._tick += 1
        if precision:
            self._high_level(obs.time_s, all(force[k] > 0.0 for k in [0, *fingers]), dt, n)
        else:
            self.u_star = 0.0
        if n:
            f_th, f_fi = partition(self.g_star, self.u_star, n)
            refs = [max(f_th, p.f_min_n)] + [max(f_fi, p.f_min_n)] * 2
        else:
            refs = list(refs_in)
        # Slip prevention raises the fingertip references it tightens (SlipLayer).
        refs = [r + s for r, s in zip(refs, obs.slip_force_n.tolist(), strict=True)]
        target = obs.drive_ref.tolist()
        self._force_loops(refs, force, active, obs.drive_pos.tolist(), target, dt)
        target[THUMB_AA] += self._aa_offset
        self._cmd.drive_force[:] = p.drive_forces(obs, target)
        add_tip_loads(self._cmd.drive_force, obs.floats, obs.flags)
        self._cmd.drive_target[:] = target
        return self._cmd

    def _force_loops(
        self,
        refs: list[float],
        force: list[float],
        active: list[bool],
        pos: list[float],
        target: list[float],
        dt: float,
    ) -> None:
        """Fig. 3 per finger: x_f = k_p e + k_i int e dt - k_d df/dt, added to the plan's
        slider reference; the integral stops while x_f is saturated (anti-windup).

        A per-finger integral also integrates the opposing fingers' disagreement (eq. 8's
        references at u* = 0 are not in equilibrium when u_eq != 0). Without the
        high-level loop to answer it, a finger's free underactuated mode absorbs it: at
        constant force the finger rolls on along the object, its slider creeping, until
        at hand-over the pad slides off (the bottle in the lab, while the scene holds it).
        So until that loop runs the integrals see only the grip error; after, the share
        integral_common of it (0: seed 001)."""
        p = self.params
        lim = p.xf_max_m
        plan = list(target)
        n = max(sum(active[k] for k in FINGERS), 1)
        grip_err = self.g_star - self.g
        # Until the high-level loop runs, nothing closes the differential mode (u_eq is
        # unknown): the integrals see the grip error alone.
        w = p.integral_common if self.engaged_s is not None else 1.0
        beta = dt / (p.force_filter_s + dt)
        for k in range(N_SENSED):
            if not active[k]:
                self.x_f[k] = 0.0
                self.force_ref[k] = 0.0
                continue
            self.force_ref[k] = refs[k]
            err = refs[k] - force[k]
            # Derivative on the reading, not the error: a reference step (eq. 8 moves them
            # every tick) gives no kick.
            self._df[k] += beta * ((force[k] - self._f_prev[k]) / dt - self._df[k])
            self._f_prev[k] = force[k]
            rest = p.kfp_m_per_n * err - p.kfd_ms_per_n * self._df[k]
            touching = force[k] > 0.0
            if touching and not self._touching[k] and p.kfi_m_per_ns > 0.0:
                # Bumpless touch: while the finger closed on air the integral wound up on the
                # whole reference and its target ran ahead of the slider; at first contact
                # the target is cut back to where the slider is (plus the proportional
                # term), or the wound-up correction would overshoot the force about twofold.
                d = SENSED_DOA[k]
                at_slider = (pos[d] - plan[d]) / p.kfi_m_per_ns
                self.force_integral[k] = min(self.force_integral[k], max(at_slider, 0.0))
            self._touching[k] = touching
            # What the integral sees: the finger's own error (seed 001's per-finger PID,
            # integral_common = 0) blended with its share of the grip error g* - g (eq. 8
            # at u = 0: the thumb carries g, each finger g/n).
            share = 1.0 if k == 0 else 1.0 / n
            e_int = dead_zone((1.0 - w) * err + w * share * grip_err, p.integral_deadband_n)
            self.force_integral[k], self.x_f[k] = force_correction(
                self.force_integral[k], rest, e_int, p.kfi_m_per_ns, lim, dt
            )
            target[SENSED_DOA[k]] += self.x_f[k]

    def _high_level(self, t: float, contact: bool, dt: float, n: int) -> None:
        """Fig. 6's object-position PID: u* = k_p e + k_i int e dt - k_d dalpha_o/dt, with
        e = alpha_o^r - alpha_o, held inside the u* range that keeps eq. 8's references at
        f_min (conditional integration); it waits for hl_start_s and contact on every tip."""
        p = self.params
        if self.engaged_s is None:
            if t < p.hl_start_s or not contact:
                self.u_star = 0.0
                self.alpha_ref = self.alpha_o
                return
            self.engaged_s = t
            self._alpha_latched = self._alpha_base = self.alpha_o
        # The goal: the GMM's alpha_o* while it steers, else the reference (or where the
        # grasp formed) plus the start-pose shift; read every tick, so live changes apply.
        goal = self._model_goal
        if goal is None:
            goal = (p.alpha_ref_rad or self._alpha_latched) + p.alpha_shift_rad
        if p.ref_rate_rad_s > 0.0:
            self._alpha_base += _toward(self._alpha_base, goal, p.ref_rate_rad_s * dt)
        else:
            self._alpha_base = goal
        a_beta = dt / (p.alpha_filter_s + dt)
        if self._alpha_prev is not None:
            self._dalpha += a_beta * ((self.alpha_o - self._alpha_prev) / dt - self._dalpha)
        self._alpha_prev = self.alpha_o
        phase = 2.0 * math.pi * (t - self.engaged_s) / p.sine_period_s
        self.alpha_ref = self._alpha_base + p.sine_amp_rad * math.sin(phase)
        err = self.alpha_ref - self.alpha_o
        lo, hi = u_limits(self.g_star, p.f_min_n, n)
        rest = p.kap_n_per_rad * err - p.kad_ns_per_rad * self._dalpha
        trial = self.alpha_integral + err * dt
        # Integrate only with every tip on the object (alpha_o is meaningless otherwise)
        # and while u* is inside its range, or when the step brings it back inside.
        u_trial = rest + p.kai_n_per_rad_s * trial
        if contact and (lo < u_trial < hi or abs(trial) < abs(self.alpha_integral)):
            self.alpha_integral = trial
        u = rest + p.kai_n_per_rad_s * self.alpha_integral
        self.u_star = hi if u > hi else lo if u < lo else u

    def _pose_layer(
        self, obs: Observation, tips: list[list[float]], active: list[bool], dt: float
    ) -> None:
        """Eqs. 10-11 on the current pose, and with a model, GMR toward R* (sec. II-D)."""
        pos = obs.drive_pos.tolist()
        hi = obs.drive_max.tolist()
        lo = [0.0] * N_DOA
        lo[THUMB_AA] = float(obs.drive_min[THUMB_AA])
        drives = [i for i, a in enumerate(obs.drive_active.tolist()) if a and hi[i] > lo[i]]
        if drives:
            self.eta_b = bounds_penalty(
                [pos[i] for i in drives], [lo[i] for i in drives], [hi[i] for i in drives]
            )
        if active[0] and any(active[k] for k in FINGERS):
            normals = obs.tip_normal_palm.tolist()
            offsets = contact_offsets(tips, normals, active, obs.hand.pad_radius_m)
            self.eta_c = contact_penalty(offsets)
        model = self.pose_model
        if model is None or not all(active):
            return
        feats = pose_features(pos, tips, obs.hand)
        if not all(name in feats for name in model.names):
            return
        q = [feats[nm] for nm in model.object_features]
        r_star = model.regress(q)
        self.query_sigma = model.query_sigma(q)
        self.r_star = dict(zip(model.controllable, r_star.tolist(), strict=True))
        r_now = np.array([feats[nm] for nm in model.controllable])
        nr = len(model.controllable)
        # Distance of the pose from R* in the model's normalised units (range [-1, 1] over
        # the demonstrations), RMS over the controllable features.
        dz = (r_now - r_star) / model.scale[:nr]
        self.pose_error = float(np.sqrt(np.mean(dz * dz)))
        self.pose_loglik = model.log_likelihood([feats[nm] for nm in model.names])
        p = self.params
        self._model_goal = None
        if (
            not p.use_pose_model
            or self.engaged_s is None
            or obs.time_s - self.engaged_s < p.adapt_after_s
            or self.query_sigma > p.trust_sigma
        ):
            return
        # Steer only within the demonstrated range of each feature: far from the data the
        # regression extrapolates, and its R* means nothing.
        goal = np.clip(
            r_star, model.offset[:nr] - model.scale[:nr], model.offset[:nr] + model.scale[:nr]
        )
        want = dict(zip(model.controllable, goal.tolist(), strict=True))
        self._model_goal = want.get("alpha_o")
        if "drive_thumb_aa" in want:
            # Theta_np*: the non-proximal joint, in position (sec. II-D).
            aa = want["drive_thumb_aa"] - float(obs.drive_ref[THUMB_AA])
            step = p.ref_rate_rad_s * dt
            self._aa_offset += _toward(self._aa_offset, aa, step) if step > 0.0 else aa


def _toward(x: float, goal: float, step: float) -> float:
    """The increment that moves x toward goal by at most step."""
    d = goal - x
    return d if abs(d) <= step else math.copysign(step, d)
