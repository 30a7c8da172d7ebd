"""Slip events: each perturbation's slip and the grasp's answer to it, recorded tick by tick
(SlipEvents), the same for a headless trial and the live lab (the rig feeds it each tick)."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from grasplab.core.jit import kernel
from grasplab.core.signals import N_SENSED, O_FORCE, O_SENSED_ACTIVE, O_SLIP, Observation, offsets
from grasplab.sim.perturb import Impulse, Perturbation, ProbePush, WristShake
from grasplab.sim.tally import TRUE_SLIP_HOLD_S, TRUE_SLIP_SPEED_MPS
from grasplab.sim.tick import OBJ_POS, TIP_STRIDE, TIPS

# The object is still again when its speed relative to the palm stays under STILL_SPEED_MPS
# for STILL_HOLD_S: the tally's own bounds of a true slip (sim.tally), so that "still" is the
# negation of "slipping" by the same standard. A pad sliding slower than 2 mm/s is creep the
# tally does not call slip, and a pause shorter than 10 ms is not a stop, as a slide shorter
# than that is not a slip (the caps' give). The pads ride on the palm, so the object's speed
# relative to the palm is its slip on the pads once the fingers stop moving.
STILL_SPEED_MPS = TRUE_SLIP_SPEED_MPS
STILL_HOLD_S = TRUE_SLIP_HOLD_S

KINDS: dict[type, str] = {ProbePush: "push", WristShake: "shake", Impulse: "impulse"}
# How an event ended: the object still again, dropped (sim.failure: it does not come back, and
# at rest on the table it would read as still), the next perturbation's onset, or the end of
# the trial (a live episode's end: a reset, a new scene).
ENDINGS = ("recovered", "dropped", "next", "end")

# The recorder's state, one float array the kernel indexes by name. A time not yet known: NaN.
STATE_FIELDS = (
    ("open", 1),  # 1 while an event is under way
    ("prev_report", 1),  # 1 while the detector reported slip at the last tick
    ("sliding_since", 1),  # when the pads began to slide (sim.truth.pads_sliding), NaN: not
    ("first_s", 1),  # the event's first tick (the first the perturbation acts on)
    ("over_s", 1),  # the perturbation's end
    ("ref", 3),  # the object's place in the palm frame before the perturbation acted
    ("pos", 3),  # ... at the last tick
    ("true_onset", 1),
    ("detected", 1),  # the detector's first report in the event
    ("report_in_run", 1),  # its first report since the current slide began
    ("answered", 1),  # its first report at or after the true onset
    ("reports", 1),
    ("e_s_detected", 1),  # e_s at the first report
    ("e_s_peak", 1),
    ("e_s_peak_s", 1),  # when e_s last rose
    ("still_since", 1),  # when the object became still after the perturbation's end
    ("still_pos", 3),  # ... where it was then
    ("recovered", 1),
    ("max_drift", 1),
    ("peak_speed", 1),
    ("peak_force", 1),  # the strongest true pad normal force
    ("peak_sensed", 1),  # the strongest sensed fingertip force
    ("last_s", 1),  # the last tick's time
    ("last_e_s", 1),  # ... and e_s then
)
(
    OPEN,
    PREV_REPORT,
    SLIDING_SINCE,
    FIRST_S,
    OVER_S,
    REF,
    POS,
    TRUE_ONSET,
    DETECTED,
    REPORT_IN_RUN,
    ANSWERED,
    REPORTS,
    E_S_DETECTED,
    E_S_PEAK,
    E_S_PEAK_S,
    STILL_SINCE,
    STILL_POS,
    RECOVERED,
    MAX_DRIFT,
    PEAK_SPEED,
    PEAK_FORCE,
    PEAK_SENSED,
    LAST_S,
    LAST_E_S,
) = offsets(STATE_FIELDS)
STATE_SIZE = sum(n for _, n in STATE_FIELDS)
_EVENT_TIMES = (TRUE_ONSET, DETECTED, REPORT_IN_RUN, ANSWERED, E_S_PEAK_S, STILL_SINCE, RECOVERED)


@kernel
def open_event(st: np.ndarray, t: float, over_s: float) -> None:
    """Start an event at the tick whose step (from t) the perturbation first acts on; the
    object's place and e_s before it are where the last tick left them."""
    st[OPEN], st[FIRST_S], st[OVER_S] = 1.0, t, over_s
    st[REF : REF + 3] = st[POS : POS + 3]
    for i in _EVENT_TIMES:
        st[i] = math.nan
    st[REPORTS], st[E_S_PEAK] = 0.0, st[LAST_E_S]
    st[MAX_DRIFT] = st[PEAK_SPEED] = st[PEAK_FORCE] = st[PEAK_SENSED] = 0.0


