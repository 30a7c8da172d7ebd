"""Slip events (app.rig.events) from real trials: the MuJoCo scene, seed 000's law, Table 6's
cup under one probe push, each event's figures checked against the trial's own recorded series
and against the object's place in the palm worked out here from the bodies' poses; the live
lab's events the same as a headless trial's for the same grasp; a quiet hold gives none."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cache

import numpy as np
import pytest

from grasplab.app.batch.protocol import Trial, build_rig, trial_duration_s
from grasplab.app.batch.trial import run_trial
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.experiments.values import VALUES
from grasplab.app.live.commands import Perturb, Reset
from grasplab.app.live.lab import LiveLab
from grasplab.app.rig import COL, RELEASE_S, SENSED
from grasplab.app.rig.events import STILL_HOLD_S, STILL_SPEED_MPS, SlipEvent
from grasplab.sim.truth import pads_sliding, true_slips

# Real trials of 5 s, each tick's truth read in Python: 20-40 s on two cores.
pytestmark = pytest.mark.slow

# As tests/test_slip_latency.py: seed 000 Table 6, the cup tri-digital with slip control and one
# 1 cm push at 4 cm/s. Seed 3: the cup slides, the detector answers, e_s rises, the grasp holds.
PUSHED = TrialSpec(object="cup", grasp="tri", preset="seed000", slip=True, pushes=1, seed=3)


@dataclass(frozen=True)
class Trace:
    """One trial tick by tick, read here: each tick's times (its step's start and end), the
    object's place in the palm frame from the bodies' poses (not the framepos sensor the
    recorder reads), the forces, the detector's signal, e_s and the truth's sliding."""

    t0: np.ndarray
    t: np.ndarray
    object_palm_m: np.ndarray  # (ticks, 3)
    true_normal_n: np.ndarray  # (ticks, 3)
    sensed_n: np.ndarray  # (ticks, 3)
    signal: np.ndarray  # any sensed pad of the grasp reporting slip
    e_s_m: np.ndarray
    sliding: np.ndarray  # sim.truth.pads_sliding
    push_onset_s: float
    events: tuple[SlipEvent, ...]

    def window(self, e: SlipEvent) -> np.ndarray:
        """The event's ticks: from the first whose step the push acts on to its end."""
        return (self.t0 >= e.onset_s) & (self.t <= e.end_s)


@cache
def trace(pushes: int = 1, seed: int = PUSHED.seed) -> Trace:
    """PUSHED with these pushes and seed, run once for the module's tests."""
    trial = Trial.from_spec(dataclasses.replace(PUSHED, pushes=pushes, seed=seed))
    rig, world = trial.rig, trial.world
    m, d = world.model, world.data
    palm, obj = m.body("palm").id, world.object_body_id
    rows: dict[str, list[object]] = {k: [] for k in ("t0", "t", "pos", "fn", "f", "sig", "e", "sl")}
    normals = np.zeros(3)
    t_before = world.time_s
    for _ in trial.ticks():
        sensed = rig.obs.sensed_active
        rotation = d.xmat[palm].reshape(3, 3)
        rows["t0"].append(t_before)
        rows["t"].append(t_before := world.time_s)
        rows["pos"].append(rotation.T @ (d.xpos[obj] - d.xpos[palm]))
        world.true_normals(normals)
        rows["fn"].append(normals.copy())
        rows["f"].append(rig.obs.force_n * sensed)
        rows["sig"].append(bool((rig.obs.slip & sensed).any()))
        rows["e"].append(rig.slip.e_s)
        rows["sl"].append(world.released and pads_sliding(world.truth(), sensed.tolist()))
    assert rig.release_s is not None
    onset = [p.onset_s + rig.release_s - RELEASE_S for p in trial.perturbations]
    a = {k: np.array(v) for k, v in rows.items()}
    return Trace(
        a["t0"],
        a["t"],
        a["pos"],
        a["fn"],
        a["f"],
        a["sig"],
        a["e"],
        a["sl"],
        onset[0] if onset else math.nan,
        tuple(rig.slip_events.finish()),
    )


