"""Declared experiments: their checks, the runner's cache and resume, the Ray backend, the
report."""

from __future__ import annotations

import csv
import json
import math
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from grasplab.app.experiments import runner
from grasplab.app.experiments.spec import catalogue, load, override, parse
from grasplab.core.params import ParamError

SMALL: dict[str, Any] = {
    "name": "small",
    "paper": "a test",
    "figure": "none",
    "measures": "held and force error at rest",
    "seeds": 2,
    "trial": {"preset": "seed000", "duration_s": 1.5, "pushes": 0},
    "rows": [
        {"label": "cup", "trial": {"object": "cup", "grasp": "tri"}},
        {"label": "highlighter", "trial": {"object": "highlighter", "grasp": "bi"}},
    ],
    "columns": [{"label": "slip on", "trial": {"slip": True}}],
    "metrics": [
        {"name": "held_pct", "of": "held", "stat": "percent", "paper": [[100], [""]]},
        {"name": "force_error_n", "of": "mean_force_error_n", "label": "force error (N)"},
    ],
    "plots": [
        {"kind": "bars", "metric": "force_error_n"},
        {"kind": "traces", "row": 1, "series": ["force_*_n"]},
    ],
}


def _rows(path: Path) -> list[dict[str, str]]:
    with path.open() as fh:
        return [{k: v for k, v in r.items() if k != "wall_s"} for r in csv.DictReader(fh)]


def _results(path: Path) -> dict[str, Any]:
    d: dict[str, Any] = json.loads((path / "results.json").read_text())
    d.pop("run")
    return d


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"rows": [{"label": "x", "trial": {"objekt": "cup"}}]}, "rows[0].trial.objekt: unknown"),
        ({"trial": {"speed_mps": 3.0}}, "speed_mps: 3 is out of range; allowed [0.001, 0.2] m/s"),
        (
            {"rows": [{"label": "t", "trial": {"object": "teapot"}}, SMALL["rows"][1]]},
            "small.rows[0].trial.object: unknown 'teapot'; allowed: cup,",
        ),
        (  # settings each valid that do not fit together: the cell says where
            {"rows": [{"label": "t", "trial": {"controller": "hybrid"}}, SMALL["rows"][1]]},
            "rows[0] 't', columns[0] 'slip on': controller: 'hybrid', but preset 'seed000'",
        ),
        ({"seeds": 0}, "small.seeds: expected a count in [1, 1000] or a list of seeds"),
        ({"trial": {"slip": "yes"}}, "small.trial.slip: expected true or false, got 'yes'"),
        ({"trial": {"offset_m": [1, 2]}}, "small.trial.offset_m: [1, 2] is not 3 numbers"),
        ({"plots": [{"kind": "traces", "row": "a"}]}, "plots[0].row: expected an integer, got 'a'"),
        ({"colour": "red"}, "small.colour: unknown key; allowed: name,"),
        ({"metrics": [{"name": "x", "of": "grip"}]}, "metrics[0].of: unknown 'grip'; allowed:"),
        (
            {"metrics": [{"name": "x", "of": "held", "paper": [[1]]}]},
            "metrics[0].paper: expected 2 rows",
        ),
        (
            {"plots": [{"kind": "bars", "metric": "nope"}]},
            "plots[0].metric: unknown 'nope'; allowed: held_pct, force_error_n",
        ),
    ],
)
def test_a_bad_entry_is_one_error_naming_it(change: dict[str, Any], message: str) -> None:
    declared = {**SMALL, **change}
    with pytest.raises(ParamError) as e:
        parse(declared, "small")
    assert message in str(e.value)
    assert "\n" not in str(e.value)


def test_a_bad_file_on_the_command_line_exits_2_with_one_line(tmp_path: Path) -> None:
    f = tmp_path / "bad.toml"
    f.write_text('name = "bad"\n[[rows]]\nlabel = "a"\ntrial = { speed_mps = 9 }\n')
    f.write_text(f.read_text() + '[[metrics]]\nname = "h"\nof = "held"\n')
    cmd = [sys.executable, "-m", "grasplab.app.cli", "experiment", "run", str(f)]
    p = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    assert p.returncode == 2
    lines = p.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "bad.toml.rows[0].trial.speed_mps: 9 is out of range" in lines[0]


