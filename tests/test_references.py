"""Where x_ds comes from, in trials and in the live lab, and learning jobs over HTTP."""

from __future__ import annotations

import subprocess
import sys
import time

import pytest

from grasplab.app.batch.trial import run_trial
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.rig import planned_x_ds
from grasplab.client import Lab, LabError
from grasplab.core.params import ParamError
from grasplab.sim.hand import HandParams
from grasplab.sim.plans import plan_grasp
from tests.conftest import wait_for


def test_a_trial_takes_its_references_from_a_cpg_or_another_object() -> None:
    base = dict(object="cylinder34", grasp="tri", pushes=0, duration_s=1.5, variability="none")
    # Position control alone (seed 000's PD), so that the sliders stop at their references
    # (a force loop would close them on to the object whatever the references).
    pd = dict(base, preset="seed000-pd")
    planner = run_trial(TrialSpec(**pd))  # type: ignore[arg-type]
    cup = run_trial(TrialSpec(references_from="cup", **pd))  # type: ignore[arg-type]
    assert planner.references == "planner" and cup.references == "cup's positions"
    # The cup's positions are the larger object's: placed where the cup sat, the 3.4 cm
    # cylinder is out of their reach, its fingers stop short of its touch position, and it
    # falls (Table 3).
    hand = HandParams()
    touch = planned_x_ds(plan_grasp("cylinder34", "tri", hand), hand)
    for d in (0, 1, 2):  # drives: index, middle, thumb F/E, thumb A/A, ring/little
        assert cup.drive_pos_m[d] < touch[d] < planner.drive_pos_m[d]
    assert (planner.metrics.outcome, cup.metrics.outcome) == ("held", "dropped")
    cpg = run_trial(TrialSpec(cpg="cup-tri", **base))  # type: ignore[arg-type]
    assert cpg.references == "cpg:cup-tri"
    with pytest.raises(ParamError, match="either cpg or references_from"):
        TrialSpec(cpg="cup-tri", references_from="cup").validate()
    with pytest.raises(ParamError, match="references_from: unknown 'melon'"):
        TrialSpec(references_from="melon").validate()


@pytest.mark.parametrize(
    ("args", "needle"),
    [
        (["--cpg", "nosuch"], "cpg: 'nosuch' is neither a preset (cup-tri"),
        (["--cpg", "cup-tri", "--references-from", "cup"], "not allowed with argument"),
        (["--references-from", "melon"], "--references-from: invalid choice: 'melon'"),
    ],
)
def test_bad_references_on_the_command_line(args: list[str], needle: str) -> None:
    p = subprocess.run(
        [sys.executable, "-m", "grasplab.app.cli", "trial", *args],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert p.returncode == 2 and needle in p.stderr, p.stderr
    assert len(p.stderr.strip().splitlines()) == 1


def test_live_references_switch_and_start_the_grasp_again(lab: Lab) -> None:
    ep = lab.state()["episode"]
    r = lab.set_references("cpg", preset="cup-tri")
    assert r["source"] == "cpg" and r["label"] == "cpg cup-tri"
    s = lab.state()
    assert s["episode"] == ep + 1 and s["settings"]["references"] == "cpg cup-tri"
    assert lab.set_references("object", object="egg")["label"] == "egg's positions"
    with pytest.raises(LabError, match="preset: required") as e:
        lab.set_references("cpg")
    assert e.value.status == 422
    allowed = "allowed: planner, cpg, object, job"
    with pytest.raises(LabError, match=f"source: unknown 'oracle'; {allowed}"):
        lab.set_references("oracle")
    with pytest.raises(LabError, match="preset: unknown 'nosuch'; allowed: cup-tri"):
        lab.set_references("cpg", preset="nosuch")
    with pytest.raises(LabError, match="learning job 999: not found") as e:
        lab.set_references("job", job=999)
    assert e.value.status == 404
    assert lab.set_references("planner")["label"] == "planner"
    t = lab.state()["time_s"]
    wait_for(lab, lambda s: s["time_s"] > t)  # the engine runs on


@pytest.mark.slow
def test_a_learning_job_runs_off_the_engine_and_its_cpg_goes_on_the_hand(lab: Lab) -> None:
    job = lab.start_learning(object="cylinder80", grasp="tri", periods=2, rollouts=2, seed=4)
    assert job["status"] in ("queued", "running")
    s0, w0 = lab.state(), time.monotonic()
    done = lab.wait_learning(job["id"], timeout=300.0)
    assert done["status"] == "done", done
    assert len(done["costs"]) == 2 and done["progress"] == 1.0
    assert set(done["params"]) >= {"f_hz", "r1", "c1", "phi12"}
    s1, w1 = lab.state(), time.monotonic()
    # The engine kept running meanwhile, near real time (not blocked by the job's worker).
    assert s1["episode"] == s0["episode"] and s1["time_s"] - s0["time_s"] > 0.5 * (w1 - w0)
    r = lab.set_references("job", job=job["id"])
    assert r["label"] == f"cpg job {job['id']}"
    with pytest.raises(LabError, match="periods: 0 is out of range"):
        lab.start_learning(object="cup", grasp="tri", periods=0)
    lab.set_references("planner")


def test_references_the_grasp_cannot_take_are_refused_and_a_scene_change_falls_back(
    lab: Lab,
) -> None:
    """x_ds from an object the grasp cannot hold (the book in a pinch) is refused, naming
    it, and changes nothing; references that the next scene cannot take give way to the
    planner's, with an event, and the scene change goes through (it was a 500 that left
    every later scene change failing)."""
    lab.set_scene("cup", "bi")
    with pytest.raises(
        LabError, match=r"object: the hand cannot reach both sides of the book"
    ) as e:
        lab.set_references("object", object="book")
    assert e.value.status == 409  # valid, but not in the grasp the lab holds now
    assert lab.references()["source"] == "planner"
    lab.set_scene("cup", "tri")
    lab.set_references("object", object="book")  # the book can be held in tri
    assert lab.references()["source"] == "object"
    assert lab.set_scene("cup", "bi")["grasp"] == "bi"
    assert lab.references()["source"] == "planner"
    assert "so x_ds from the planner" in lab.state()["events"][-1]["message"]
    assert lab.set_scene("cup", "tri")["grasp"] == "tri"