@kernel
def track_event(
    st: np.ndarray,
    sd: np.ndarray,
    obs_f: np.ndarray,
    obs_b: np.ndarray,
    t0: float,
    t: float,
    e_s: float,
    released: bool,
) -> bool:
    """One tick, the step from t0 to t, read after it: the detector's reports and the pads'
    sliding always (a report or a slide begun before a perturbation is not its answer or its
    slip); within an event, its figures. Returns True when the object is still again (the
    event then ends at t)."""
    sensed = obs_b[O_SENSED_ACTIVE:]
    report, sliding = False, False
    for k in range(N_SENSED):
        report = report or (obs_b[O_SLIP + k] and sensed[k])
        o = TIPS + k * TIP_STRIDE
        speed = math.sqrt(sd[o + 5] ** 2 + sd[o + 6] ** 2) if sd[o] > 0.0 else 0.0
        sliding = sliding or (released and sensed[k] and speed > TRUE_SLIP_SPEED_MPS)
    new_report = report and st[PREV_REPORT] == 0.0
    st[PREV_REPORT] = 1.0 if report else 0.0
    if not sliding:
        st[SLIDING_SINCE] = st[REPORT_IN_RUN] = math.nan
    elif math.isnan(st[SLIDING_SINCE]):
        st[SLIDING_SINCE] = t
    pos = sd[OBJ_POS.start : OBJ_POS.stop]
    if st[LAST_S] == 0.0:  # the episode's first tick: the place before it is this one's
        st[POS : POS + 3] = pos
        if st[OPEN] != 0.0:
            st[REF : REF + 3] = pos
    dx, dy, dz = pos[0] - st[POS], pos[1] - st[POS + 1], pos[2] - st[POS + 2]
    st[POS : POS + 3] = pos
    st[LAST_S], st[LAST_E_S] = t, e_s
    if st[OPEN] == 0.0:
        return False
    # The true slip (sim.truth.true_slips): the first slide begun in the event that lasts.
    if new_report:
        st[REPORTS] += 1.0
        if math.isnan(st[DETECTED]):
            st[DETECTED], st[E_S_DETECTED] = t, e_s
        if not math.isnan(st[TRUE_ONSET]) and math.isnan(st[ANSWERED]):
            st[ANSWERED] = t
        if sliding and math.isnan(st[REPORT_IN_RUN]):
            st[REPORT_IN_RUN] = t
    since = st[SLIDING_SINCE]
    if math.isnan(st[TRUE_ONSET]) and since >= st[FIRST_S] and t - since >= TRUE_SLIP_HOLD_S:
        st[TRUE_ONSET] = since
        st[ANSWERED] = st[REPORT_IN_RUN]  # a report within the slide's first hold_s
    if e_s > st[E_S_PEAK]:
        st[E_S_PEAK], st[E_S_PEAK_S] = e_s, t
    rx, ry, rz = pos[0] - st[REF], pos[1] - st[REF + 1], pos[2] - st[REF + 2]
    st[MAX_DRIFT] = max(st[MAX_DRIFT], math.sqrt(rx**2 + ry**2 + rz**2))
    speed = math.sqrt(dx**2 + dy**2 + dz**2) / (t - t0)
    st[PEAK_SPEED] = max(st[PEAK_SPEED], speed)
    for k in range(N_SENSED):
        st[PEAK_FORCE] = max(st[PEAK_FORCE], sd[TIPS + k * TIP_STRIDE + 1])
        if sensed[k]:
            st[PEAK_SENSED] = max(st[PEAK_SENSED], obs_f[O_FORCE + k])
    # Still again: from the perturbation's end on, under STILL_SPEED_MPS for STILL_HOLD_S.
    if speed >= STILL_SPEED_MPS or t0 < st[OVER_S]:
        st[STILL_SINCE] = math.nan
        return False
    if math.isnan(st[STILL_SINCE]):
        st[STILL_SINCE] = t
        st[STILL_POS : STILL_POS + 3] = pos
    if t - st[STILL_SINCE] >= STILL_HOLD_S:
        st[RECOVERED] = st[STILL_SINCE]
        return True
    return False


