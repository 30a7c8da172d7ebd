"""The same spec and seed give the same trial: digit for digit where the lab promises it (a
plan, MuJoCo's steps, a trial's first ticks, a trial in another process), and in
distribution where a trial is chaotic (holds and pushes over seeds, Table 6's outcomes).

tests/data/reference.json holds what tests/data/record_reference.py recorded (its docstring
says when to re-record). A trial's later ticks are chaotic where a grasp is marginal or the
slip detector's band crosses its threshold: a last-digit difference there (another libm, a
CPU without FMA, README "Reproducibility") grows into another trial, so the whole trial is
compared over seeds, and a difference counts only where it is both statistically real
(p < 0.01) and larger than what the hand's sensors resolve.
"""

from __future__ import annotations

import collections
import csv
import json
import multiprocessing
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pytest
from scipy.stats import fisher_exact, ttest_ind

from grasplab.app.batch import fingerprint as fp
from grasplab.app.batch.trial import run_trial
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.experiments.runner import run
from grasplab.app.experiments.spec import load
from grasplab.sim import plans
from grasplab.sim.drive import ENCODER_COUNTS
from grasplab.sim.hand import HandParams
from grasplab.sim.objects import GRASPS, OBJECTS
from grasplab.sim.sensors import FsrParams

REFERENCE = json.loads((Path(__file__).parent / "data" / "reference.json").read_text())
RECORDED = f"recorded with {REFERENCE['versions']}, this is {fp.versions()}"
ALPHA = 0.01  # a difference is real below this p (assumed: 1 % per comparison, 4-13 a test)
# What the hand resolves: a quarter of the FSR's discrimination threshold (0.2 N), and one
# encoder count of a slider (25 mm over 255 counts) for positions and slip distances.
FORCE_RESOLUTION_N = FsrParams().threshold_n / 4
POSITION_RESOLUTION_M = HandParams().slider_travel_m / ENCODER_COUNTS
RESOLUTION = {
    "mean_force_error_n": FORCE_RESOLUTION_N,
    "peak_force_n": FORCE_RESOLUTION_N,
    "mean_position_error_m": POSITION_RESOLUTION_M,
    "max_slip_distance_m": POSITION_RESOLUTION_M,
}


def test_every_catalogue_plan_is_shipped() -> None:
    hand = HandParams()
    missing = [
        f"{o}/{g}"
        for o in OBJECTS
        for g in GRASPS
        if plans.plan_key(o, g, hand) not in plans.shipped()
    ]
    assert not missing, f"no shipped plan for {missing}: run `grasplab plans --write`"


def test_a_trial_uses_the_shipped_plan_without_solving(monkeypatch: pytest.MonkeyPatch) -> None:
    def no_solving(*args: object) -> None:
        raise AssertionError("solved a plan the package ships")

    monkeypatch.setattr(plans, "solve_plan", no_solving)
    plans.plan_grasp.cache_clear()
    try:
        plan = plans.plan_grasp("egg", "bi", HandParams())
    finally:
        plans.plan_grasp.cache_clear()
    entry = plans.shipped()[plans.plan_key("egg", "bi", HandParams())]
    assert plan == plans.plan_from(entry["plan"])  # type: ignore[arg-type]


@pytest.mark.slow
def test_the_planner_solves_the_shipped_plans_digit_for_digit() -> None:
    now = json.loads(json.dumps(plans.catalogue_entries(workers=2)))
    shipped = plans.shipped()
    differ = [name for name, e in now.items() if shipped.get(str(e["key"])) != e]
    assert not differ, f"plans solved here differ from the shipped: {differ}"


def test_mujoco_steps_under_fixed_controls_as_recorded() -> None:
    assert fp.digest(fp.fixed_control_run()) == REFERENCE["mujoco"], RECORDED


@pytest.mark.parametrize("name", sorted(fp.TRIALS))
def test_the_first_ticks_of_a_trial_as_recorded(name: str) -> None:
    ref = REFERENCE["trials"][name]
    s = fp.trial_series(name)
    every = REFERENCE["checkpoint_every"]
    for c, before in ref["checkpoints"].items():
        now = s[c][: fp.FIRST_TICKS : every]
        bad = np.flatnonzero(now != np.array(before))
        assert not bad.size, f"{c} departs at t = {s['time_s'][bad[0] * every]:.3f} s; {RECORDED}"
    assert fp.first_ticks_digest(s) == ref["first_ticks"], RECORDED


