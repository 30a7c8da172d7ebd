"""Named law configurations: seed 000's published law exactly, every preset valid, selectable."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys

import pytest

from grasplab.app.batch.paramitems import parse_params
from grasplab.app.batch.trial import run_trial
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.controllers import CONTROLLERS
from grasplab.controllers.parallel import ParallelParams
from grasplab.controllers.presets import (
    PRESETS,
    SEED000_FORCE_GAIN_UNIT,
    SEED000_SAMPLE_HZ,
    get_preset,
)
from grasplab.core.params import ParamError


def test_seed000_preset_is_the_published_law() -> None:
    p = get_preset("seed000")
    assert p.law == "parallel"
    law: ParallelParams = p.law_params(ParallelParams)
    # Seed 000, "Experimental setup": k_p = 210,000, k_d = 1,000, k_fi = 1,000, k_fp = 50,000.
    assert law.kp_n_per_m == 210_000.0
    assert law.kd_ns_per_m == 1_000.0
    assert law.kfp_m_per_n == pytest.approx(50_000 * SEED000_FORCE_GAIN_UNIT)
    # k_fi summed per 2 kHz sample (the calibration seed000-force-gains chose).
    assert law.kfi_m_per_ns == pytest.approx(1_000 * SEED000_FORCE_GAIN_UNIT * SEED000_SAMPLE_HZ)
    assert law.kfi_m_per_ns / law.kfp_m_per_n == pytest.approx(1_000 / 50_000 * 2_000)
    # x_ds is the high level's positions (eq. 10): no a-priori squeeze; eq. 8 bounds nothing
    # but the slider's travel.
    assert law.closure_offset_m == 0.0 and law.grip_squeeze == 0.0
    assert law.xfs_max_m == pytest.approx(0.025)
    # Eq. 8 per finger, no dead band; the integral held once a slip has been answered (the
    # calibration seed000-force-gains chose it on Fig. 10(c)).
    assert law.integral_common == 0.0
    assert law.integral_deadband_n == 0.0
    assert law.integral_on_slip == "hold"
    # Slip computed on the index FSR, e_s on the index drive alone.
    slip = p.slip_params()
    assert slip.watch == "index" and slip.drives == "index"


@pytest.mark.parametrize("name", list(PRESETS))
def test_every_preset_is_valid_for_its_law(name: str) -> None:
    p = PRESETS[name]
    assert p.law in CONTROLLERS
    assert p.source and len(p.description) > 30
    p.law_params(CONTROLLERS[p.law].params_type)  # raises ParamError on a bad entry
    p.slip_params()


def test_a_trial_runs_the_preset_and_param_overrides_it() -> None:
    law, slip = parse_params("parallel", ["kd_ns_per_m=900", "slip.rate_mps=0.01"])
    spec = TrialSpec(
        object="highlighter",
        grasp="bi",
        preset="seed000",
        pushes=0,
        duration_s=1.2,
        controller_params=law,
        slip_params=slip,
    )
    assert spec.law == "parallel"
    params = spec.law_params()
    assert params.kd_ns_per_m == 900.0 and params.kp_n_per_m == 210_000.0
    assert spec.detector_params().rate_mps == 0.01 and spec.detector_params().watch == "index"
    d = run_trial(spec).to_dict()
    assert d["spec"]["controller"] == "parallel" and d["spec"]["preset"] == "seed000"
    with pytest.raises(ParamError, match="preset: unknown 'nope'; allowed: seed000"):
        TrialSpec(preset="nope").validate()


def test_grasplab_presets_lists_name_law_source_and_description() -> None:
    p = subprocess.run(
        [sys.executable, "-m", "grasplab.app.cli", "presets", "--json"],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert p.returncode == 0, p.stderr
    listed = {d["name"]: d for d in json.loads(p.stdout)}
    assert set(listed) == set(PRESETS)
    assert listed["seed000"]["law"] == "parallel"
    assert listed["seed000"]["source"].startswith("seed 000")
    text = subprocess.run(
        [sys.executable, "-m", "grasplab.app.cli", "presets"],
        capture_output=True,
        text=True,
        timeout=60,
    ).stdout
    assert "seed001-baseline" in text and "threshold" in text


def test_the_published_force_loop_reaches_its_references_at_rest() -> None:
    """Seed 000's law holding the cup, no push, no variability: eq. 8's PI loop removes
    the force error (the paper's Table 7 cup cell is 0.15 N with two pushes), to within the
    FSR's 0.2 N discrimination threshold, with x_ds at the planned positions."""
    spec = TrialSpec(object="cup", grasp="tri", preset="seed000", slip=False, pushes=0)
    spec = dataclasses.replace(spec, variability="none")
    m = run_trial(spec).metrics
    assert m.outcome == "held", m.failure_reason
    assert m.mean_force_error_n < 0.2
    # The same hold with the integral read per second cannot close the gap to the references.
    slow = dataclasses.replace(spec, controller_params={"kfi_m_per_ns": 1e-5})
    assert run_trial(slow).metrics.outcome == "dropped"