def test_every_shipped_experiment_loads_with_the_papers_values() -> None:
    names = catalogue()
    assert {"seed000-table6", "seed001-fig10"} <= set(names)
    for name in names:
        exp = load(name)
        assert exp.name == name and exp.paper and exp.trial_count > 0
    table6 = load("table6")  # the old command's name
    assert table6.name == "seed000-table6" and table6.trial_count == 72
    failure = next(m for m in table6.metrics if m.name == "failure_pct")
    assert failure.paper is not None and failure.paper[0][0] == (83.0, None)


def test_set_changes_one_setting_and_is_checked_again() -> None:
    d = override(SMALL, "rows[1].trial.object=cylinder20")
    assert d["rows"][1]["trial"]["object"] == "cylinder20"
    assert SMALL["rows"][1]["trial"]["object"] == "highlighter"  # a copy
    assert override(SMALL, "seeds=3")["seeds"] == 3
    with pytest.raises(ParamError, match=r"small.rows\[1\].trial.distance_m: 1 is out of range"):
        parse(override(SMALL, "rows[1].trial.distance_m=1"), "small")
    with pytest.raises(ParamError, match="no entry '5'"):
        override(SMALL, "rows[5].trial.object=cup")


@pytest.mark.slow
def test_an_interrupted_run_resumes_and_a_change_reruns_only_its_trials(tmp_path: Path) -> None:
    exp = parse(SMALL, "small")
    whole = tmp_path / "whole"
    runner.run(exp, whole, workers=1)

    part = tmp_path / "part"
    seen: list[int] = []

    def stop() -> bool:
        seen.append(1)
        return len(seen) >= 2  # stop after two trials, as a Ctrl-C would

    with pytest.raises(ParamError, match="stopped: 2 of 4 runs done; resume to finish"):
        runner.run(exp, part, workers=1, stop=stop)
    assert len(list((part / "trials").iterdir())) == 2
    with pytest.raises(ParamError, match="already holds an experiment's trials; pass --resume"):
        runner.run(exp, part, workers=1)
    res = runner.run(exp, part, workers=1, resume=True)
    assert (res["run"]["trials_run"], res["run"]["trials_cached"]) == (2, 2)
    assert _results(part) == _results(whole)
    assert _rows(part / "trials.csv") == _rows(whole / "trials.csv")

    changed = parse(override(SMALL, "rows[1].trial.object=cylinder20"), "small")
    res = runner.run(changed, part, workers=1, resume=True)
    assert (res["run"]["trials_run"], res["run"]["trials_cached"]) == (2, 2)
    cells = {c["row_label"]: c for c in res["cells"]}
    assert cells["cup"]["metrics"] == _results(whole)["cells"][0]["metrics"]


@pytest.mark.slow
def test_the_report_holds_each_table_and_its_plots_and_needs_no_network(tmp_path: Path) -> None:
    exp = parse(SMALL, "small")
    res = runner.run(exp, tmp_path, workers=2)
    page = (tmp_path / "report.html").read_text()
    assert page.count("<table") == len(exp.metrics)
    assert "force error (N)" in page and "paper 100" in page
    assert page.count("<svg") == 2  # the bar chart and the traces
    # Nothing fetched: every link is to an element of the page itself (the SVGs' glyphs).
    assert not re.search(r"""(?:src|href)\s*=\s*["'](?!#)""", page) and "@import" not in page
    cup = res["cells"][0]["metrics"]["held_pct"]
    assert cup["n"] == 2 and cup["paper"] == {"mean": 100.0, "sd": None, "n": None}
    rows = list(csv.DictReader((tmp_path / "trials.csv").open()))
    assert [r["seed"] for r in rows] == ["0", "1", "0", "1"]
    assert {r["row_label"] for r in rows} == {"cup", "highlighter"}
    assert float(rows[0]["mean_force_error_n"]) == pytest.approx(
        json.loads(next((tmp_path / "trials").glob(f"{rows[0]['key']}.json")).read_text())[
            "result"
        ]["mean_force_error_n"]
    )