def _time(x: float) -> float | None:
    return None if math.isnan(x) else x


def _diff(a: float | None, b: float | None) -> float | None:
    return None if a is None or b is None else a - b


@dataclass(frozen=True)
class SlipEvent:
    """One perturbation and the grasp's answer to it, from ground truth beside what the hand
    sensed (DESIGN: a detector is judged against the truth, never fed it). Times in s from
    the trial's start, forces in N, distances in m (the object's, in the palm's frame).

    Attributes:
        kind: the perturbation (push, shake, impulse; kinds that start together joined by +).
        onset_s, perturbation_end_s: when the perturbation starts and stops acting.
        true_onset_s: the first true slip begun at or after the onset (sim.truth.true_slips:
            a sensed pad sliding faster than 2 mm/s for 10 ms); None: nothing slid.
        detected_s: the detector's first report at or after the onset (a report is the first
            tick of a run of slip signal on a sensed pad).
        latency_s: detected_s - true_onset_s; below zero when early.
        early: the first report came before the true onset, or with no true slip at all.
        answered_s: the first report at or after the true onset; answer_latency_s from it.
        reports: the detector's reports within the event.
        e_s_detected_m, e_s_peak_m: e_s (seed 000 eq. 10) at the first report and its most
            within the event (e_s never falls in a grasp: its value at the event's end).
        e_s_rise_s: from the first report to the last tick e_s rose (None: it did not).
        recovered_s: the object still again (STILL_SPEED_MPS for STILL_HOLD_S, from the
            perturbation's end on), when it became so; time_to_recover_s from the onset.
        drift_m: the object's displacement from before the perturbation to its recovery
            (or to the event's end, if it did not recover); max_drift_m its most within.
        peak_speed_mps: the object's fastest, relative to the palm.
        peak_force_n: the strongest true pad normal force (any pad, as the trial's metric);
            peak_sensed_force_n the strongest reading of a sensed fingertip of the grasp.
        end_s, ended_by: the event's last tick, and why it ended (ENDINGS).
    """

    kind: str
    onset_s: float
    perturbation_end_s: float
    true_onset_s: float | None
    detected_s: float | None
    latency_s: float | None
    early: bool
    answered_s: float | None
    answer_latency_s: float | None
    reports: int
    e_s_detected_m: float | None
    e_s_peak_m: float
    e_s_rise_s: float | None
    recovered_s: float | None
    time_to_recover_s: float | None
    drift_m: float
    max_drift_m: float
    peak_speed_mps: float
    peak_force_n: float
    peak_sensed_force_n: float
    end_s: float
    ended_by: str

    def to_dict(self) -> dict[str, Any]:
        return dataclasses.asdict(self)

    def message(self) -> str:
        """One line for the live lab's events."""
        ms = lambda x: "none" if x is None else f"{1e3 * x:.1f} ms"  # noqa: E731
        at = lambda x: "none" if x is None else f"{x:.4f} s"  # noqa: E731
        early = " (early)" if self.early and self.detected_s is not None else ""
        return (
            f"{self.kind} at {self.onset_s:.3f} s: true slip {at(self.true_onset_s)}, "
            f"detected {at(self.detected_s)}{early}, latency {ms(self.latency_s)}, "
            f"e_s peak {1e3 * self.e_s_peak_m:.2f} mm, recovered in "
            f"{ms(self.time_to_recover_s)}, drift {1e3 * self.drift_m:.2f} mm, peak force "
            f"{self.peak_force_n:.2f} N ({self.ended_by})"
        )