def test_a_trial_in_a_worker_process_is_the_one_run_here() -> None:
    here = fp.trial_digests("cup-push", seed=3)
    ctx = multiprocessing.get_context("spawn")  # a fresh interpreter, as a pool's or Ray's
    with ProcessPoolExecutor(1, mp_context=ctx) as pool:
        there = pool.submit(fp.trial_digests, "cup-push", 3).result()
    assert there == here


def _differs(now: list[float], before: list[float], resolution: float) -> str | None:
    """Why two samples of a metric differ, or None: a mean difference beyond the resolution
    that Welch's t-test calls real."""
    gap = abs(float(np.mean(now)) - float(np.mean(before)))
    if gap <= resolution:
        return None
    p = float(ttest_ind(now, before, equal_var=False).pvalue)  # nan: no spread in either
    if p >= ALPHA:
        return None
    return f"means {np.mean(now):.4g} and {np.mean(before):.4g}, p = {p:.2g}"


def _held(outcomes: list[str]) -> list[int]:
    held = sum(o == "held" for o in outcomes)
    return [held, len(outcomes) - held]


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(fp.TRIALS))
def test_a_trial_over_seeds_agrees_with_the_recording(name: str) -> None:
    ref = REFERENCE["trials"][name]["seeds"]
    metrics = [
        run_trial(TrialSpec(**{**fp.TRIALS[name], "seed": k})).metrics  # type: ignore[arg-type]
        for k in range(len(ref["outcome"]))
    ]
    outcomes = [m.outcome for m in metrics]
    p = float(fisher_exact([_held(outcomes), _held(ref["outcome"])]).pvalue)
    assert p >= ALPHA, f"held {_held(outcomes)} against {_held(ref['outcome'])}, p = {p:.2g}"
    for k, resolution in RESOLUTION.items():
        why = _differs([getattr(m, k) for m in metrics], ref[k], resolution)
        assert why is None, f"{k}: {why}; {RECORDED}"


@pytest.mark.slow
def test_table6_outcomes_agree_with_the_recording(tmp_path: Path) -> None:
    """Seed 000 Table 6's 72 trials: each cell's failures (of 6), and all of them together,
    against the recording by Fisher's exact test."""
    run(load("seed000-table6"), tmp_path, workers=2)
    with open(tmp_path / "trials.csv") as fh:
        rows = list(csv.DictReader(fh))
    now = {f"{r['row']},{r['column']},{r['repetition']}": r["outcome"] for r in rows}
    before = REFERENCE["table6"]
    assert now.keys() == before.keys()
    cells: dict[str, tuple[list[str], list[str]]] = collections.defaultdict(lambda: ([], []))
    for k in before:
        cell = k.rsplit(",", 1)[0]
        cells[cell][0].append(now[k])
        cells[cell][1].append(before[k])
    cells["all"] = (list(now.values()), [before[k] for k in now])
    for cell, (a, b) in cells.items():
        p = float(fisher_exact([_held(a), _held(b)]).pvalue)
        assert p >= ALPHA, f"cell {cell}: held {_held(a)} against {_held(b)}, p = {p:.2g}"


_PLAIN_PYTHON_RUN = """
import numpy as np
from grasplab.app.batch import fingerprint as fp
from grasplab.app.batch.trial import TrialSpec, run_trial
r = run_trial(TrialSpec(**{**fp.TRIALS["cup-push"], "duration_s": 1.2}), record=True)
print(fp.digest({k: np.asarray(v, dtype=float) for k, v in r.series.items()}))
"""


@pytest.mark.slow
def test_the_kernels_run_as_plain_python_to_the_same_trajectory() -> None:
    """NUMBA_DISABLE_JIT=1 (a debugger's way in) runs every kernel as the Python it is
    written in: the same trial, digit for digit."""
    import os
    import subprocess
    import sys

    def digest(**env: str) -> str:
        out = subprocess.run(
            [sys.executable, "-c", _PLAIN_PYTHON_RUN],
            env={**os.environ, **env},
            capture_output=True,
            text=True,
            timeout=600,
        )
        assert out.returncode == 0, out.stderr[-2000:]
        return out.stdout.split()[-1]

    assert digest(NUMBA_DISABLE_JIT="1") == digest()