@pytest.mark.slow
def test_ray_gives_the_same_results_and_trials_as_local_workers(tmp_path: Path) -> None:
    exp = parse({**SMALL, "plots": []}, "small")
    runner.run(exp, tmp_path / "local", workers=2)
    res = runner.run(exp, tmp_path / "ray", workers=2, backend="ray")
    assert res["run"]["backend"] == "ray"
    assert _results(tmp_path / "ray") == _results(tmp_path / "local")
    assert _rows(tmp_path / "ray" / "trials.csv") == _rows(tmp_path / "local" / "trials.csv")


LEARNING: dict[str, Any] = {
    "name": "learning-small",
    "kind": "learning",
    "seeds": 1,
    "trial": {"grasp": "tri", "periods": 1, "rollouts": 2},
    "learn": [{"name": "cup", "object": "cup", "grasp": "tri", "periods": 1, "rollouts": 2}],
    "rows": [{"label": "cylinder80", "trial": {"object": "cylinder80"}}],
    "columns": [
        {"label": "from zero", "trial": {"init": "zero"}},
        {"label": "from the cup", "trial": {"init": "@learned/cup"}},
    ],
    "metrics": [{"name": "end_cost", "of": "end_cost"}, {"name": "mu", "of": "mean_cost"}],
    "plots": [{"kind": "costs"}],
}


def test_learned_references_are_checked_by_name() -> None:
    bad = {**LEARNING, "columns": [{"label": "x", "trial": {"init": "@learned/bowl"}}]}
    with pytest.raises(ParamError, match=r"init: '@learned/bowl' names no \[\[learn\]\] run"):
        parse(bad, "t")
    with pytest.raises(ParamError, match=r"metrics\[0\].of: unknown 'held'; allowed: start_cost"):
        parse({**LEARNING, "metrics": [{"name": "h", "of": "held"}]}, "t")
    trials = {**SMALL, "rows": [{"label": "c", "trial": {"cpg": "@learned/cup"}}]}
    with pytest.raises(ParamError, match="names no"):
        parse({**trials, "metrics": [{"name": "h", "of": "held"}], "plots": []}, "t")


@pytest.mark.slow
def test_a_learning_experiment_starts_a_cell_from_a_learned_run(tmp_path: Path) -> None:
    res = runner.run(parse(LEARNING, "t"), tmp_path, workers=2)
    zero, cupped = res["cells"]
    assert zero["outcomes"] == ["done"] and cupped["outcomes"] == ["done"]
    for c in (zero, cupped):
        assert c["metrics"]["end_cost"]["n"] == 1 and c["metrics"]["mu"]["mean"] is not None
    # The cup's run is a file; the cell learned from it started at its mean.
    cup = json.loads((tmp_path / "learned" / f"{res['learned']['cup']}.json").read_text())
    entry = json.loads((tmp_path / "trials" / f"{cupped['keys'][0]}.json").read_text())
    assert entry["spec"]["init"].endswith(f"{res['learned']['cup']}.json")
    assert entry["result"]["init"] == entry["spec"]["init"]
    assert cup["object"] == "cup" and len(cup["costs"]) == 1
    assert "<svg" in (tmp_path / "report.html").read_text()
    # A change to the cup's run re-runs it and the cell that starts from it, not the other.
    changed = {**LEARNING, "learn": [{**LEARNING["learn"][0], "seed": 5}]}
    again = runner.run(parse(changed, "t"), tmp_path, workers=2, resume=True)
    assert (again["run"]["trials_run"], again["run"]["trials_cached"]) == (2, 1)
    assert again["cells"][0]["keys"] == zero["keys"]
    assert again["cells"][1]["keys"] != cupped["keys"]


