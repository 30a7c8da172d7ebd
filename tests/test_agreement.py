"""Whether the sim agrees with a paper: the tests' numbers against hand-worked values, the
verdict threshold, claims under a scan, `experiment agreement`, and the assumption register."""

from __future__ import annotations

import copy
import json
import math
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest
from scipy import stats

from grasplab.app.experiments import agreement, runner
from grasplab.app.experiments.assumptions import markdown, register_rows
from grasplab.app.experiments.declaring import entries
from grasplab.app.experiments.labels import human, mean_sd
from grasplab.app.experiments.spec import (
    Metric,
    catalogue,
    check_scan,
    load,
    parse,
    parse_scan,
)
from grasplab.controllers import CONTROLLERS
from grasplab.controllers.presets import PRESETS, load_presets
from grasplab.controllers.slip import SlipParams
from grasplab.core.params import ParamError, param, param_infos, register_params
from grasplab.core.register import REGISTER, assumed, declare

ROOT = Path(__file__).resolve().parents[1]


def test_fisher_p_matches_the_hypergeometric_sums_worked_by_hand() -> None:
    # Seed 000 Table 6's cup without slip control, 3 failures of 6 in the sim against the
    # paper's 83 % of 6 (5 of 6): margins 8 and 4 of 12; P(k) = C(8, k) C(4, 6 - k) / C(12, 6)
    # = 28, 224, 420, 224, 28 over 924 for k = 2..6; the two-sided p sums the k no likelier
    # than the observed k = 3: (28 + 224 + 224 + 28) / 924 = 6/11.
    assert agreement.fisher_p(3, 6, 5, 6) == pytest.approx(504 / 924, rel=1e-12)
    # The egg (tri) with slip control: 6 of 6 against 0 of 6, only the two extremes: 2/924.
    assert agreement.fisher_p(6, 6, 0, 6) == pytest.approx(2 / 924, rel=1e-12)
    # One-sided "less": the first rate lower; P(k <= 3) = (28 + 224) / 924.
    assert agreement.fisher_p(3, 6, 5, 6, "less") == pytest.approx(252 / 924, rel=1e-12)


def test_welch_p_from_summary_statistics_matches_the_formula_worked_by_hand() -> None:
    # 0.5 +- 0.1 (n 6) against 0.3 +- 0.05 (n 6): se^2 = 0.01/6 + 0.0025/6, t = 0.2 / se
    # = 4.3818, Welch-Satterthwaite df = se^4 / ((0.01/6)^2/5 + (0.0025/6)^2/5) = 7.3529.
    se2 = 0.01 / 6 + 0.0025 / 6
    t = 0.2 / math.sqrt(se2)
    df = se2**2 / ((0.01 / 6) ** 2 / 5 + (0.0025 / 6) ** 2 / 5)
    assert t == pytest.approx(4.3818, abs=1e-4)
    assert df == pytest.approx(7.3529, abs=1e-4)
    p = agreement.welch_p(0.5, 0.1, 6, 0.3, 0.05, 6)
    assert p == pytest.approx(2 * stats.t.sf(t, df), rel=1e-9)
    assert 0.002 < p < 0.004  # t tables: t = 4.38 on 7.35 df lies between p = 0.002 and 0.004
    # A paper value without an SD is taken as exact: the one-sample t-test of the trials.
    xs = [0.52, 0.55, 0.47, 0.50]
    m = Metric("e", "mean_force_error_n")
    a = agreement.cell(m, xs, (0.3, None), None)
    assert a["test"] == "welch"
    assert a["p"] == pytest.approx(stats.ttest_1samp(xs, 0.3).pvalue, rel=1e-9)
    # With the paper's SD and n (Table 7's form): the sim 2 +- 1 (n 3) against 2.5 +- 0.5
    # (n 6): se^2 = 1/3 + 0.25/6 = 0.375, t = -0.5 / sqrt(0.375) = -0.8165,
    # df = 0.375^2 / ((1/3)^2 / 2 + (0.25/6)^2 / 5) = 2.5155.
    b = agreement.cell(m, [1.0, 2.0, 3.0], (2.5, 0.5), 6)
    df = 0.375**2 / ((1 / 3) ** 2 / 2 + (0.25 / 6) ** 2 / 5)
    assert df == pytest.approx(2.5155, abs=1e-4)
    assert b["test"] == "welch" and b["paper_n"] == 6
    assert b["p"] == pytest.approx(2 * stats.t.sf(0.5 / math.sqrt(0.375), df), rel=1e-9)


