"""The slip detector judged against the truth, never fed it (DESIGN, "Ground truth versus what
the hand senses"): its latency from the true onset of a probe push's slip, and its false alarms
in a quiet hold. Real trials: the MuJoCo scene, seed 000's law, Table 6's cup."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cache

import pytest

from grasplab.app.batch.protocol import Trial
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.rig import RELEASE_S, Rig
from grasplab.sim.truth import pads_sliding, true_slips

# Ten real trials of 5 s, each tick's truth read in Python: 11-20 s on two cores.
pytestmark = pytest.mark.slow

# Seed 000 Table 6, the cup tri-digital with slip control and one 1 cm push at 4 cm/s; the
# grasp's own variation (offset, friction, the push's onset and landing) drawn by the seed.
PUSHED = TrialSpec(object="cup", grasp="tri", preset="seed000", slip=True, pushes=1)
QUIET = dataclasses.replace(PUSHED, pushes=0)
# Seed 1 is left out: its cup slides out of the grasp at 1.2 s, before any push (true slip
# from 1.2005 s, dropped), so its push has nothing to make slip.
SEEDS = (0, 2, 3, 4, 5)


@dataclass(frozen=True)
class Trace:
    """One trial tick by tick: the truth (a sensed pad sliding) beside what the detector said."""

    times_s: list[float]
    sliding: list[bool]  # sim.truth.pads_sliding
    detected: list[bool]  # the detector's slip signal on any sensed pad of the grasp
    release_s: float
    push_s: list[float]  # each push's actual onset (shifted with the release)
    bound_s: float  # latency_bound_s of the detector in the trial

    @property
    def slips_s(self) -> list[tuple[float, float]]:
        """Each true slip's first and last tick (sim.truth.true_slips)."""
        return true_slips(self.times_s, self.sliding)

    @property
    def detections_s(self) -> list[float]:
        """The detector's reports: the first tick of each run of slip signal."""
        ticks = zip(self.times_s, self.detected, [False, *self.detected[:-1]], strict=True)
        return [t for t, d, before in ticks if d and not before]


def latency_bound_s(rig: Rig) -> float:
    """The latest a detection can answer a slip's onset, from the detector's own parameters.

    Seed 000 gives no latency (only "the system is able to immediately detect slippage") and
    no filter numbers, so the bound comes from the sensing chain as declared: the FSR cap's
    first-order lag (sim.sensors.FsrParams.lag_s), then the detector's first-order high-pass
    and low-pass (controllers.slip.SlipParams). A first-order lag of time constant tau passes
    a steadily changing force tau late (the cap, the low-pass). The high-pass's tau is the
    time its band takes to reach 63 % of what a steady fall of the force gives it (and a
    step's band to decay as much): a fall the detector sees clearly, 1.6 times its threshold
    or more, crosses within that tau; a later report answers a fall too faint to see
    clearly, or something else than the onset. One tick more: the detector reads the sensors
    before the step whose truth is read after it.
    With the defaults: 20 + 31.8 + 2.7 + 0.5 = 55 ms.
    """
    p = rig.detector.params
    tau_hp, tau_lp = 1.0 / (2.0 * math.pi * p.highpass_hz), 1.0 / (2.0 * math.pi * p.lowpass_hz)
    return rig.world.fsr.lag_s + tau_hp + tau_lp + rig.world.dt


@cache
def trace(pushed: bool, seed: int) -> Trace:
    """The pushed or the quiet trial of this seed, run once for the module's tests."""
    trial = Trial.from_spec(dataclasses.replace(PUSHED if pushed else QUIET, seed=seed))
    rig, world = trial.rig, trial.world
    times, sliding, detected = [], [], []
    for _ in trial.ticks():
        sensed = rig.obs.sensed_active
        times.append(world.time_s)
        sliding.append(world.released and pads_sliding(world.truth(), sensed.tolist()))
        detected.append(bool((rig.obs.slip & sensed).any()))
    assert rig.release_s is not None
    shift = rig.release_s - RELEASE_S
    push_s = [p.onset_s + shift for p in trial.perturbations]
    return Trace(times, sliding, detected, rig.release_s, push_s, latency_bound_s(rig))


def push_verdict(seed: int) -> tuple[float, float | None, list[float], float]:
    """A pushed trial's true slip onset after the push, the detector's first report from it
    on, its reports between the push and the onset (too early), and its latency bound."""
    tr = trace(True, seed)
    (push,) = tr.push_s
    onset = next((t for t, _ in tr.slips_s if t >= push), None)
    assert onset is not None, f"seed {seed}: the push at {push:.4f} s made nothing slip"
    reports = [t for t in tr.detections_s if t >= push]
    early = [t for t in reports if t < onset]
    answer = next((t for t in reports if t >= onset), None)
    return onset, answer, early, tr.bound_s


