"""Grasps that hold, and seed 000's slip experiment in the sim."""

from __future__ import annotations

import numpy as np
import pytest

from app.experiment import table6
from app.trial import RELEASE_S, TrialSpec, run_trial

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
        duration_s=RELEASE_S + 5.0,
        seed=1,
    )
    r = run_trial(spec, record=True)
    assert r.metrics.outcome == "held", r.metrics.failure_reason
    # Settled, not creeping: over the last 3 s the object moves under a millimetre.
    assert r.series is not None and r.release_s is not None
    t, slip = r.series["time_s"], r.series["object_slip_m"]
    settled = slip[np.searchsorted(t, r.release_s + 2.0)]
    assert abs(slip[-1] - settled) < 0.001


@pytest.mark.slow
def test_slip_prevention_keeps_pushed_grasps_that_fail_without_it() -> None:
    cells = table6(seeds=3, workers=2)
    pct = {(c.object, c.condition.split(",")[0]): c.failure_pct for c in cells}
    for obj in ("cup", "highlighter"):
        without = pct[(obj, "no slip control")]
        with_slip = max(
            c.failure_pct for c in cells if c.object == obj and c.condition.startswith("slip")
        )
        assert without > with_slip, (obj, without, with_slip)
