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


@pytest.mark.slow
def test_the_baselines_hold_every_object_at_rest_at_the_precarious_grip() -> None:
    """Seed 000's PD and seed 001's threshold baseline held their objects until perturbed:
    10 s at rest, default variability, the trials' default (1.6x) references."""
    jobs = [
        (law, o, g, s) for law in ("pd", "threshold") for o, g in REST_OBJECTS for s in (1, 2, 3)
    ]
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