def test_true_slips_are_the_runs_of_sliding_that_last_the_hold() -> None:
    """sim.tally's rule, every run: a run counts from its first tick once it lasts hold_s."""
    times = [0.0, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5]
    sliding = [False, True, True, True, False, True, False, True]
    assert true_slips(times, sliding, hold_s=1.0) == [(0.5, 1.5)]
    assert true_slips(times, sliding, hold_s=0.0) == [(0.5, 1.5), (2.5, 2.5), (3.5, 3.5)]
    assert true_slips([], [], hold_s=0.0) == []


def test_the_push_makes_the_cup_slip() -> None:
    """The premise of the latency test: each push really makes the cup slip on the pads (a
    run of pad sliding after the push's onset), and the detector's bound is the 55 ms worked
    out in latency_bound_s."""
    for seed in SEEDS:
        onset, _, _, bound = push_verdict(seed)
        (push,) = trace(True, seed).push_s
        # The probe starts 2 mm short of the cup (sim.perturb.ProbePush.gap_m): at 4 cm/s it
        # touches 50 ms after its onset, and the cup slides within the stroke's 300 ms.
        assert push + 0.05 <= onset <= push + 0.3, (seed, push, onset)
    assert bound == pytest.approx(0.055, abs=0.001)


@pytest.mark.xfail(
    raises=AssertionError,
    reason="finding: the FSR detector answers the cup's push slip late or not at all (seed 000 "
    "preset, cup tri, 1 push at 4 cm/s down, seeds 0 2 3 4 5: latencies 548, 275, 161.5, 73, "
    "142.5 ms against a 55 ms bound; in seed 0 the cup slid 2.069-2.339 s with no report, its "
    "first at 2.617 s): the pads slide at the probe's speed while the normal force they read "
    "barely falls",
)
def test_the_detector_answers_a_push_slip_after_its_onset_and_within_its_filters_time() -> None:
    """No report between the push and the true onset (a false alarm), and the first report
    after the onset within latency_bound_s of it."""
    problems = []
    for seed in SEEDS:
        onset, detected, early, bound = push_verdict(seed)
        if early:
            problems.append(f"seed {seed}: reported at {early} s, before the true onset {onset}")
        if detected is None:
            problems.append(f"seed {seed}: no report of the slip from {onset} s")
        elif detected - onset > bound:
            lat_ms = 1000 * (detected - onset)
            problems.append(
                f"seed {seed}: true onset {onset:.4f} s, report {detected:.4f} s, latency "
                f"{lat_ms:.1f} ms > {1000 * bound:.1f} ms"
            )
    assert not problems, "; ".join(problems)


def false_alarms(tr: Trace) -> list[float]:
    """The detector's reports that no true slip explains: none under way, or ended within the
    latency bound before (a report during a slip is late, not false; one before it, false)."""
    return [
        t
        for t in tr.detections_s
        if not any(start <= t <= end + tr.bound_s for start, end in tr.slips_s)
    ]


# Seed 2's false alarm: the grip shifts, the middle tip's true normal force falls from 0.32 to
# 0.29 N in 40 ms (its reading from 0.31 to 0.27 N, past the detector's 0.04 N threshold), and
# no pad slides faster than 1.1 mm/s. Further seeds fare worse: over seeds 0-9 but 1, three of
# nine quiet holds raise false alarms (seeds 2, 6, 9: 1, 8 and 13), where the lab's own law (no
# preset, the same detector) raises none in seeds 0-4.
GRIP_ALARM = "finding: a false alarm in a quiet hold, seed 2 at 3.2445 s, no pad over 2 mm/s"
QUIET_SEEDS = [
    pytest.param(s, marks=pytest.mark.xfail(raises=AssertionError, reason=GRIP_ALARM))
    if s == 2
    else s
    for s in SEEDS
]


@pytest.mark.parametrize("seed", QUIET_SEEDS)
def test_a_quiet_hold_raises_no_false_alarm(seed: int) -> None:
    """No push: the cup stays in the hand, and the detector reports nothing that no true slip
    explains over the whole trial (it arms 0.3 s after the release, past the pads' settling).
    The precarious grip may still creep: in seeds 4 and 5 the pads slide from 4.31 s and
    3.41 s, missed by the detector (seed 4) or reported 250 ms into the slip (seed 5), which
    is late, not false."""
    tr = trace(False, seed)
    assert tr.push_s == []
    assert false_alarms(tr) == []
