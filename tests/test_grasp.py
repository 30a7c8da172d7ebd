"""Grasps that hold, and seed 000's slip experiment in the sim."""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from grasplab.app.batch.protocol import build_rig
from grasplab.app.batch.trial import run_trial
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.experiments import runner
from grasplab.app.experiments.spec import load, parse
from grasplab.sim.sensors import FsrParams

# Seed 000's objects in the grasps it used them in (Figure 8; the cylinders tri-digital).
PAPER_GRASPS = [
    ("cup", "tri"),
    ("egg", "bi"),
    ("egg", "tri"),
    ("highlighter", "bi"),
    ("cylinder80", "tri"),
    ("cylinder34", "tri"),
    ("cylinder20", "tri"),
]
FIRM = 3.0  # grip three times the least that friction allows: a firm, not precarious, grasp


# Where each is put in the hand: the cylinders as seed 000 Table 3 put them (seed000-table3),
# on a support that drops away once the grasp has formed. Held by the scene's weld while the
# fingers close on it, the 2 cm cylinder, pinched at the fingertips' ends where the cup sat,
# jumps out at release in 2 of 6 seeds; on its support it settles among the closing fingers
# and is held in 6 of 6 (README, "Kinematics fitted to seed 000 Table 3").
PAPER_STARTS = {"cylinder80": "support", "cylinder34": "support", "cylinder20": "support"}


@pytest.mark.slow
@pytest.mark.parametrize(("obj", "grasp"), PAPER_GRASPS)
def test_each_paper_object_is_held_for_5_s_under_gravity(obj: str, grasp: str) -> None:
    # Placed 1 mm off the plan, with true FSRs: under Table 1's calibration scatter a grasp
    # walks (the test below) and the 2 cm cylinder can walk out of the fingertips (seed 1 of
    # the default variability: held with the scatter at 0 or 0.13 of Table 1's, dropped at 1).
    spec = TrialSpec(
        object=obj,
        grasp=grasp,
        slip=False,  # the parallel force/position law alone
        pushes=0,
        safety_factor=FIRM,
        duration_s=6.0,
        variability="none",
        offset_m=(0.001, -0.001, 0.001),
        start=PAPER_STARTS.get(obj, "weld"),
    )
    r = run_trial(spec, record=True)
    assert r.metrics.outcome == "held", r.metrics.failure_reason


def _creep_m(spec: TrialSpec, middle_offset_v: float) -> float:
    """How far the object moves over a held trial's last 3 s, its middle FSR off by this
    offset (the others true, no noise), m."""
    rig, _, pert = build_rig(spec)
    rig.world.set_fsr(FsrParams(noise_v=0.0, offset_v=(0.0, 0.0, middle_offset_v)))
    rig.after_release(pert)
    world = rig.world
    while not world.released:
        rig.tick()
    end = world.time_s + spec.duration_s  # type: ignore[operator]
    samples = []
    while world.time_s < end:
        rig.tick()
        if world.tick_count % 200 == 0:
            samples.append((world.time_s, np.array(world.truth().object_pos_palm_m)))
    t = np.array([s[0] for s in samples])
    settled = samples[int(np.searchsorted(t, end - 3.0))][1]
    return float(np.linalg.norm(samples[-1][1] - settled))


@pytest.mark.slow
def test_a_biased_fsr_walks_a_held_grasp_and_true_ones_let_it_settle() -> None:
    """Three integrating force loops on one object: when the sensed forces cannot all be met
    at once (one FSR off by the calibration scatter of Table 1), the integrators walk the
    grasp across the hand at constant force; with true sensors it settles."""
    spec = TrialSpec(
        object="egg",
        grasp="tri",
        slip=False,
        pushes=0,
        safety_factor=FIRM,
        duration_s=5.0,
        variability="none",
    )
    assert _creep_m(spec, 0.0) < 0.001
    assert _creep_m(spec, -0.09) > 0.002  # reads 0.15 N high: the others chase it


# The six objects of the hold matrix (seed 000 and seed 001's own), each in its grasp.
REST_OBJECTS = [
    ("cup", "tri"),
    ("egg", "tri"),
    ("highlighter", "bi"),
    ("tennis-ball", "tri"),
    ("bottle", "tri"),
    ("cylinder80", "power"),
]


def _rest(args: tuple[str, str, str, int]) -> tuple[str, str, int, str, str]:
    law, obj, grasp, seed = args
    spec = TrialSpec(object=obj, grasp=grasp, controller=law, pushes=0, duration_s=10.0, seed=seed)
    m = run_trial(spec).metrics
    return law, obj, seed, m.outcome, m.failure_reason


# Seed 000's PD on seed 000's objects (the bottle and the tennis ball are seed 001's): with no
# force feedback its hold of the slippery 200 g bottle at 1.6x its least grip rests on where
# its a-priori squeeze lands, and it drops it in 2 of 8 seeds with the hand before the
# kinematics were fitted, 4 of 8 after (Fisher p = 0.6): not a claim of either paper.
PD_OBJECTS = [(o, g) for o, g in REST_OBJECTS if o not in ("tennis-ball", "bottle")]


@pytest.mark.slow
def test_the_baselines_hold_every_object_at_rest_at_the_precarious_grip() -> None:
    """Seed 000's PD and seed 001's threshold baseline held their objects until perturbed:
    10 s at rest, default variability, the trials' default (1.6x) references."""
    pairs = [("pd", og) for og in PD_OBJECTS] + [("threshold", og) for og in REST_OBJECTS]
    jobs = [(law, o, g, s) for law, (o, g) in pairs for s in (1, 2, 3)]
    with ProcessPoolExecutor(2) as pool:
        results = list(pool.map(_rest, jobs))
    failed = [r for r in results if r[3] != "held"]
    assert not failed, failed


@pytest.mark.slow
def test_slip_prevention_keeps_pushed_grasps_that_fail_without_it(tmp_path: Path) -> None:
    # Seed 000 Table 6's cup row with the published law: two pushes at 4 cm/s without slip
    # prevention fail more often than one push with it.
    d = load("seed000-table6").declared
    failure = {**d["metrics"][0], "paper": d["metrics"][0]["paper"][:1]}
    assert failure["name"] == "failure_pct"
    claims = [c for c in d["claims"] if c.get("metric") == "failure_pct"]  # the metric kept
    exp = parse(
        {
            **d,
            "seeds": 3,
            "rows": d["rows"][:1],
            "metrics": [failure],
            "plots": [],
            "claims": claims,
        },
        "t",
    )
    res = runner.run(exp, tmp_path, workers=2)
    pct = [c["metrics"]["failure_pct"]["mean"] for c in res["cells"]]
    assert pct[0] > max(pct[1:]), [c["outcomes"] for c in res["cells"]]
