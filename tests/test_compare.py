"""A/B comparisons (app.batch.compare): one trial in two configurations from the same seeded
start, headless and through the lab's API, with a report that shows both."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from grasplab.app.batch.compare import TRACES, comparison, run_comparison
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.client import Lab, LabError
from grasplab.core.params import ParamError

# Seed 000 Table 6's cup under one 1 cm push at 4 cm/s, 3 s (the push at 2 s).
PUSHED = TrialSpec(object="cup", grasp="tri", preset="seed000", pushes=1, duration_s=3.0, seed=3)


def test_a_configuration_against_itself_differs_by_exactly_zero() -> None:
    """The same spec and seed give the same trial: B = A is a difference of zero, tick for
    tick, and the same metrics (so a difference is the configuration's, not noise)."""
    result = run_comparison(comparison(PUSHED, {"preset": "seed000"}))
    assert result["labels"] == ["A: seed000, slip on", "B: seed000, slip on"]
    for c in TRACES:
        assert max(abs(x) for x in result["difference"][c]) == 0.0, c
    assert result["a"]["metrics"] == result["b"]["metrics"]
    assert result["a"]["variation"] == result["b"]["variation"]


def test_two_configurations_start_alike_and_differ_after_the_grasp() -> None:
    """seed000 against the lab's own parallel gains, slip off in B: the same draw of the
    scene, the same start, and then other forces."""
    result = run_comparison(
        comparison(PUSHED, {"preset": "lab-parallel", "controller": "parallel", "slip": False})
    )
    a, b = result["a"], result["b"]
    assert result["labels"] == ["seed000, slip on", "lab-parallel, slip off"]
    assert a["variation"] == b["variation"]  # the same seeded start
    assert a["trace"]["time_s"][:10] == b["trace"]["time_s"][:10]
    forces = ("force_thumb_n", "force_index_n", "force_middle_n")
    assert all(a["trace"][c][0] == b["trace"][c][0] for c in forces)  # before the laws act
    assert any(max(abs(x) for x in result["difference"][c]) > 0.05 for c in forces)
    assert result["spec"]["b"]["slip"] is False and result["spec"]["a"]["slip"] is True
    assert set(a["metrics"]) == set(b["metrics"]) >= {"outcome", "slip_detected_s"}


def test_b_changes_only_the_configuration() -> None:
    with pytest.raises(ParamError, match=r"b.object: not a configuration field"):
        comparison(PUSHED, {"object": "egg"})
    with pytest.raises(ParamError, match=r"b: controller: 'hybrid', but preset 'seed000'"):
        comparison(PUSHED, {"controller": "hybrid"})


@pytest.mark.slow
def test_a_comparison_runs_in_the_lab_and_serves_its_report(lab: Lab) -> None:
    trial = {
        "controller": "parallel",
        "preset": "seed000",
        "object": "cup",
        "grasp": "tri",
        "pushes": 1,
        "duration_s": 3.0,
        "seed": 3,
    }
    job = lab.compare(trial, {"controller": "parallel", "preset": "lab-parallel"})
    assert job["status"] in ("queued", "running")
    assert job["labels"] == ["seed000, slip on", "lab-parallel, slip on"]
    done = lab.wait_comparison(job["id"], timeout=300.0)
    assert done["status"] == "done", done.get("error")
    result = done["result"]
    assert result["a"]["variation"] == result["b"]["variation"]
    page = lab.comparison_report(job["id"])
    assert page.startswith("<!doctype html>") and page.count("<svg") == 1
    assert "seed000, slip on" in page and "lab-parallel, slip on" in page
    assert "slip_detected_s" in page
    listed = {j["id"]: j for j in lab.comparisons()}
    assert listed[job["id"]]["report"] == f"/api/comparisons/{job['id']}/report"
    with pytest.raises(LabError) as e:  # B's preset must be its law's: the schema says so
        lab.compare(trial, {"controller": "hybrid", "preset": "seed000"})
    assert e.value.status == 422 and "b.preset" in e.value.problem["detail"]


def test_the_command_line_compares_over_seeds_and_judges_the_pairs(tmp_path: Path) -> None:
    """`grasplab compare` of a configuration against itself: every pair equal, so no test
    can be run on the differences and no failure is discordant."""
    report = tmp_path / "ab.html"
    cmd = [sys.executable, "-m", "grasplab.app.cli", "compare", "--preset", "seed000"]
    cmd += ["--b-preset", "seed000", "--pushes", "0", "--duration", "1.5", "--seeds", "2"]
    cmd += ["--workers", "1", "--report", str(report), "--json"]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    out = json.loads(p.stdout)
    assert [r["spec"]["a"]["seed"] for r in out["runs"]] == [0, 1]
    for v in out["paired"]["values"].values():
        assert v["difference_mean"] == 0.0 and v["p_wilcoxon"] is None
    assert out["paired"]["failed"]["p_mcnemar"] is None
    assert report.read_text().count("<svg") == 1
    bad = [*cmd[:3], "compare", "--b-preset", "nope"]
    refused = subprocess.run(bad, capture_output=True, text=True, timeout=120)
    assert refused.returncode == 2 and "nope" in refused.stderr
