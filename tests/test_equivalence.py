"""The faster tick of issue 13 computes what the lab computed before it.

tests/data/equivalence.json holds, from commit 05cb0a4 (before the compiled kernels, the
cached plans and the rest; tests/data/equivalence_reference.py wrote it): the force and
slider traces of four reference trials every 10 ms, their outcomes and metrics, and the
outcome of each of seed 000 Table 6's 72 trials. The kernels sum in another order than
numpy's BLAS (no fused multiply-add), so trajectories move by float rounding; the
tolerances are below what the hand's own sensors resolve.
"""

from __future__ import annotations

import collections
import csv
import json
from pathlib import Path

import numpy as np
import pytest

from grasplab.app.batch.trial import TrialSpec, run_trial
from grasplab.app.experiments.runner import run
from grasplab.app.experiments.spec import load
from grasplab.sim.drive import ENCODER_COUNTS
from grasplab.sim.hand import HandParams

REFERENCE = json.loads((Path(__file__).parent / "data" / "equivalence.json").read_text())
# Holds: a quarter of the FSR's 0.2 N discrimination threshold at any sample, a twentieth of
# it over the trial; the sliders within one encoder count; metrics within 1 %. (Measured:
# the kernels' rounding moves a hold's forces by under 3 mN; the solver's tolerance at 1e-6
# instead of 1e-8 moves them by 0.08-0.8 N.)
FORCE_MAX_N = 0.05
FORCE_RMS_N = 0.01
SLIDER_MAX_M = HandParams().slider_travel_m / ENCODER_COUNTS
METRIC_REL = 0.01
# A push is chaotic where the slip detector's band crosses its threshold: a detection a tick
# earlier or later moves the forces by tenths of a newton for a moment, and the peak force
# with them. It is held to its forces' RMS and its metrics within 5 %. (Measured: 0.05 N RMS
# for a 2 nm change of the collision depth, 0.15 N for the solver at 1e-6.)
PUSH_FORCE_RMS_N = 0.1
PUSH_METRIC_REL = 0.05
FORCES = [c for c in REFERENCE["trials"]["cup-push"]["series"] if c.endswith("_n")]
SLIDERS = [c for c in REFERENCE["trials"]["cup-push"]["series"] if c.startswith("pos_")]


@pytest.mark.parametrize("name", sorted(REFERENCE["trials"]))
def test_reference_trial_traces_match_the_code_before_the_speed_work(name: str) -> None:
    ref = REFERENCE["trials"][name]
    push = name.endswith("-push")
    r = run_trial(TrialSpec(**ref["spec"]), record=True)
    assert r.series is not None
    assert r.metrics.outcome == ref["outcome"], r.metrics.failure_reason
    for k, before in ref["metrics"].items():
        rel = PUSH_METRIC_REL if push else METRIC_REL
        assert getattr(r.metrics, k) == pytest.approx(before, rel=rel), k
    every = REFERENCE["every"]
    for c in FORCES + SLIDERS:
        before = np.array(ref["series"][c])
        now = r.series[c][::every]
        assert len(now) == len(before), c
        diff = np.abs(now - before)
        rms = float(np.sqrt(np.mean(diff**2)))
        if c in SLIDERS and not push:
            assert diff.max() <= SLIDER_MAX_M, (c, float(diff.max()))
        elif c in FORCES and push:
            assert rms <= PUSH_FORCE_RMS_N, (c, rms)
        elif c in FORCES:
            assert diff.max() <= FORCE_MAX_N, (c, float(diff.max()))
            assert rms <= FORCE_RMS_N, (c, rms)


@pytest.mark.slow
def test_table6_outcomes_match_the_code_before_the_speed_work(tmp_path: Path) -> None:
    """All 72 trials of seed 000 Table 6: each cell's failures within one of six of the
    reference's (a marginal trial may flip on rounding), and 70 of 72 outcomes the same."""
    run(load("seed000-table6"), tmp_path, workers=2)
    with open(tmp_path / "trials.csv") as fh:
        rows = list(csv.DictReader(fh))
    now = {f"{r['row']},{r['column']},{r['repetition']}": r["outcome"] for r in rows}
    before = REFERENCE["table6"]
    assert now.keys() == before.keys()
    same = sum(now[k] == before[k] for k in before)
    assert same >= 70, f"{72 - same} of 72 outcomes changed"
    failed: dict[str, list[int]] = collections.defaultdict(lambda: [0, 0])
    for k in before:
        cell = k.rsplit(",", 1)[0]
        failed[cell][0] += before[k] != "held"
        failed[cell][1] += now[k] != "held"
    for cell, (a, b) in failed.items():
        assert abs(a - b) <= 1, f"cell {cell}: {a} failures before, {b} now"
