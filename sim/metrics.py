"""Per-trial metrics from ground truth and the controller's signals (seed 000 eqs. 5-6, Table 7)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from grasplab.core.jit import kernel
from grasplab.core.signals import (
    O_DRIVE_ACTIVE,
    O_FORCE,
    O_FORCE_REF,
    O_POS,
    O_REF,
    O_SENSED_ACTIVE,
    O_SLIP,
    THUMB_AA,
    Command,
    Observation,
)
from grasplab.sim.hand import FINGER_NAMES
from grasplab.sim.tick import FLOOR, FOUND, OBJ_POS, PALM, TIP_STRIDE, TIPS, WALL

DROP_DISTANCE_M = 0.03  # object this far from where the grasp formed counts as dropped
CONTACT_LOSS_S = 0.1  # thumb or index pad off the object this long: the grasp is unstable
TRUE_SLIP_SPEED_MPS = 0.002  # pad-relative slip speed that counts as real slip
# ... when it lasts this long: the silicone caps' give lets a pad slide for a few milliseconds
# as a load comes on it (7 ms, 0.03 mm, as the scene lets go of a held highlighter), which
# is not a slip of the grasp.
TRUE_SLIP_HOLD_S = 0.01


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
    # A giving wall's deepest press under any pad (sim.objects.Wall; 0 for a rigid object), m.
    peak_wall_deflection_m: float = 0.0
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
    # The probe's actual travel along its pushes and the arm's peak force along them (the
    # arm yields: sim.perturb.ProbeArm), the most over the trial.
    probe_travel_m: float = 0.0
    probe_peak_force_n: float = 0.0
    # When the trial failed (the time its failure_reason gives), s; None while held.
    failed_s: float | None = None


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
        self.expected = np.array([f in grasp_fingers for f in FINGER_NAMES])
        self.palm_allowed = len(grasp_fingers) == len(FINGER_NAMES)  # a power grasp
        self.state = np.zeros(len(FINGER_NAMES) + 1)  # tc_finger per finger (s), time counted

    @property
    def counters(self) -> np.ndarray:
        return self.state[: len(FINGER_NAMES)]

    @property
    def elapsed_s(self) -> float:
        return float(self.state[-1])

    def update(
        self,
        tip_contact: tuple[bool, ...] | list[bool],
        finger_contact: tuple[bool, ...] | list[bool],
        palm_contact: bool,
        dt: float,
    ) -> None:
        """tip_contact: thumb, index, middle fingertips; finger_contact: any part of each of
        FINGER_NAMES."""
        tips = np.array(tip_contact, dtype=float)
        fingers = np.array(finger_contact, dtype=float)
        palm = float(palm_contact)
        count_contacts(self.state, self.expected, self.palm_allowed, tips, fingers, palm, dt)

    @property
    def j(self) -> float:
        return sum(self.counters.tolist())

    @property
    def j_max(self) -> float:
        return int(self.expected.sum()) * self.elapsed_s

    @property
    def cost(self) -> float:
        return self.j_max - self.j


@kernel
def count_contacts(
    state: np.ndarray,
    expected: np.ndarray,
    palm_allowed: bool,
    tip_found: np.ndarray,
    finger_found: np.ndarray,
    palm_found: float,
    dt: float,
) -> None:
    """One tick of the counters (ContactCounters; eqs. 5-6): state holds the counters and,
    last, the time counted; a contact is a found count above zero."""
    n = expected.shape[0]
    state[n] += dt
    for i in range(n):
        touch = finger_found[i] > 0.0
        tip = tip_found[i] > 0.0 if i < tip_found.shape[0] else touch
        if expected[i]:
            state[i] += dt if tip else -dt
            if touch and not tip:
                state[i] -= dt  # the finger of the grasp touches, but not with its tip
        elif touch:
            state[i] -= dt
    if palm_found > 0.0 and not palm_allowed:
        state[0] -= dt


# The recorder's accumulators, one float array (MetricsRecorder.acc).
_F_ERR, _POS_ERR, _AA_ERR, _TRACK_ERR, _N = range(5)
_HAS_REF, _REF = 5, 6  # the object's place where the fingers took it (3 values)
_LOST = 9  # thumb's and index's time off the object (2 values)
_PREV_SLIP, _PEAK, _SLIP, _MAX_SLIP, _TRUE_ONSET, _EVENTS, _DETECTED = range(11, 18)
_FAILED, _EVENT_X = 18, 19  # 0 while no failure is scored, 1 crushed, 2 dropped, 3 unstable
_SLIDING_SINCE = 20  # when the pads began to slide faster than TRUE_SLIP_SPEED_MPS (NaN: not)
_PEAK_WALL = 21  # a giving wall's deepest press so far
_ACC = 22
# What update_metrics returns: the failure scored this tick.
NO_EVENT, CRUSHED, DROPPED_TABLE, DROPPED_AWAY, LOST_THUMB, LOST_INDEX = range(6)


@kernel
def update_metrics(
    acc: np.ndarray,
    counters: np.ndarray,
    expected: np.ndarray,
    cfg: np.ndarray,
    sd: np.ndarray,
    obs_f: np.ndarray,
    obs_b: np.ndarray,
    target: np.ndarray,
    t: float,
    held: bool,
) -> int:
    """One tick of a trial's metrics from the truth in sensordata (sim.tick's layout).

    Args:
        acc: the accumulators (layout above), updated.
        counters, expected: the contact counters (count_contacts).
        cfg: dt, crush force (NaN: does not break), free space (0/1), palm allowed (0/1),
            a giving wall's crush deflection (NaN: no wall; its plates' presses are then
            sensordata's last entries, sim.tick.WALL).
        obs_f, obs_b: the observation's floats and flags (controllers.interface.OBS_FLOATS,
            OBS_FLAGS).
        target: the inner loop's target (Command.drive_target).
        held: only the fingers hold the object (the scene has let go).
    Returns:
        the failure scored this tick (NO_EVENT, CRUSHED, ...); acc[_EVENT_X] its figure.
    """
    dt, crush, free_space = cfg[0], cfg[1], cfg[2] > 0.0
    count_contacts(
        counters,
        expected,
        cfg[3] > 0.0,
        sd[TIPS:FOUND:TIP_STRIDE],
        sd[FOUND : FOUND + 5],
        sd[PALM],
        dt,
    )
    peak = 0.0
    for k in range(3):
        fn = sd[TIPS + k * TIP_STRIDE + 1]
        if fn > peak:
            peak = fn
    if peak > acc[_PEAK]:
        acc[_PEAK] = peak
    event = NO_EVENT
    if crush == crush and peak > crush and acc[_FAILED] != 1.0:
        acc[_FAILED], acc[_EVENT_X], event = 1.0, peak, CRUSHED
    dent = cfg[4]
    if dent == dent:  # a giving wall: crushed when a plate is pressed in past its deflection
        for k in range(3):
            x = sd[WALL + k]
            if x > acc[_PEAK_WALL]:
                acc[_PEAK_WALL] = x
        if acc[_PEAK_WALL] > dent and acc[_FAILED] != 1.0:
            acc[_FAILED], acc[_EVENT_X], event = 1.0, acc[_PEAK_WALL], CRUSHED
    if not held:
        return event
    pos = sd[OBJ_POS.start : OBJ_POS.stop]
    if acc[_HAS_REF] == 0.0:
        acc[_HAS_REF] = 1.0
        acc[_REF : _REF + 3] = pos
    # Seed 000 Table 7: |f_d - f| over the grasp's sensed tips, |x_ds - x_s| over its sliders.
    sensed, f_d, f = obs_b[O_SENSED_ACTIVE:], obs_f[O_FORCE_REF:], obs_f[O_FORCE:]
    x_s, x_ds, drives = obs_f[O_POS:], obs_f[O_REF:], obs_b[O_DRIVE_ACTIVE:]
    err, n = 0.0, 0
    for k in range(3):
        if sensed[k]:
            err += abs(f_d[k] - f[k])
            n += 1
    if n:
        acc[_F_ERR] += err / n
    pos_err, track_err, n = 0.0, 0.0, 0
    for i in range(5):
        if drives[i] and i != THUMB_AA:
            pos_err += abs(x_ds[i] - x_s[i])
            track_err += abs(target[i] - x_s[i])
            n += 1
    if n:
        acc[_POS_ERR] += pos_err / n
        acc[_TRACK_ERR] += track_err / n
    acc[_AA_ERR] += abs(x_ds[THUMB_AA] - x_s[THUMB_AA])
    acc[_N] += 1.0
    if free_space:
        return event
    dx, dy, dz = pos[0] - acc[_REF], pos[1] - acc[_REF + 1], pos[2] - acc[_REF + 2]
    slip = math.sqrt(dx**2 + dy**2 + dz**2)
    acc[_SLIP] = slip
    if slip > acc[_MAX_SLIP]:
        acc[_MAX_SLIP] = slip
    if acc[_TRUE_ONSET] != acc[_TRUE_ONSET]:  # NaN: no true slip yet
        sliding = False
        for k in range(3):
            o = TIPS + k * TIP_STRIDE
            speed = math.sqrt(sd[o + 5] ** 2 + sd[o + 6] ** 2) if sd[o] > 0.0 else 0.0
            sliding = sliding or (sensed[k] and speed > TRUE_SLIP_SPEED_MPS)
        if not sliding:
            acc[_SLIDING_SINCE] = math.nan
        elif acc[_SLIDING_SINCE] != acc[_SLIDING_SINCE]:
            acc[_SLIDING_SINCE] = t
        if t - acc[_SLIDING_SINCE] >= TRUE_SLIP_HOLD_S:  # False while NaN
            acc[_TRUE_ONSET] = acc[_SLIDING_SINCE]
    detected = False
    for k in range(3):
        detected = detected or (obs_b[O_SLIP + k] and sensed[k])
    if detected and acc[_PREV_SLIP] == 0.0:
        acc[_EVENTS] += 1.0
        if acc[_DETECTED] != acc[_DETECTED]:
            acc[_DETECTED] = t
    acc[_PREV_SLIP] = 1.0 if detected else 0.0
    if acc[_FAILED] == 1.0 or acc[_FAILED] == 2.0:  # dropped or crushed: nothing more
        return event
    if slip > DROP_DISTANCE_M or sd[FLOOR] > 0.0:
        acc[_FAILED], acc[_EVENT_X] = 2.0, slip
        return DROPPED_TABLE if sd[FLOOR] > 0.0 else DROPPED_AWAY
    # Thumb and index pads (tips 0 and 1): lost contact for longer than CONTACT_LOSS_S.
    for k in range(2):
        if sd[TIPS + k * TIP_STRIDE] > 0.0 or not sensed[k]:
            acc[_LOST + k] = 0.0
            continue
        acc[_LOST + k] += dt
        if acc[_LOST + k] >= CONTACT_LOSS_S and acc[_FAILED] == 0.0:
            acc[_FAILED], event = 3.0, LOST_THUMB + k
    return event


class MetricsRecorder:
    """Accumulates one trial's metrics tick by tick (update_metrics, one compiled call).

    Args:
        grasp_fingers: fingers that should touch the object (seed 000 eqs. 5-6 counters).
        crush_force_n: normal force that breaks the object (None: it does not break).
        dt: tick length, s.
        crush_deflection_m: a giving wall's crush deflection (sim.objects.Wall; None: the
            object has no such wall).
        free_space: the hand moves without the object (start "free"): the outcome is "free"
            and only the tracking errors count.
    """

    def __init__(
        self,
        grasp_fingers: tuple[str, ...],
        crush_force_n: float | None,
        dt: float,
        free_space: bool = False,
        crush_deflection_m: float | None = None,
    ):
        self.dt = dt
        self.free_space = free_space
        self.crush = crush_force_n
        self.crush_deflection = crush_deflection_m
        self.contacts = ContactCounters(grasp_fingers)
        crush = math.nan if crush_force_n is None else crush_force_n
        dent = math.nan if crush_deflection_m is None else crush_deflection_m
        palm = float(self.contacts.palm_allowed)
        self._cfg = np.array([dt, crush, float(free_space), palm, dent])
        self.acc = np.zeros(_ACC)
        self.acc[[_TRUE_ONSET, _DETECTED, _SLIDING_SINCE]] = math.nan
        self._m = TrialMetrics(outcome="free" if free_space else "held")

    @property
    def elapsed_s(self) -> float:
        return self.contacts.elapsed_s

    @property
    def slip_distance_m(self) -> float:
        """The object's distance from where the fingers took it, m."""
        return float(self.acc[_SLIP])

    @property
    def m(self) -> TrialMetrics:
        """The metrics so far (outcome, peak force, slip, detections); finish() completes
        the means and the contact cost."""
        a, m = self.acc.tolist(), self._m
        m.peak_force_n = a[_PEAK]
        m.peak_wall_deflection_m = a[_PEAK_WALL]
        m.slip_distance_m = a[_SLIP]
        m.max_slip_distance_m = a[_MAX_SLIP]
        m.true_slip_onset_s = None if math.isnan(a[_TRUE_ONSET]) else a[_TRUE_ONSET]
        m.slip_detected_s = None if math.isnan(a[_DETECTED]) else a[_DETECTED]
        m.slip_events = int(a[_EVENTS])
        return m

    def update(self, t: float, sd: np.ndarray, obs: Observation, cmd: Command, held: bool) -> None:
        """One tick. sd: the world's sensordata (World.sensordata, or Truth.sensordata()
        for a hand-made truth); held: the weld has been released and only the fingers
        hold the object."""
        c, f, b = self.contacts, obs.floats, obs.flags
        event = update_metrics(
            self.acc, c.state, c.expected, self._cfg, sd, f, b, cmd.drive_target, t, held
        )
        if event != NO_EVENT:
            self._score(event, t)

    def _score(self, event: int, t: float) -> None:
        x = float(self.acc[_EVENT_X])
        if event == CRUSHED and self.crush_deflection is not None and self.crush is None:
            reason = (
                f"wall pressed in {x * 1000:.1f} mm, past its {self.crush_deflection * 1000:.0f}"
                f" mm crush deflection, at t={t:.3f} s"
            )
            self._fail("crushed", reason, t)
        elif event == CRUSHED:
            reason = (
                f"normal force {x:.1f} N over the crush force {self.crush:.0f} N at t={t:.3f} s"
            )
            self._fail("crushed", reason, t)
        elif event in (DROPPED_TABLE, DROPPED_AWAY):
            where = "the table" if event == DROPPED_TABLE else f"{x * 1000:.0f} mm from the grip"
            self._fail("dropped", f"object fell to {where} at t={t:.3f} s", t)
        else:
            name = "thumb" if event == LOST_THUMB else "index"
            lost = t - CONTACT_LOSS_S
            self._fail("unstable", f"lost {name} contact at t={lost:.3f} s", lost)

    def _fail(self, outcome: str, reason: str, t: float) -> None:
        self._m.outcome = outcome
        self._m.failure_reason = reason
        self._m.failed_s = t

    def finish(self) -> TrialMetrics:
        a = self.acc.tolist()
        m = self.m
        n = max(a[_N], 1.0)
        m.mean_force_error_n = a[_F_ERR] / n
        m.mean_position_error_m = a[_POS_ERR] / n
        m.mean_thumb_aa_error_rad = a[_AA_ERR] / n
        m.mean_tracking_error_m = a[_TRACK_ERR] / n
        # Eq. 5: J_max = n_max * tc_max; eq. 6: J = sum of the counters; cost J_d = J_max - J
        # (eq. 2).
        m.contact_j_max = self.contacts.j_max
        m.contact_j = self.contacts.j
        m.contact_cost = self.contacts.cost
        for k in (
            "slip_distance_m",
            "max_slip_distance_m",
            "mean_force_error_n",
            "mean_position_error_m",
            "mean_thumb_aa_error_rad",
            "mean_tracking_error_m",
            "peak_force_n",
            "peak_wall_deflection_m",
            "contact_cost",
            "contact_j",
            "contact_j_max",
        ):
            v = getattr(m, k)
            if not math.isfinite(v):
                raise ValueError(f"metric {k} is not finite")
        return m
