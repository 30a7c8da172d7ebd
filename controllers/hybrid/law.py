"""Seed 002's hybrid force/position law: the closing, hybrid and retraction states."""

from __future__ import annotations

import math

from grasplab.controllers.hybrid.params import HybridParams
from grasplab.controllers.hybrid.transform import (
    ACTIONS,
    DIFF_ROW,
    FORCE_ROW,
    PAPER_RATIO,
    Q_DRIVES,
    Q_SENSED,
    RATIO_LIMITS,
    _dot,
    errors,
    joint_command,
    transform,
    transformed,
)
from grasplab.controllers.interface import Law, dead_zone
from grasplab.core.signals import (
    INDEX,
    MIDDLE,
    N_DOA,
    RING_LITTLE,
    SENSED_DOA,
    THUMB_AA,
    THUMB_FE,
    Command,
    Observation,
)


class HybridController(Law):
    """Seed 002's state machine: closing, hybrid force/position, retraction.

    Closing (position control until contact): each active sensed finger's slider tracks the
    plan's reference plus an overshoot that grows at closing_speed_mps until that fingertip
    reads contact_force_n, so a finger stops where it touches. When every active sensed
    finger has touched (latched), the hybrid state starts.

    Hybrid: the law of seed 002 Sec. V-B in x = T q (eq. 1), e from eq. 2, u_x = D e,
    u_q = T^T u_x. The paper's u_q is a tendon force; these drives are not backdrivable (a
    slider force moves nothing below the ~60 N static friction), so u_q is a velocity
    command instead: it is integrated into the slider setpoints q* that the stiff inner PD
    loop tracks. The position part of q is those setpoints, not the encoders: with the
    drives' stiction band (about 0.3 mm at k_p) and 0.1 mm encoder steps, integrating an
    encoder error would hunt; the inner loop closes the encoder loop. The hand-over is
    bumpless: q* starts at the closing setpoints and x_ref at T q* and the measured force
    sum, then ramps over ramp_s to its goal: the plan's thumb rotation, the sum of
    obs.force_ref_n over the active tips, x_3 = 0 (the fingers close closure_ratio times the
    thumb; by default the ratio at hand-over, because this hand's plans put it anywhere from
    about 0.9 (egg) to 5.6 (cup), so the paper's fixed 3/2 would shove the object), and the
    plan's finger difference. Ring and little carry no sensor and stay outside T: their
    slider keeps the plan's position, as in the paper's three-finger KTHand they do not exist.

    Retraction (act("release")): the sliders open at retract_speed_mps; the object is let go.

    Slip prevention (seed 000's e_s) raises the force row's reference (the fingertip
    references it tightens, summed).
    """

    name = "hybrid"
    params_type = HybridParams
    actions = ACTIONS
    slip_input = "force"
    hands_over = True
    params: HybridParams

    def reset(self) -> None:
        self.mode = "closing"
        self.setpoint = [0.0] * N_DOA  # q*: what the inner loop tracks, drive order
        self.overshoot_m = [0.0] * len(SENSED_DOA)  # closing past the plan, per sensed tip
        self.contact = [False] * len(SENSED_DOA)  # latched contact, per sensed tip
        self.hybrid_since_s: float | None = None
        self.ratio = PAPER_RATIO
        self.t_mat: list[list[float]] = transform(PAPER_RATIO).tolist()
        self.x_start = [0.0] * 4  # x_ref at hand-over
        self.x_ref = [0.0] * 4
        self.x = [0.0] * 4
        self.e = [0.0] * 4
        self.ramp = 0.0
        self._q_start = [0.0] * 4
        self._f_last = [0.0] * 4
        self._fingers = (True, True)
        self._release_pending = False
        self._cmd = Command()
        self._slack = 0.0  # the hand's tendon slack (obs.hand), m

    @property
    def grasp_formed(self) -> bool:
        """The hybrid state has reached its goal references (the ramp is done): until then
        the fingers are still moving the grasp toward it."""
        return self.mode == "hybrid" and self.ramp >= 1.0

    def act(self, name: str) -> None:
        """A user action: "release" opens the hand (retraction) from any state."""
        if name not in ACTIONS:
            super().act(name)
        self._release_pending = True

    def handover(self, obs: Observation, last: Command) -> None:
        """Take over a live grasp without a jump: the setpoints start at the previous law's
        targets; if every active fingertip already touches, straight into the hybrid state."""
        self.setpoint = [float(v) for v in last.drive_target]
        for k, doa in enumerate(SENSED_DOA):
            self.overshoot_m[k] = max(0.0, self.setpoint[doa] - float(obs.drive_ref[doa]))
            self.contact[k] = bool(obs.force_n[k] >= self.params.contact_force_n)
        if self._all_touch(obs):
            self._enter_hybrid(obs)

    def state(self) -> dict[str, object]:
        """State-machine state, contacts, x, x_ref and e in the transformed space. While
        closing, x is T q* of the closing setpoints (ratio as it stands) and x_ref = x."""
        ratio, x, x_ref = self.ratio, self.x, self.x_ref
        if self.mode == "closing":  # computed for the readout, nothing kept
            q = self._q(self.setpoint)
            ratio = self._closing_ratio(q, *self._fingers)
            x = transformed(transform(ratio, *self._fingers), q, self._f_last)
            x_ref = x
        return {
            "state": self.mode,
            "contact": list(self.contact),
            "closure_ratio": ratio,
            "x": list(x),
            "x_ref": list(x_ref),
            "e": list(self.e),
            "ramp": self.ramp,
            "hybrid_since_s": self.hybrid_since_s,
            "setpoint": list(self.setpoint),
        }

    def step(self, obs: Observation, dt: float) -> Command:
        self._slack = obs.hand.tendon_slack_m
        if self._release_pending:
            self.mode = "retraction"
            self._release_pending = False
        if self.mode == "closing":
            self._closing(obs, dt)
            if self._all_touch(obs):
                self._enter_hybrid(obs)
        elif self.mode == "hybrid":
            self._hybrid(obs, dt)
        else:
            self._retraction(dt)
        p = self.params
        self._cmd.drive_force[:] = p.drive_forces(obs, self.setpoint)
        self._cmd.drive_target[:] = self.setpoint
        return self._cmd

    # --- states --------------------------------------------------------------------------

    def _closing(self, obs: Observation, dt: float) -> None:
        """Seed 002 Sec. V-C state 1: position control toward the plan until contact."""
        p = self.params
        ref = obs.drive_ref.tolist()
        top = obs.drive_max.tolist()
        force = obs.force_n.tolist()
        act = obs.sensed_active.tolist()
        self._fingers = (act[1], act[2])
        sp = self.setpoint
        sp[:] = ref
        for k, doa in enumerate(SENSED_DOA):
            if not act[k]:
                continue
            if force[k] >= p.contact_force_n:
                self.contact[k] = True
            if not self.contact[k]:
                o = self.overshoot_m[k] + p.closing_speed_mps * dt
                self.overshoot_m[k] = min(o, p.closing_overshoot_max_m)
            sp[doa] = min(ref[doa] + self.overshoot_m[k], top[doa])
        self._f_last = self._f(obs)

    def _enter_hybrid(self, obs: Observation) -> None:
        """Bumpless hand-over: the hybrid references start where closing left off."""
        self.mode = "hybrid"
        self.hybrid_since_s = float(obs.time_s)
        act = obs.sensed_active.tolist()
        self._fingers = (act[1], act[2])
        q = self._q(self.setpoint)
        fixed = self.params.closure_ratio
        self.ratio = fixed if fixed > 0.0 else self._closing_ratio(q, *self._fingers)
        self.t_mat = transform(self.ratio, *self._fingers).tolist()
        self._q_start = q
        self.x_start = transformed(self.t_mat, q, self._f(obs))
        self.x_ref = list(self.x_start)
        self.x = list(self.x_start)
        self.e = [0.0] * 4
        self.ramp = 0.0

    def _hybrid(self, obs: Observation, dt: float) -> None:
        """Seed 002 Sec. V-C state 2: eqs. 1-2 and u_q = T^T D e, ramped references."""
        p = self.params
        t_mat = self.t_mat
        elapsed = float(obs.time_s) - (self.hybrid_since_s or 0.0)
        s = 1.0 if p.ramp_s <= 0.0 else min(max(elapsed / p.ramp_s, 0.0), 1.0)
        self.ramp = s
        self.x_ref = [a + s * (b - a) for a, b in zip(self.x_start, self._goal(obs), strict=True)]
        q = self._q(self.setpoint)
        self.e = errors(t_mat, self.x_ref, q, self._f(obs))
        self.e[FORCE_ROW] = dead_zone(self.e[FORCE_ROW], p.force_deadband_n)
        self.x = [r - e for r, e in zip(self.x_ref, self.e, strict=True)]
        gains = (p.d_aa_per_s, p.d_force_m_per_ns, p.d_ratio_per_s, p.d_diff_per_s)
        u_q = joint_command(t_mat, gains, self.e)
        top = obs.drive_max.tolist()
        lim, slack = p.squeeze_max_m, self._slack
        for j, doa in enumerate(Q_DRIVES):
            v = q[j] + u_q[j] * dt
            if doa != THUMB_AA:
                q0 = self._q_start[j]
                v = min(max(v, q0 - lim, 0.0), q0 + lim, top[doa] - slack) + slack
            else:
                v = min(v, top[doa])
            self.setpoint[doa] = v
        self.setpoint[RING_LITTLE] = float(obs.drive_ref[RING_LITTLE])

    def _retraction(self, dt: float) -> None:
        """Seed 002 Sec. V-C state 3: open the sliders, thumb rotation held."""
        step = self.params.retract_speed_mps * dt
        for doa in (INDEX, MIDDLE, THUMB_FE, RING_LITTLE):
            self.setpoint[doa] = max(self.setpoint[doa] - step, 0.0)

    # --- helpers -------------------------------------------------------------------------

    def _goal(self, obs: Observation) -> list[float]:
        """Final hybrid references: the plan's thumb rotation, the grip's force sum over the
        active tips, x_3 = 0, the plan's finger difference (row 4 of T on the plan)."""
        plan = self._q(obs.drive_ref.tolist())
        refs, act = obs.force_ref_n.tolist(), obs.sensed_active.tolist()
        raised = obs.slip_force_n.tolist()  # slip prevention's raise (SlipLayer)
        force = sum(r + s for r, s, a in zip(refs, raised, act, strict=True) if a)
        return [plan[0], force, 0.0, _dot(self.t_mat[DIFF_ROW], plan)]

    def _all_touch(self, obs: Observation) -> bool:
        act = obs.sensed_active.tolist()
        return any(act) and all(c for c, a in zip(self.contact, act, strict=True) if a)

    def _q(self, drive_values: list[float]) -> list[float]:
        """Eqs. 1-2's joint variables: the thumb's A/A, then each flexion drive's travel past
        its tendon's slack (where the finger starts to close)."""
        s = self._slack
        return [drive_values[d] - (0.0 if d == THUMB_AA else s) for d in Q_DRIVES]

    @staticmethod
    def _f(obs: Observation) -> list[float]:
        """Fingertip forces lined up with q (zero for the thumb base and inactive tips)."""
        f, act = obs.force_n.tolist(), obs.sensed_active.tolist()
        return [0.0 if k is None or not act[k] else f[k] for k in Q_SENSED]

    @staticmethod
    def _closing_ratio(q: list[float], index_active: bool, middle_active: bool) -> float:
        """Mean closure of the active opposing fingers over the thumb's, in RATIO_LIMITS."""
        fingers = [v for v, a in ((q[1], index_active), (q[2], middle_active)) if a]
        mean = sum(fingers) / len(fingers) if fingers else 0.0
        lo, hi = RATIO_LIMITS
        if q[3] <= 0.0:
            return hi if mean > 0.0 else PAPER_RATIO
        r = mean / q[3]
        return hi if math.isnan(r) else min(max(r, lo), hi)
