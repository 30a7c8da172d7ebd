"""The live lab's slip events over HTTP: a push on the running server (a real `grasplab serve`,
tests/conftest.py) appears in GET /api/state's events as a "slip" event with its figures
(app.rig.events.SlipEvent), and a reset ends the event under way."""

from __future__ import annotations

import dataclasses

from grasplab.app.rig.events import ENDINGS, SlipEvent
from grasplab.client import Lab
from tests.conftest import wait_for

FIELDS = {f.name for f in dataclasses.fields(SlipEvent)}


def slip_events(state: dict) -> list[dict]:
    return [e for e in state["events"] if e["kind"] == "slip"]


def test_a_push_appears_in_the_state_events_with_its_figures(lab: Lab) -> None:
    """Pushed 1 s after the release, the cup's event is reported once it is still again
    (or dropped): kind push, its onset the push's, every figure of a SlipEvent, the times in
    order, and the message the dashboard's status shows."""
    episode = lab.reset()["episode"]
    s = wait_for(lab, lambda s: s["episode"] == episode and s["grasp"]["released"], timeout=30.0)
    t = s["time_s"]
    wait_for(lab, lambda s: s["time_s"] > t + 1.0)
    before = len(slip_events(lab.state()))
    rec = lab.perturb("push", distance_m=0.01)
    s = wait_for(lab, lambda s: len(slip_events(s)) > before, timeout=30.0)
    e = slip_events(s)[-1]
    ev = e["slip"]
    assert set(ev) == FIELDS
    assert ev["kind"] == "push" and ev["onset_s"] == rec["onset_s"]
    assert ev["ended_by"] in ENDINGS[:2], ev  # recovered or dropped
    assert ev["onset_s"] < ev["perturbation_end_s"] <= ev["end_s"] == e["time_s"]
    if ev["true_onset_s"] is not None:
        assert ev["onset_s"] < ev["true_onset_s"] < ev["end_s"]
    assert ev["peak_force_n"] > 0.0 and ev["max_drift_m"] >= 0.0
    assert e["message"].startswith(f"push at {ev['onset_s']:.3f} s")


def test_a_reset_ends_the_event_under_way(lab: Lab) -> None:
    """A push still under way when the user resets ends with the episode (ended_by "end")."""
    episode = lab.reset()["episode"]
    wait_for(lab, lambda s: s["episode"] == episode and s["grasp"]["released"], timeout=30.0)
    before = len(slip_events(lab.state()))
    lab.perturb("push", distance_m=0.01, delay_s=0.0)
    # The probe moving: the event is under way, and stays so to the push's end, 0.4 s on.
    wait_for(lab, lambda s: s["probe_travel_m"] > 0.0)
    lab.reset()
    s = wait_for(lab, lambda s: len(slip_events(s)) > before, timeout=10.0)
    ev = slip_events(s)[-1]["slip"]
    assert ev["ended_by"] == "end" and ev["recovered_s"] is None
    assert ev["end_s"] < ev["perturbation_end_s"]