@pytest.mark.slow
def test_counts_a_filtered_mean_and_the_grid_map(tmp_path: Path) -> None:
    grid = {
        **SMALL,
        "seeds": 3,
        "rows": [
            {
                "label": "cup",
                "trial": {"object": "cup", "grasp": "tri", "start": "support"},
                "vary": {"offset_m": [[0.0, 0.0, 0.0], [0.004, 0.0, 0.0], [0.0, 0.0, 0.01]]},
            }
        ],
        "metrics": [
            {"name": "n", "of": "evaluated", "stat": "count"},
            {"name": "fc", "of": "force_closure", "stat": "count"},
            {"name": "eps", "of": "epsilon", "where": "force_closure"},
            {"name": "top", "of": "wall_s", "stat": "largest", "paper": [[1.0]]},
            {"name": "next", "of": "wall_s", "stat": "second-largest"},
            {"name": "least", "of": "wall_s", "stat": "smallest"},
            {"name": "mid", "of": "evaluated", "where": "mid_layer", "stat": "count"},
        ],
        "plots": [{"kind": "grid", "metric": "fc"}],
    }
    res = runner.run(parse(grid, "g"), tmp_path, workers=2)
    m = res["cells"][0]["metrics"]
    rows = list(csv.DictReader((tmp_path / "trials.csv").open()))
    closed = [float(r["epsilon"]) for r in rows if r["force_closure"] == "1.0"]
    assert m["n"]["mean"] == 3.0 and m["fc"]["mean"] == len(closed)
    assert m["eps"]["n"] == len(closed)
    assert closed, "no start closed the grasp: the epsilon mean is not tested"
    assert m["eps"]["mean"] == pytest.approx(sum(closed) / len(closed))
    # Order statistics (seed 002 Fig. 5's best and worst grasps): one trial's value, untested.
    walls = sorted(float(r["wall_s"]) for r in rows)
    assert (m["top"]["mean"], m["next"]["mean"], m["least"]["mean"]) == (
        pytest.approx(walls[-1], abs=1e-3),  # trials.csv keeps wall times to the ms
        pytest.approx(walls[-2], abs=1e-3),
        pytest.approx(walls[0], abs=1e-3),
    )
    assert m["top"]["sd"] is None and m["top"]["agreement"]["verdict"] == "untested"
    assert m["mid"]["mean"] == 2.0  # two starts at the plan's height, one 10 mm above
    page = (tmp_path / "report.html").read_text()
    assert "z = +0 mm" in page and "z = +10 mm" in page  # a panel per layer
    assert "Every start within this radius" in page


@pytest.mark.slow
def test_a_force_step_is_tracked_by_the_impedance_law_and_scored_after_contact() -> None:
    from grasplab.app.batch.trial import run_trial
    from grasplab.app.batch.trialspec import TrialSpec
    from grasplab.app.experiments.values import series_values

    spec = TrialSpec(
        object="orange",
        grasp="tri",
        preset="seed003",
        slip=False,
        pushes=0,
        duration_s=5.0,
        force_ref_n=(4.0, 2.0, 2.0),
        force_profile="step",
        force_profile_at_s=3.0,
        force_step_scale=1.5,
    )
    r = run_trial(spec, record=True)
    assert r.series is not None and r.metrics.outcome == "held"
    t, ref = r.series["time_s"], r.series["force_ref_thumb_n"]
    shift = (r.release_s or 1.0) - 1.0
    assert ref[t < 3.0 + shift - 0.01].max() == pytest.approx(4.0)
    assert ref[t > 3.0 + shift + 0.01].min() == pytest.approx(6.0)
    late = t > t[-1] - 0.5
    assert abs(float(r.series["force_thumb_n"][late].mean()) - 6.0) < 0.5  # it followed
    v = series_values(
        ["force_rms_error_n", "force_peak_after_n", "force_steady_error_n"],
        r.series,
        r.to_dict(),
    )
    assert v["force_peak_after_n"] >= 2.0 - 0.3  # the step's own jump counts at its instant
    assert v["force_steady_error_n"] < v["force_rms_error_n"] < v["force_peak_after_n"]


