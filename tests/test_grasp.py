"""Grasps that hold, and seed 000's slip experiment in the sim."""

from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest

from grasplab.app.batch.trial import TrialSpec, run_trial
from grasplab.app.experiments import runner
from grasplab.app.experiments.spec import load, parse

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
    spec = TrialSpec(
        object=obj,
        grasp=grasp,
        slip=False,  # the parallel force/position law alone
        pushes=0,
        safety_factor=FIRM,
        duration_s=6.0,
        seed=1,
        start=PAPER_STARTS.get(obj, "weld"),
    )
    r = run_trial(spec, record=True)
    assert r.metrics.outcome == "held", r.metrics.failure_reason
    # Settled, not creeping: over the last 3 s the object moves under a millimetre.
    assert r.series is not None and r.release_s is not None
    t, slip = r.series["time_s"], r.series["object_slip_m"]
    settled = slip[np.searchsorted(t, r.release_s + 2.0)]
    assert abs(slip[-1] - settled) < 0.001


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