def test_the_verdict_threshold_is_p_below_alpha_declared_once() -> None:
    assert agreement.ALPHA == 0.05
    assert agreement.verdict(0.0499) == "differs"
    assert agreement.verdict(0.05) == "agrees"
    assert agreement.verdict(0.55) == "agrees"
    assert agreement.verdict(None) == "untested"


def test_cells_pick_their_test_and_say_why_when_untested() -> None:
    rate = Metric("failure_pct", "failed", "percent")
    a = agreement.cell(rate, [1.0, 1.0, 1.0, 0.0, 0.0, 0.0], (83.0, None), 6)
    assert (a["test"], a["sim"], a["paper"]) == ("fisher", [3, 6], [5, 6])
    assert a["verdict"] == "agrees" and a["p"] == pytest.approx(6 / 11)
    held = Metric("held", "held", "count")
    b = agreement.cell(held, [1.0] * 20, (11.0, None), 20)  # seed 001 Table I's baseline
    assert b["test"] == "fisher" and b["verdict"] == "differs" and b["p"] < 0.002
    assert agreement.cell(rate, [1.0], (83.0, None), None)["assumed"] == (
        "the paper's n is not declared"
    )
    assert agreement.cell(Metric("e", "epsilon"), [0.1], (0.2, 0.1), 5)["verdict"] == "untested"
    none = Metric("c", "contact_cost", compare=False, why="another simulator's units")
    assert agreement.cell(none, [1.0, 2.0], (3.0, None), None)["assumed"] == (
        "another simulator's units"
    )
    assert agreement.cell(rate, [0.0], None, 6)["verdict"] == "no paper value"


def test_claims_and_scans_are_checked_where_declared() -> None:
    exp = load("seed000-table6")
    declared = copy.deepcopy(exp.declared)
    declared["claims"] = [{"name": "x", "expect": "lower", "a": {"columns": 1}, "than": 1}]
    with pytest.raises(ParamError, match=r"claims\[0\]\.expect: unknown 'lower'; allowed: less"):
        parse(declared, "t")
    declared["claims"] = [{"name": "x", "expect": "less", "a": {"columns": 7}, "than": 1}]
    with pytest.raises(ParamError, match=r"claims\[0\]\.a\.columns: 7 is out of range"):
        parse(declared, "t")
    declared["claims"] = [{"name": "x", "expect": "less", "a": {"columns": 1}}]
    with pytest.raises(ParamError, match=r"give b .* or than"):
        parse(declared, "t")
    with pytest.raises(ParamError, match=r"scan\.values: expected a list of at least two"):
        parse_scan("trial.safety_factor=1.3")
    del declared["claims"]
    declared["scan"] = [{"path": "trial.safety_factor", "values": [1.3, 99.0]}]
    with pytest.raises(ParamError, match="safety_factor: 99 is out of range"):
        parse(declared, "t")
    # A scan that changes no trial would make a claim look robust to a value it never saw.
    declared["scan"] = [{"path": "trial.slip", "values": [True, False]}]  # every column sets it
    with pytest.raises(ParamError, match=r"scan\[0\]\.path: trial\.slip changes no trial"):
        parse(declared, "t")
    closure = load("seed002-closure")  # gives its force references: no safety factor used
    with pytest.raises(ParamError, match=r"trial\.safety_factor changes no trial"):
        check_scan(closure, parse_scan("trial.safety_factor=1.3,2.0"))
    sens = load("seed000-table6-sensitivity")  # each scan's declared value is the base run's
    assert sens.scan_trial_count() == 72 * sum(len(sc.values) - 1 for sc in sens.scans)
    declared.pop("scan")
    declared["metrics"][0] = {**declared["metrics"][0], "agreement": "none"}
    with pytest.raises(ParamError, match=r"metrics\[0\]\.why: required"):
        parse(declared, "t")