def test_a_push_gives_one_event_that_the_recorded_trial_bears_out() -> None:
    """One push, one event; its true onset is the first true slip begun after the push
    (sim.truth.true_slips over the truth read here), its report the detector's first from
    the push on, its e_s and peak forces the most of the series within the event, its
    recovery a still object from the push's end on, its drift the object's displacement in
    the palm from before the push to the recovery."""
    tr = trace()
    (e,) = tr.events
    assert e.kind == "push" and e.onset_s == tr.push_onset_s
    win = tr.window(e)
    ticks = np.flatnonzero(win)
    first, last = ticks[0], ticks[-1]
    assert tr.t0[first] >= e.onset_s > tr.t0[first - 1]

    slips = true_slips(tr.t.tolist(), tr.sliding.tolist())
    onset = next(start for start, _ in slips if start >= tr.t[first])
    assert e.true_onset_s == onset and e.onset_s < onset < e.perturbation_end_s

    rises = np.flatnonzero(tr.signal[1:] & ~tr.signal[:-1]) + 1
    reports = [i for i in rises if first <= i <= last]
    assert reports and e.reports == len(reports)
    assert e.detected_s == tr.t[reports[0]] and e.e_s_detected_m == tr.e_s_m[reports[0]]
    assert e.latency_s == pytest.approx(tr.t[reports[0]] - onset, abs=1e-12) and not e.early
    answer = next(tr.t[i] for i in reports if tr.t[i] >= onset)
    assert e.answered_s == answer
    assert e.e_s_peak_m == tr.e_s_m[win].max() > tr.e_s_m[first - 1]
    assert e.e_s_rise_s is not None and e.e_s_rise_s > 0.0

    assert e.ended_by == "recovered" and e.recovered_s is not None
    assert e.perturbation_end_s <= e.recovered_s and onset < e.recovered_s
    assert e.time_to_recover_s == pytest.approx(e.recovered_s - e.onset_s, abs=1e-12)
    # still for the hold (its last tick: the hold's 20 ticks, one more where the times' sum
    # rounds under 10 ms, as true_slips' does)
    assert STILL_HOLD_S <= e.end_s - e.recovered_s <= STILL_HOLD_S + 0.0006
    speed = np.linalg.norm(np.diff(tr.object_palm_m, axis=0), axis=1) / np.diff(tr.t)
    speed = np.concatenate([[0.0], speed])  # speed[i]: over tick i's step
    still = (tr.t >= e.recovered_s) & win
    assert speed[still].max() < STILL_SPEED_MPS
    before = np.flatnonzero((tr.t < e.recovered_s) & (tr.t0 >= e.perturbation_end_s))
    assert before.size == 0 or speed[before[-1]] >= STILL_SPEED_MPS  # not still a tick sooner
    assert e.peak_speed_mps == pytest.approx(speed[win].max(), rel=1e-6)

    at = int(np.flatnonzero(tr.t == e.recovered_s)[0])
    drift = np.linalg.norm(tr.object_palm_m[at] - tr.object_palm_m[first - 1])
    assert e.drift_m == pytest.approx(drift, abs=1e-9) and e.drift_m > 0.001
    assert e.max_drift_m >= e.drift_m

    assert e.peak_force_n == tr.true_normal_n[win].max()
    assert e.peak_sensed_force_n == tr.sensed_n[win].max()


def test_the_trial_result_lists_the_same_event_and_the_values_read_it() -> None:
    """`grasplab trial --json`'s result carries the event (perturbation_events) as the
    tick-by-tick run gave it, the old fields unchanged, its recorded series bear out the peak
    force (true normal force columns) and e_s; an experiment's values read its figures."""
    (e,) = trace().events
    r = run_trial(PUSHED, record=True)
    d = r.to_dict()
    assert d["perturbation_events"] == [e.to_dict()]
    assert isinstance(d["slip_events"], int) and "true_slip_onset_s" in d  # kept as they were
    assert r.series is not None
    t = r.series["time_s"]
    win = (t > e.onset_s) & (t <= e.end_s)
    normals = np.column_stack([r.series[f"true_normal_{f}_n"] for f in SENSED])
    assert e.peak_force_n == normals[win].max()
    assert e.e_s_peak_m == r.series["slip_integral_m"][win].max()
    assert COL["slip_integral_m"] >= 0
    assert VALUES["push_latency_s"].of_result(d) == e.latency_s  # type: ignore[misc]
    assert VALUES["push_recover_s"].of_result(d) == e.time_to_recover_s  # type: ignore[misc]
    assert VALUES["push_drift_m"].of_result(d) == e.drift_m  # type: ignore[misc]
    assert VALUES["push_detected"].of_result(d) == 1.0  # type: ignore[misc]
    assert math.isnan(VALUES["shake_latency_s"].of_result(d))  # type: ignore[misc]


def test_a_quiet_hold_gives_no_event() -> None:
    """No perturbation, no event, though the precarious grip creeps (seed 5: the pads slide
    from 3.41 s, tests/test_slip_latency.py): a slip event answers a perturbation."""
    quiet = dataclasses.replace(PUSHED, pushes=0, seed=5)
    tr = trace(0, 5)
    assert true_slips(tr.t.tolist(), tr.sliding.tolist())  # the creep is there
    assert tr.events == ()
    d = run_trial(quiet).to_dict()
    assert d["perturbation_events"] == []
    assert math.isnan(VALUES["push_latency_s"].of_result(d))  # type: ignore[misc]


def test_the_live_lab_reports_the_events_a_headless_trial_gives() -> None:
    """The same function live and headless: a live lab ticking the trial's grasp (its rig,
    with no variation so that a Perturb command can ask for the same push) and pushed by
    command reports in its events exactly the trial's slip events."""
    spec = dataclasses.replace(PUSHED, variability="none", seed=0)
    headless = run_trial(spec).perturbation_events
    assert [e.kind for e in headless] == ["push"]

    rig, _, (push,) = build_rig(spec)
    lab = LiveLab(world=rig.world)
    lab.rig = rig  # the live lab's own grasp differs (a 3x grip): give it the trial's
    rig.reset()
    end_s = trial_duration_s(spec, [push])
    while rig.release_s is None:
        lab.tick()
    onset = push.onset_s + rig.release_s - RELEASE_S
    t = rig.world.time_s
    assert t + (onset - t) == onset  # the command's onset is the trial's to the bit
    body = dataclasses.asdict(push)
    spec_push = {k: body[k] for k in ("distance_m", "speed_mps", "direction")}
    lab.apply(Perturb(type="push", spec={"delay_s": onset - t, **spec_push}))
    while rig.world.time_s < end_s + rig.release_s - RELEASE_S:
        lab.tick()
    lab.apply(Reset())  # the episode ends: an event still under way ends with it
    live = [ev for ev in lab.events if ev.kind == "slip"]
    assert [ev.slip for ev in live] == [e.to_dict() for e in headless]
    assert [ev.time_s for ev in live] == [e.end_s for e in headless]
    assert live[0].message.startswith("push at ")
