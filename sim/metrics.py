"""Per-trial metrics from ground truth and the controller's signals (seed 000 eqs. 5-6, Table 7):
one compiled call a tick over the contact counters (sim.counters), the running sums
(sim.tally) and the failure scoring (sim.failure)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from grasplab.core.jit import kernel
from grasplab.core.signals import Command, Observation
from grasplab.sim.counters import ContactCounters, count_contacts
from grasplab.sim.failure import OUTCOMES, Failure, Outcome, describe, score_crush, score_hold
from grasplab.sim.hand import FINGER_NAMES
from grasplab.sim.tally import (
    DETECTED,
    EVENTS,
    FAILURE_X,
    FORCE_ERROR,
    HOLD_TICKS,
    MAX_SLIP,
    PEAK,
    PEAK_WALL,
    POSITION_ERROR,
    SLIP,
    THUMB_AA_ERROR,
    TRACKING_ERROR,
    TRUE_ONSET,
    accumulate_errors,
    count_detections,
    new_tally,
    take_reference,
    track_peaks,
    track_slip,
)
from grasplab.sim.tick import FOUND, PALM, TIP_STRIDE, TIPS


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


# The recorder's settings as the kernel reads them (MetricsRecorder's arguments), in order.
CFG_FIELDS = ("dt", "crush_force", "free_space", "palm_allowed", "crush_deflection")
CFG_DT, CFG_CRUSH_FORCE, CFG_FREE_SPACE, CFG_PALM_ALLOWED, CFG_CRUSH_DEFLECTION = range(
    len(CFG_FIELDS)
)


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
    outcome: int,
) -> int:
    """One tick of a trial's metrics from the truth in sensordata (sim.tick's layout).

    Args:
        acc: the accumulators (sim.tally.ACC_FIELDS), updated.
        counters, expected: the contact counters (sim.counters.count_contacts).
        cfg: CFG_FIELDS: dt, crush force (NaN: does not break), free space (0/1), palm
            allowed (0/1), a giving wall's crush deflection (NaN: no wall; its plates'
            presses are then sensordata's last entries, sim.tick.WALL).
        obs_f, obs_b: the observation's floats and flags (controllers.interface.OBS_FLOATS,
            OBS_FLAGS).
        target: the inner loop's target (Command.drive_target).
        held: only the fingers hold the object (the scene has let go).
        outcome: the trial's outcome so far (sim.failure.Outcome).
    Returns:
        the failure scored this tick (sim.failure.Failure); acc's failure_x its figure.
    """
    dt = cfg[CFG_DT]
    tips, fingers = sd[TIPS:FOUND:TIP_STRIDE], sd[FOUND : FOUND + len(FINGER_NAMES)]
    count_contacts(counters, expected, cfg[CFG_PALM_ALLOWED] > 0.0, tips, fingers, sd[PALM], dt)
    dent = cfg[CFG_CRUSH_DEFLECTION]
    peak = track_peaks(acc, sd, not math.isnan(dent))
    failure = score_crush(acc, peak, cfg[CFG_CRUSH_FORCE], dent, outcome)
    if failure != Failure.NONE:
        outcome = Outcome.CRUSHED
    if not held:
        return failure
    take_reference(acc, sd)
    accumulate_errors(acc, obs_f, obs_b, target)
    if cfg[CFG_FREE_SPACE] > 0.0:
        return failure
    slip = track_slip(acc, sd, obs_b, t)
    count_detections(acc, obs_b, t)
    if outcome == Outcome.CRUSHED or outcome == Outcome.DROPPED:  # nothing more to score
        return failure
    return score_hold(acc, sd, obs_b, slip, dt, outcome)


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
        cfg = dict(
            dt=dt,
            crush_force=crush,
            free_space=float(free_space),
            palm_allowed=palm,
            crush_deflection=dent,
        )
        self._cfg = np.array([cfg[k] for k in CFG_FIELDS])
        self.acc = new_tally()
        self.outcome = Outcome.HELD  # as scored (free space: never scored)
        self._m = TrialMetrics(outcome="free" if free_space else "held")

    @property
    def elapsed_s(self) -> float:
        return self.contacts.elapsed_s

    @property
    def slip_distance_m(self) -> float:
        """The object's distance from where the fingers took it, m."""
        return float(self.acc[SLIP])

    @property
    def m(self) -> TrialMetrics:
        """The metrics so far (outcome, peak force, slip, detections); finish() completes
        the means and the contact cost."""
        a, m = self.acc.tolist(), self._m
        m.peak_force_n = a[PEAK]
        m.peak_wall_deflection_m = a[PEAK_WALL]
        m.slip_distance_m = a[SLIP]
        m.max_slip_distance_m = a[MAX_SLIP]
        m.true_slip_onset_s = None if math.isnan(a[TRUE_ONSET]) else a[TRUE_ONSET]
        m.slip_detected_s = None if math.isnan(a[DETECTED]) else a[DETECTED]
        m.slip_events = int(a[EVENTS])
        return m

    def update(self, t: float, sd: np.ndarray, obs: Observation, cmd: Command, held: bool) -> None:
        """One tick. sd: the world's sensordata (World.sensordata, or Truth.sensordata()
        for a hand-made truth); held: the weld has been released and only the fingers
        hold the object."""
        c, f, b, o = self.contacts, obs.floats, obs.flags, int(self.outcome)
        failure = update_metrics(
            self.acc, c.state, c.expected, self._cfg, sd, f, b, cmd.drive_target, t, held, o
        )
        if failure != Failure.NONE:
            self._score(Failure(failure), t)

    def _score(self, failure: Failure, t: float) -> None:
        x = float(self.acc[FAILURE_X])
        reason, when = describe(failure, x, t, self.crush, self.crush_deflection)
        self.outcome = OUTCOMES[failure]
        self._m.outcome = self.outcome.name.lower()
        self._m.failure_reason = reason
        self._m.failed_s = when

    def finish(self) -> TrialMetrics:
        a = self.acc.tolist()
        m = self.m
        n = max(a[HOLD_TICKS], 1.0)
        m.mean_force_error_n = a[FORCE_ERROR] / n
        m.mean_position_error_m = a[POSITION_ERROR] / n
        m.mean_thumb_aa_error_rad = a[THUMB_AA_ERROR] / n
        m.mean_tracking_error_m = a[TRACKING_ERROR] / n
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