# A claim that holds for one scanned value only: seed 000's law regulates the thumb at its
# reference, so with the references at 4/2/2 N the grip's peak is above 4 N; at 0.5/0.3/0.3 N
# it is the closing squeeze's (under 2 N on this hand, issue 21). "Over 3 N" lies between.
SCAN: dict[str, Any] = {
    "name": "scan-test",
    "seeds": 3,
    "trial": {"preset": "seed000", "object": "cup", "grasp": "tri", "pushes": 0},
    "rows": [{"label": "cup (tri)", "trial": {"slip": False, "duration_s": 2.5}}],
    "metrics": [{"name": "peak_force_n", "of": "peak_force_n", "label": "peak force (N)"}],
    "claims": [
        {"name": "the grip peaks over 3 N", "expect": "greater", "a": {}, "than": 3.0},
    ],
}


@pytest.fixture(scope="module")
def scanned_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[str, Any]]:
    out = tmp_path_factory.mktemp("scan")
    exp = parse(SCAN, "scan-test")
    scans = (parse_scan("trial.force_ref_n=[0.5, 0.3, 0.3],[4.0, 2.0, 2.0]"),)
    return out, runner.run(exp, out, workers=2, scans=scans)


def test_a_claim_holds_for_one_scanned_value_only(
    scanned_run: tuple[Path, dict[str, Any]],
) -> None:
    _, results = scanned_run
    (claim,) = results["claims"]
    per = {json.dumps(v["value"]): v["holds"] for v in claim["per_value"]}
    assert per == {"[0.5, 0.3, 0.3]": False, "[4.0, 2.0, 2.0]": True}
    assert claim["holds_for_every_value"] is False
    assert claim["holds_for"] == [{"path": "trial.force_ref_n", "value": [4.0, 2.0, 2.0]}]
    (sc,) = results["scans"]
    assert sc["path"] == "trial.force_ref_n" and len(sc["cells"]) == 2
    peaks = [cells[0]["metrics"]["peak_force_n"]["mean"] for cells in sc["cells"]]
    assert peaks[0] < 3.0 < 4.0 < peaks[1]
    # The cell has no paper number: the claim about it is its direction test, per value too.
    verdicts = [c[0]["metrics"]["peak_force_n"]["agreement"]["verdict"] for c in sc["cells"]]
    assert verdicts == ["differs", "agrees"]
    assert [c[0]["metrics"]["peak_force_n"]["agreement"]["test"] for c in sc["cells"]] == [
        "direction",
        "direction",
    ]


def test_a_claim_is_tested_both_ways_holds_contradicted_or_inconclusive() -> None:
    two = {
        **SCAN,
        "rows": [{"label": "a"}, {"label": "b"}],
        "claims": [
            {"name": "a under b", "expect": "less", "a": {"rows": 0}, "b": {"rows": 1}},
            {"name": "a over b", "expect": "greater", "a": {"rows": 0}, "b": {"rows": 1}},
            {"name": "a over 3", "expect": "greater", "a": {"rows": 0}, "than": 3.0},
        ],
    }
    exp = parse(two, "two")
    low = {(0, 0): {"peak_force_n": [1.0, 1.1, 0.9]}, (1, 0): {"peak_force_n": [2.0, 2.1, 1.9]}}
    under, over, above = (agreement.claim(exp, c, low) for c in exp.claims)
    assert (under["verdict"], under["holds"], under["test"]) == ("holds", True, "welch")
    assert (over["verdict"], over["holds"]) == ("contradicted", False)
    assert over["p_opposite"] == pytest.approx(under["p"])
    assert above["verdict"] == "contradicted" and above["test"] == "t (one sample)"
    # Too few and too spread to tell either way: not evidence against the paper.
    noisy = {(0, 0): {"peak_force_n": [1.0, 4.0, 2.0]}, (1, 0): {"peak_force_n": [3.0, 1.5, 2.5]}}
    under = agreement.claim(exp, exp.claims[0], noisy)
    assert under["verdict"] == "inconclusive" and under["holds"] is None
    # A deterministic protocol (seeds that change nothing): the difference is exact.
    fixed = {(0, 0): {"peak_force_n": [1.0, 1.0, 1.0]}, (1, 0): {"peak_force_n": [2.0] * 3}}
    exact = agreement.claim(exp, exp.claims[0], fixed)
    assert (exact["verdict"], exact["p"]) == ("holds", 0.0) and exact["test"].startswith("exact")
    assert agreement.claim(exp, exp.claims[1], fixed)["verdict"] == "contradicted"
    assert agreement.claim_verdict(0.2, 0.8) == "inconclusive"
    assert agreement.claim_verdict(0.01, 0.99) == "holds"
    assert agreement.claim_verdict(0.99, 0.01) == "contradicted"
    # A count over 1 a trial is not a rate: untested with the reason, not a crash.
    rate = {**two, "metrics": [{"name": "n", "of": "peak_force_n", "stat": "count"}]}
    rate["claims"] = [{"name": "fewer", "expect": "less", "a": {"rows": 0}, "b": {"rows": 1}}]
    exp = parse(rate, "rate")
    r = agreement.claim(exp, exp.claims[0], {(0, 0): {"n": [3.0]}, (1, 0): {"n": [1.0]}})
    assert r["verdict"] == "untested" and "not rates" in r["why"]


