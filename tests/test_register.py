"""The assumption register (core.register): every unstated value has a source and the
experiments that rest on it, the README's tables come from it, the sensitivity experiments
scan its ranges, and a calibration chooses only values declared calibrated."""

from __future__ import annotations

import copy
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

from grasplab.app.experiments import agreement
from grasplab.app.experiments.assumptions import markdown, register_rows
from grasplab.app.experiments.declaring import entries
from grasplab.app.experiments.spec import catalogue, load, parse
from grasplab.controllers import CONTROLLERS
from grasplab.controllers.presets import PRESETS, load_presets
from grasplab.controllers.slip import SlipParams
from grasplab.core.params import ParamError, param, param_infos, register_params
from grasplab.core.register import REGISTER, assumed, declare

ROOT = Path(__file__).resolve().parents[1]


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


def test_a_calibration_chooses_declared_calibrated_values_and_counts_as_no_agreement() -> None:
    exp = load("seed000-force-gains")
    assert exp.calibrates == ("preset.seed000.kfi_m_per_ns", "preset.seed000.integral_on_slip")
    declared = copy.deepcopy(exp.declared)
    declared["calibrates"] = ["preset.seed000.kp_n_per_m"]  # the paper's: nothing to choose
    with pytest.raises(ParamError, match=r"\[0\]: 'preset.seed000.kp_n_per_m' is declared paper"):
        parse(declared, "t")
    declared["calibrates"] = ["hand.no_such_value"]
    with pytest.raises(ParamError, match=r"\[0\]: 'hand.no_such_value' is not a register"):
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