def test_a_recorded_trial_keeps_the_laws_state_over_time(tmp_path: Path) -> None:
    from grasplab.app.batch.trial import run_trial, write_csv
    from grasplab.app.batch.trialspec import TrialSpec
    from grasplab.app.experiments.values import series_values

    spec = TrialSpec(object="tennis-ball", controller="hierarchical", pushes=0, duration_s=2.0)
    r = run_trial(spec, record=True)
    assert r.series is not None
    t = r.series["law.time_s"]
    assert t[1] - t[0] == pytest.approx(0.01)  # every 20 ticks
    eta = r.series["law.eta_B"]
    assert np.isfinite(eta).all()
    v = series_values(["eta_b_start", "eta_b_end"], r.series, r.to_dict())
    assert v["eta_b_end"] == pytest.approx(r.law_state["eta_B"], rel=0.05)
    at_release = np.flatnonzero(t >= r.release_s)[0]
    assert v["eta_b_start"] == eta[at_release] != eta[0]
    out = tmp_path / "t.csv"
    write_csv(r, str(out))  # one row a tick: the law's columns are not in it
    assert "law." not in out.read_text().splitlines()[0]


def test_free_space_fold_line_is_tracked_away_from_the_object() -> None:
    from grasplab.app.batch.protocol import build_rig
    from grasplab.app.batch.trial import run_trial
    from grasplab.app.batch.trialspec import TrialSpec
    from grasplab.app.rig import FOLD_START_DEG, fold_line

    assert [fold_line(t) for t in (0.0, 0.5, 1.5, 9.0)] == pytest.approx([0.0, 0.5, 0.7, 0.7])
    spec = TrialSpec(
        object="orange",
        preset="seed003",
        start="free",
        reference_profile="fold",
        pushes=0,
        duration_s=3.0,
    )
    # Seed 003: "the original angle is fixed at 58 deg": the index starts there, at rest.
    rig, _, _ = build_rig(spec)
    w = rig.world
    mcp = w.model.joint("index_mcp")
    assert math.degrees(w.data.qpos[mcp.qposadr[0]]) == pytest.approx(FOLD_START_DEG, abs=1.0)
    assert float(np.max(np.abs(w.data.qvel))) < 1e-9 and w.time_s == 0.0
    r = run_trial(spec, record=True)
    assert r.series is not None
    assert r.metrics.outcome == "free" and r.metrics.peak_force_n == 0.0  # nothing touched
    t, pos, ref = r.series["time_s"], r.series["pos_index"], r.series["pos_ref_index"]
    start, plan = float(pos[0]), float(ref[np.searchsorted(t, 1.0)])
    at = {s: float(pos[np.searchsorted(t, s)]) for s in (1.0, 2.0, 2.9)}
    # from the start to the plan by 1 s, back 60 % of the way by 2 s, on to the plan again
    assert abs(at[1.0] - plan) < 0.3 * abs(start - plan)
    assert abs(at[2.0] - start) < 0.6 * abs(start - plan)
    assert abs(at[2.9] - plan) < 0.3 * abs(start - plan)


def test_a_fixed_object_stays_where_the_scene_holds_it() -> None:
    from grasplab.app.batch.protocol import build_rig
    from grasplab.app.batch.trialspec import TrialSpec

    spec = TrialSpec(object="orange", controller="pd", start="fixed", pushes=0, duration_s=2.0)
    rig, _, _ = build_rig(spec)
    start = rig.world.data.xpos[rig.world.object_body_id].copy()
    while rig.world.time_s < 2.0:
        rig.tick()
    assert rig.world.released  # the protocol let go at its time...
    moved = np.linalg.norm(rig.world.data.xpos[rig.world.object_body_id] - start)
    assert moved < 0.001  # ...but the scene still holds the object
    assert max(rig.truth.normal_n) > 0.5  # and the fingers press on it