class SlipEvents:
    """The slip events of a rig's trial or live episode, fed each tick (Rig.tick) with the
    truth, the detector's signal, e_s, the forces and the perturbations as they are scheduled
    (Rig.perturb). An event opens at the first tick a perturbation acts on and ends when the
    object is still again, when it is dropped, at the next perturbation's onset, or at the
    end (ENDINGS).
    Between events a tick costs one compiled call that follows the reports and the slides.
    """

    def __init__(self) -> None:
        self.events: list[SlipEvent] = []  # completed, in order; never cleared
        self._taken = 0
        self._st = np.zeros(STATE_SIZE)
        self._pending: list[Perturbation] = []
        self._open: list[Perturbation] = []
        self._st[SLIDING_SINCE] = math.nan

    def schedule(self, p: Perturbation) -> None:
        """A perturbation the world will apply from p.onset_s."""
        self._pending.append(p)
        self._pending.sort(key=lambda q: q.onset_s)

    def update(
        self,
        t0: float,
        t: float,
        sd: np.ndarray,
        obs: Observation,
        e_s: float,
        released: bool,
        dropped: bool,
    ) -> None:
        """One tick, the step from t0 to t, read after it (sd: the world's sensordata;
        dropped: the trial's outcome is a drop)."""
        if self._pending and t0 >= self._pending[0].onset_s:
            self._start(t0)
        if track_event(self._st, sd, obs.floats, obs.flags, t0, t, e_s, released):
            self._close("recovered")
        elif dropped and self._open:
            self._close("dropped")

    def _start(self, t0: float) -> None:
        if self._open:
            self._close("next")
        due = [p for p in self._pending if p.onset_s <= t0]
        self._pending = self._pending[len(due) :]
        self._open = due
        open_event(self._st, t0, max(p.end_s for p in due))

    def _close(self, ended_by: str) -> None:
        st, ps = self._st.tolist(), self._open
        self._st[OPEN] = 0.0
        self._open = []
        true_onset, detected = _time(st[TRUE_ONSET]), _time(st[DETECTED])
        answered, recovered = _time(st[ANSWERED]), _time(st[RECOVERED])
        end_pos = st[STILL_POS : STILL_POS + 3] if recovered is not None else st[POS : POS + 3]
        drift = math.dist(end_pos, st[REF : REF + 3])
        rose = _time(st[E_S_PEAK_S])
        onset = min(p.onset_s for p in ps)
        self.events.append(
            SlipEvent(
                kind="+".join(KINDS[type(p)] for p in ps),
                onset_s=onset,
                perturbation_end_s=st[OVER_S],
                true_onset_s=true_onset,
                detected_s=detected,
                latency_s=_diff(detected, true_onset),
                early=detected is not None and (true_onset is None or detected < true_onset),
                answered_s=answered,
                answer_latency_s=_diff(answered, true_onset),
                reports=int(st[REPORTS]),
                e_s_detected_m=None if detected is None else st[E_S_DETECTED],
                e_s_peak_m=st[E_S_PEAK],
                e_s_rise_s=None if rose is None or detected is None else rose - detected,
                recovered_s=recovered,
                time_to_recover_s=_diff(recovered, onset),
                drift_m=drift,
                max_drift_m=st[MAX_DRIFT],
                peak_speed_mps=st[PEAK_SPEED],
                peak_force_n=st[PEAK_FORCE],
                peak_sensed_force_n=st[PEAK_SENSED],
                end_s=st[LAST_S],
                ended_by=ended_by,
            )
        )

    def finish(self) -> list[SlipEvent]:
        """End the event under way (the trial's end) and return every event."""
        if self._open:
            self._close("end")
        self._pending = []
        return self.events

    def restart(self) -> None:
        """The world was reset: the event under way ends, the schedule is dropped, and the
        next episode starts with nothing sliding or reported."""
        self.finish()
        self._st[:] = 0.0
        self._st[SLIDING_SINCE] = math.nan

    def take(self, end: bool = False) -> list[SlipEvent]:
        """The events completed since the last take (the live lab reports each once); end:
        the episode ends (the rig is replaced), and the event under way with it."""
        if end:
            self.finish()
        if self._taken == len(self.events):
            return []
        new = self.events[self._taken :]
        self._taken = len(self.events)
        return new
