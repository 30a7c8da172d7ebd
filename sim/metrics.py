"""Per-trial metrics from ground truth and the controller's signals (seed 000 eqs. 5-6, Table 7)."""

from __future__ import annotations

import math
from dataclasses import dataclass

from grasplab.controllers.interface import N_SENSED, THUMB_AA, Command, Observation
from grasplab.sim.hand import FINGER_NAMES
from grasplab.sim.world import Truth

DROP_DISTANCE_M = 0.03  # object this far from where the grasp formed counts as dropped
CONTACT_LOSS_S = 0.1  # thumb or index pad off the object this long: the grasp is unstable
TRUE_SLIP_SPEED_MPS = 0.002  # pad-relative slip speed that counts as real slip


@dataclass
class TrialMetrics:
    outcome: str = "held"
    failure_reason: str = ""
    slip_distance_m: float = 0.0
    max_slip_distance_m: float = 0.0
    # Seed 000 Table 7, averaged over the fingers-only hold: |f_d - f| over the grasp's sensed
    # tips (the desired force, not slip prevention's raise); |x_ds - x_s| over its sliders,
    # x_ds the high level's reference of eq. 10 (the thumb A/A hinge on its own, in rad);
    # and the inner loop's |target - x_s| over the same sliders.
    mean_force_error_n: float = 0.0
    mean_position_error_m: float = 0.0
    mean_thumb_aa_error_rad: float = 0.0
    mean_tracking_error_m: float = 0.0
    peak_force_n: float = 0.0
    slip_detected_s: float | None = None
    true_slip_onset_s: float | None = None
    slip_events: int = 0
    contact_cost: float = 0.0
    contact_j: float = 0.0
    contact_j_max: float = 0.0
    # Grasp quality at the end of the trial from the true contacts (seed 002): force
    # closure and epsilon, the largest origin-centred ball in the grasp wrench space.
    force_closure: bool | None = None
    epsilon: float | None = None
    # Whether the open hand touched the object before it closed (seed 002 Table I counts the
    # start positions without a hand-object collision).
    start_contact: bool = False


class ContactCounters:
    """Seed 000's contact counters (eqs. 5-6), one per fingertip of the grasp.

    Each tick a counter goes up by dt while its fingertip touches the object and down by dt
    while it does not ("increasing the counter if the correct possible contact point is in
    contact with the object and decrease the counter in the opposite case"). Wrong contacts
    cost too, against the counter of the finger that makes them: a finger outside the grasp
    that touches, a finger of the grasp that touches with a phalanx but not its tip; and the
    palm, outside a power grasp, against the thumb's. J_max = n_max tc_max (eq. 5) with n_max
    the grasp's fingertips and tc_max the time counted; J = the counters' sum (eq. 6); the
    cost J_d = J_max - J (eq. 2), in finger-seconds: 0 when every fingertip of the grasp
    touched all along and nothing else did.

    Args:
        grasp_fingers: the fingers whose tips should touch (sim.hand.FINGER_NAMES).
    """

    def __init__(self, grasp_fingers: tuple[str, ...]) -> None:
        self.expected = [f in grasp_fingers for f in FINGER_NAMES]
        self.palm_allowed = len(grasp_fingers) == len(FINGER_NAMES)  # a power grasp
        self.counters = [0.0] * len(FINGER_NAMES)  # tc_finger, s
        self.elapsed_s = 0.0

    def update(
        self,
        tip_contact: tuple[bool, ...] | list[bool],
        finger_contact: tuple[bool, ...] | list[bool],
        palm_contact: bool,
        dt: float,
    ) -> None:
        """tip_contact: thumb, index, middle fingertips; finger_contact: any part of each of
        FINGER_NAMES."""
        self.elapsed_s += dt
        c = self.counters
        for i, want in enumerate(self.expected):
            touch = finger_contact[i]
            tip = tip_contact[i] if i < len(tip_contact) else touch
            if want:
                c[i] += dt if tip else -dt
                if touch and not tip:
                    c[i] -= dt  # the finger of the grasp touches, but not with its tip
            elif touch:
                c[i] -= dt
        if palm_contact and not self.palm_allowed:
            c[0] -= dt

    @property
    def j(self) -> float:
        return sum(self.counters)

    @property
    def j_max(self) -> float:
        return sum(self.expected) * self.elapsed_s

    @property
    def cost(self) -> float:
        return self.j_max - self.j