def test_experiment_agreement_lists_every_judged_cell(
    scanned_run: tuple[Path, dict[str, Any]],
) -> None:
    out, results = scanned_run
    p = subprocess.run(
        [sys.executable, "-m", "grasplab.app.cli", "experiment", "agreement", str(out), "--json"],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert p.returncode == 0, p.stderr
    d = json.loads(p.stdout)
    (cell,) = d["cells"]
    assert cell["test"] == "direction" and cell["metric"] == "peak_force_n"
    base = results["cells"][0]["metrics"]["peak_force_n"]["agreement"]
    assert (cell["verdict"], cell["p"]) == (base["verdict"], base["p"])
    assert d["agrees"] + d["differs"] + d["inconclusive"] + d["untested"] == 1
    # The scans are judged again too, from the folder's cached trials: the same verdicts.
    (claim,) = d["claims"]
    run = results["claims"][0]
    assert [v["verdict"] for v in claim["per_value"]] == [v["verdict"] for v in run["per_value"]]
    assert claim["holds_for"] == run["holds_for"]
    (sc,) = d["scans"]
    assert [v["agreement"] for v in sc["values"]] == results["scans"][0]["agreement"]
    bad = subprocess.run(
        [sys.executable, "-m", "grasplab.app.cli", "experiment", "agreement", str(out / "no")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert bad.returncode == 2 and "DIR: no folder" in bad.stderr


def test_a_register_entry_without_a_source_is_refused_at_import(tmp_path: Path) -> None:
    with pytest.raises(TypeError, match="no source"):
        declare("test.unsourced", 1.0, "m")
    module = tmp_path / "declares_badly.py"
    module.write_text(
        "from grasplab.core.register import declare\nGAP = declare('test.gap', 0.002, 'm')\n"
    )
    p = subprocess.run(
        [sys.executable, "-c", "import declares_badly"],
        cwd=tmp_path,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert p.returncode != 0 and "TypeError: register entry 'test.gap': no source" in p.stderr
    assert declare("test.sourced", 2.0, "m", assumed("a test")) == 2.0
    REGISTER.pop("test.sourced")


def test_every_law_parameter_and_preset_value_names_its_source() -> None:
    names = {e.name for e in entries()}
    for law in CONTROLLERS.values():
        for info in param_infos(law.params_type):
            assert info.source is not None, (law.name, info.name)
            assert f"{law.name}.{info.name}" in names or f"slider_pd.{info.name}" in names
    assert {f"slip.{i.name}" for i in param_infos(SlipParams)} <= names
    for preset in PRESETS.values():
        for key in list(preset.params) + [f"slip.{k}" for k in preset.slip]:
            assert f"preset.{preset.name}.{key}" in names

    @dataclass(frozen=True)
    class Unsourced:
        gain: float = param(1.0, lo=0.0, hi=2.0, unit="", doc="a gain")

    with pytest.raises(TypeError, match=r"Unsourced.gain: no source"):
        register_params("test-law", Unsourced)
    toml = 'x = {law = "pd", source = "s", description = "d", params = {kp_n_per_m = 1.0}}\n'
    with pytest.raises(TypeError, match=r"preset x: no source for kp_n_per_m"):
        load_presets(toml)
    toml_bad = toml.replace("}}", '}, sources = {kp_n_per_m = "guessed: why"}}')
    with pytest.raises(TypeError, match=r"does not start with one of 'paper:'"):
        load_presets(toml_bad)


def test_a_trial_rests_on_its_presets_value_or_else_its_laws_default() -> None:
    by = {r["name"]: r for r in register_rows()}
    # The published seed 000 gain, not the lab's own, is what Table 6 runs.
    assert "seed000-table6" in by["preset.seed000.kfp_m_per_n"]["experiments"]
    assert "seed000-table6" not in by["parallel.kfp_m_per_n"]["experiments"]
    # Seed 001 prints no gains: its experiments run the hierarchical law's hand-set ones.
    assert by["hierarchical.kfp_m_per_n"]["source"] == "assumed"
    assert "seed001-table1" in by["hierarchical.kfp_m_per_n"]["experiments"]
    # Slip prevention's values only where slip prevention runs: not in the seed 003 figures.
    assert "seed003-fig6" not in by["slip.rate_mps"]["experiments"]
    assert "seed000-table6" in by["slip.rate_mps"]["experiments"]
    # Table 3 and the learning rollouts preshape with the PD alone ("not including the force
    # control"): they rest on seed000-pd's gains, not on the parallel law's.
    assert "seed000-table3" not in by["preset.seed000.kfp_m_per_n"]["experiments"]
    assert "seed000-table3" in by["preset.seed000-pd.kp_n_per_m"]["experiments"]
    assert "seed000-table2" in by["preset.seed000-pd.kp_n_per_m"]["experiments"]
    assert "seed000-table3" in by["pd.closure_offset_m"]["experiments"]  # its PD rows
    assert "seed000-table6" in by["preset.seed000.closure_offset_m"]["experiments"]
    # seed002-closure sets the closure ratio itself in every trial: not the preset's value.
    assert "seed002-table1" in by["preset.seed002.closure_ratio"]["experiments"]
    assert "seed002-closure" not in by["preset.seed002.closure_ratio"]["experiments"]


def test_every_unstated_value_the_experiments_use_has_a_source_and_users() -> None:
    rows = register_rows()
    names = {r["name"] for r in rows}
    for needed in (
        "trial.safety_factor",
        "trial.direction",
        "trial.friction_scale",
        "probe.start_gap",
        "probe.contact_timeconst",
        "hand.pulley_r1",
        "hand.pulley_r2",
        "hand.tendon_stiffness",
        "hand.wrist_axis",
        "cpg.theta_full_range",
        "learning.rollout_length",
        "seed003.fold_line",
        "seed002-table1.grid_origin",
        "object.egg.friction",
        "object.cup.mass_kg",
    ):
        assert needed in names, needed
    for r in rows:
        assert r["source"] in ("paper", "assumed", "calibrated") and r["why"].strip(), r
    by = {r["name"]: r for r in rows}
    assert set(by["probe.start_gap"]["experiments"]) == {
        "seed000-force-gains",
        "seed000-table6",
        "seed000-table6-sensitivity",
    }
    # The arm's stiffness where a probe pushes, not where none does.
    assert "seed000-table6" in by["probe.stiffness"]["experiments"]
    assert "seed000-table3" not in by["probe.stiffness"]["experiments"]
    assert "seed001-table1" in by["hand.wrist_axis"]["experiments"]
    # The safety factor makes the default references: not used where a trial gives its own,
    # used by the learning rollouts, which take the defaults.
    assert "seed002-table1" not in by["trial.safety_factor"]["experiments"]
    assert "seed000-table2" in by["trial.safety_factor"]["experiments"]
    assert {"seed000-table2", "seed000-table3", "seed000-table4"} <= set(
        by["cpg.theta_full_range"]["experiments"]
    )
    # The cup's wall where the cup is grasped (Table 3), not where it is not (seed 001).
    assert "seed000-table3" in by["object.cup.wall_stiffness"]["experiments"]
    assert "seed001-fig10" not in by["object.cup.wall_stiffness"]["experiments"]


def test_the_readme_tables_come_from_the_register() -> None:
    readme = (ROOT / "README.md").read_text()
    assert markdown(register_rows()) in readme, (
        "README's table of unstated values differs from the register: "
        "paste `grasplab assumptions --markdown`"
    )
    by = {r["name"]: r["value"] for r in register_rows()}
    r1, r2 = by["hand.pulley_r1"] * 1000, by["hand.pulley_r2"] * 1000
    assert f"r1 = {r1:g} mm (MCP), r2 = {r2:g} mm (PIP)" in readme
    assert f"{by['hand.slider_travel'] * 1000:g} mm travel" in readme
    assert f"{by['hand.tendon_stiffness'] / 1000:g} kN/m series spring" in readme


def test_the_sensitivity_experiments_scan_the_registers_ranges() -> None:
    by = {r["name"]: r for r in register_rows()}
    for name in ("seed000-table6-sensitivity", "seed001-table1-sensitivity"):
        assert name in catalogue()
        exp = load(name)
        paths = {s.path for s in exp.scans}
        assert {"trial.safety_factor", "trial.friction_scale"} <= paths
        for s, d in zip(exp.scans, exp.declared["scan"], strict=True):
            entry = REGISTER[d["register"]]  # each scan's range is its register entry's
            assert s.values == entry.scan and entry.value in s.values
            assert by[d["register"]]["source"] == "assumed"
    seed000 = {s.path for s in load("seed000-table6-sensitivity").scans}
    assert {"trial.direction", "trial.probe_stiffness_n_per_m"} <= seed000


def test_reports_write_numbers_and_names_for_readers() -> None:
    assert mean_sd(160.0, 220.4) == "160 +- 220"
    assert mean_sd(0.3912, 0.052) == "0.391 +- 0.052"
    assert mean_sd(2.7, 0.1) == "2.70 +- 0.10"
    assert human("force_thumb_n") == "thumb force (N)"
    assert human("force_ref_index_n") == "index force reference (N)"
    assert human("pos_thumb_aa") == "thumb A/A angle (rad)"


def test_a_calibration_chooses_declared_calibrated_values_and_counts_as_no_agreement() -> None:
    exp = load("seed000-force-gains")
    assert exp.calibrates == ("preset.seed000.kfi_m_per_ns", "preset.seed000.integral_on_slip")
    declared = copy.deepcopy(exp.declared)
    declared["calibrates"] = ["preset.seed000.kp_n_per_m"]  # the paper's: nothing to choose
    with pytest.raises(ParamError, match=r"calibrates: 'preset.seed000.kp_n_per_m' is declared"):
        parse(declared, "t")
    declared["calibrates"] = ["hand.no_such_value"]
    with pytest.raises(ParamError, match=r"calibrates: 'hand.no_such_value' is not a register"):
        parse(declared, "t")
    # Criteria met or not, a calibration's cells take no claim's direction: its numbers chose
    # the value, so they cannot also agree with the paper.
    values = {
        (i, j): {m.name: [float(i + j + k) for k in range(5)] for m in exp.metrics}
        for i in range(len(exp.rows))
        for j in range(len(exp.columns))
    }
    cells, claims = agreement.evaluate(exp, values)
    assert claims and all(c["calibration"] for c in claims)
    verdicts = {a["verdict"] for row in cells.values() for a in row.values()}
    assert verdicts == {"no paper value"}
    # The same claims in an experiment that calibrates nothing are directions of cells.
    plain = parse({k: v for k, v in exp.declared.items() if k != "calibrates"}, "t")
    cells, claims = agreement.evaluate(plain, values)
    assert not any(c.get("calibration") for c in claims)
    assert any(a["test"] == "direction" for row in cells.values() for a in row.values())