class MetricsRecorder:
    """Accumulates one trial's metrics tick by tick.

    Args:
        grasp_fingers: fingers that should touch the object (seed 000 eqs. 5-6 counters).
        crush_force_n: normal force that breaks the object (None: it does not break).
        dt: tick length, s.
        free_space: the hand moves without the object (start "free"): the outcome is "free"
            and only the tracking errors count.
    """

    def __init__(
        self,
        grasp_fingers: tuple[str, ...],
        crush_force_n: float | None,
        dt: float,
        free_space: bool = False,
    ):
        self.dt = dt
        self.free_space = free_space
        self.crush = crush_force_n
        self.contacts = ContactCounters(grasp_fingers)
        self._force_err_sum = 0.0
        self._pos_err_sum = 0.0
        self._aa_err_sum = 0.0
        self._track_err_sum = 0.0
        self._n = 0
        self._ref_pos: tuple[float, float, float] | None = None
        self._lost_s = [0.0, 0.0]  # thumb, index
        self._prev_slip = False
        self.m = TrialMetrics(outcome="free" if free_space else "held")
        self.elapsed_s = 0.0

    def update(self, t: float, truth: Truth, obs: Observation, cmd: Command, held: bool) -> None:
        """One tick. held: the weld has been released and only the fingers hold the object.

        Scalar Python: it runs every 0.5 ms tick, where numpy's per-call cost dominated."""
        dt = self.dt
        self.elapsed_s += dt
        self.contacts.update(truth.tip_contact, truth.finger_contact, truth.palm_contact, dt)
        m = self.m
        peak = max(truth.normal_n)
        if peak > m.peak_force_n:
            m.peak_force_n = peak
        if self.crush is not None and peak > self.crush and m.outcome != "crushed":
            self._fail(
                "crushed",
                f"normal force {peak:.1f} N over the crush force {self.crush:.0f} N at t={t:.3f} s",
            )
        if not held:
            return
        pos = truth.object_pos_palm_m
        if self._ref_pos is None:
            self._ref_pos = pos
        act = obs.sensed_active.tolist()
        f_err = [
            abs(r - f)
            for r, f, a in zip(obs.force_ref_n.tolist(), obs.force_n.tolist(), act, strict=True)
            if a
        ]
        if f_err:
            self._force_err_sum += sum(f_err) / len(f_err)
        x_s, x_ds = obs.drive_pos.tolist(), obs.drive_ref.tolist()
        target = cmd.drive_target.tolist()
        sliders = [i for i, a in enumerate(obs.drive_active.tolist()) if a and i != THUMB_AA]
        if sliders:
            self._pos_err_sum += sum(abs(x_ds[i] - x_s[i]) for i in sliders) / len(sliders)
            self._track_err_sum += sum(abs(target[i] - x_s[i]) for i in sliders) / len(sliders)
        self._aa_err_sum += abs(x_ds[THUMB_AA] - x_s[THUMB_AA])
        self._n += 1
        if self.free_space:
            return
        r0 = self._ref_pos
        slip = math.sqrt((pos[0] - r0[0]) ** 2 + (pos[1] - r0[1]) ** 2 + (pos[2] - r0[2]) ** 2)
        m.slip_distance_m = slip
        if slip > m.max_slip_distance_m:
            m.max_slip_distance_m = slip
        if m.true_slip_onset_s is None and any(
            v > TRUE_SLIP_SPEED_MPS
            for v, a in zip(truth.slip_speed_mps[:N_SENSED], act, strict=True)
            if a
        ):
            m.true_slip_onset_s = t
        detected = any(s and a for s, a in zip(obs.slip.tolist(), act, strict=True))
        if detected and not self._prev_slip:
            m.slip_events += 1
            if m.slip_detected_s is None:
                m.slip_detected_s = t
        self._prev_slip = detected
        if m.outcome in ("dropped", "crushed"):
            return
        if slip > DROP_DISTANCE_M or truth.floor_contact:
            where = "the table" if truth.floor_contact else f"{slip * 1000:.0f} mm from the grip"
            self._fail("dropped", f"object fell to {where} at t={t:.3f} s")
            return
        # Thumb and index pads (tips 0 and 1): lost contact for longer than CONTACT_LOSS_S.
        for k, name in ((0, "thumb"), (1, "index")):
            if truth.tip_contact[k] or not act[k]:
                self._lost_s[k] = 0.0
                continue
            self._lost_s[k] += dt
            if self._lost_s[k] >= CONTACT_LOSS_S and m.outcome == "held":
                self._fail("unstable", f"lost {name} contact at t={t - CONTACT_LOSS_S:.3f} s")

    def _fail(self, outcome: str, reason: str) -> None:
        self.m.outcome = outcome
        self.m.failure_reason = reason

    def finish(self) -> TrialMetrics:
        n = max(self._n, 1)
        self.m.mean_force_error_n = self._force_err_sum / n
        self.m.mean_position_error_m = self._pos_err_sum / n
        self.m.mean_thumb_aa_error_rad = self._aa_err_sum / n
        self.m.mean_tracking_error_m = self._track_err_sum / n
        # Eq. 5: J_max = n_max * tc_max; eq. 6: J = sum of the counters; cost J_d = J_max - J
        # (eq. 2).
        self.m.contact_j_max = self.contacts.j_max
        self.m.contact_j = self.contacts.j
        self.m.contact_cost = self.contacts.cost
        for k in (
            "slip_distance_m",
            "max_slip_distance_m",
            "mean_force_error_n",
            "mean_position_error_m",
            "mean_thumb_aa_error_rad",
            "mean_tracking_error_m",
            "peak_force_n",
            "contact_cost",
            "contact_j",
            "contact_j_max",
        ):
            v = getattr(self.m, k)
            if not math.isfinite(v):
                raise ValueError(f"metric {k} is not finite")
        return self.m
