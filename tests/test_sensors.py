"""FSR calibration (seed 000 eq. 11, Table 1), drive friction (seed 003 eq. 19), encoder."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from grasplab.app.rig import SENSED as SENSED_TIPS
from grasplab.sim.drive import assist_force, encoder_counts, encoder_reading, friction_force
from grasplab.sim.sensors import (
    BRIDGE_RESISTANCE_OHM,
    TABLE1,
    TABLE1_SENSITIVITY_V_PER_N,
    FsrParams,
    fit_bridge_resistance,
)


@pytest.mark.parametrize("finger", [0, 1, 2])
@pytest.mark.parametrize("force", [0.2, 0.5, 1.0, 3.0, 8.0, 19.0])
def test_fsr_round_trip_recovers_the_force(finger: int, force: float) -> None:
    cal = TABLE1[finger]
    assert cal.force(cal.voltage(force)) == pytest.approx(force, rel=1e-9)


def test_fsr_eq11_by_hand() -> None:
    thumb = TABLE1[0]
    # V = 4955 / (1513 + 10^(1.028 log10 1 + 2.766)) + 0.652 = 4955 / 2096.2 + 0.652.
    assert thumb.r_w_ohm == 1513.0
    assert thumb.voltage(1.0) == pytest.approx(4955 / (1513 + 10**2.766) + 0.652)
    # Unloaded: c / R_w - d.
    assert thumb.voltage(0.0) == pytest.approx(4955 / 1513 + 0.652)


def test_fsr_sensitivities_rank_as_in_table1() -> None:
    # Table 1: index 0.35 > thumb 0.31 > middle 0.27 V/N; eq. 11's constants carry that.
    thumb, index, middle = (c.sensitivity() for c in TABLE1)
    assert index > thumb > middle


def test_fsr_sensitivities_match_table1_to_its_printed_digits() -> None:
    """S_m read as the paper defines it, (V(0) - V(8 N)) / 8 N, with the calibrated R_w:
    Table 1's 0.31, 0.35 and 0.27 V/N, each to the printed digit."""
    for c, table in zip(TABLE1, TABLE1_SENSITIVITY_V_PER_N, strict=True):
        assert round(c.sensitivity(), 2) == table


def test_the_shipped_bridge_resistance_is_the_fit_to_table1() -> None:
    r_w, sens = fit_bridge_resistance()
    assert r_w == pytest.approx(BRIDGE_RESISTANCE_OHM, abs=0.5)  # shipped to the ohm
    # A wrong R_w is visible in the sensitivities: 10 % off moves them out of Table 1's digits.
    off = [dataclasses.replace(c, r_w_ohm=1.1 * r_w).sensitivity() for c in TABLE1]
    assert any(round(s, 2) != t for s, t in zip(off, TABLE1_SENSITIVITY_V_PER_N, strict=True))
    assert [round(s, 2) for s in sens] == list(TABLE1_SENSITIVITY_V_PER_N)


def test_fsr_threshold_and_range() -> None:
    fsr = FsrParams(noise_v=0.0)
    assert fsr.read(1, 0.15, 0.0) == 0.0
    assert fsr.read(1, 0.5, 0.0) == pytest.approx(0.5)
    assert fsr.read(1, 35.0, 0.0) == pytest.approx(20.0)


def test_drive_friction_is_seed003_eq19() -> None:
    ts, tc, a = 60.0, 40.0, 40.0
    assert friction_force(ts, tc, a, 0.01) == pytest.approx(40 + 20 * math.exp(-0.4))
    assert friction_force(ts, tc, a, -0.01) == pytest.approx(-(40 + 20 * math.exp(-0.4)))
    # frictionloss T_s minus the assist leaves eq. 19 while moving.
    assert ts - assist_force(ts, tc, a, 0.05) == pytest.approx(friction_force(ts, tc, a, 0.05))


def test_encoder_counts_span_0_to_255_and_clamp() -> None:
    assert encoder_counts(0.0, 0.025) == 0
    assert encoder_counts(0.025, 0.025) == 255
    assert encoder_counts(0.0125, 0.025) == 128
    assert encoder_counts(0.03, 0.025) == 255
    assert encoder_counts(-0.001, 0.025) == 0
    assert encoder_reading(0.0125, 0.0, 0.025) == pytest.approx(128 * 0.025 / 255)
    assert encoder_reading(0.03, 0.0, 0.025) == 0.025  # past the end: the end
    assert encoder_reading(-0.5, -0.2, 1.0) == -0.2


def test_the_world_reads_its_drives_through_the_encoder() -> None:
    """Every reading the laws see lies on the 8-bit grid of its drive's range."""
    from grasplab.core.signals import Observation
    from grasplab.sim.scene import SceneConfig
    from grasplab.sim.world import World

    w = World.build(SceneConfig("cup", "tri"))
    obs = Observation()
    for _ in range(40):
        w.step()
    w.sense(obs)
    lo, hi = obs.drive_min, obs.drive_max
    counts = (obs.drive_pos - lo) / (hi - lo) * 255
    assert np.allclose(counts, np.round(counts), atol=1e-9)
    assert bool(np.all(counts >= 0)) and bool(np.all(counts <= 255))


def test_grasplab_calibrate_fits_again_and_says_the_shipped_value_is_the_fit() -> None:
    import json
    import subprocess
    import sys

    out = subprocess.run(
        [sys.executable, "-m", "grasplab.app.cli", "calibrate", "--json"],
        capture_output=True,
        text=True,
        check=True,
    )
    report = json.loads(out.stdout)
    fits = {f["name"]: f for f in report["fits"]}
    assert all(f["same"] is True for f in fits.values()), fits
    assert set(fits) >= {"hand.pulley_r1", "hand.tendon_slack", "cpg.theta_full_range"}
    fsr = fits["fsr.bridge_resistance"]
    assert [round(r["paper"], 2) for r in fsr["residuals"]] == list(TABLE1_SENSITIVITY_V_PER_N)
    chosen = {c["name"]: c["experiment"] for c in report["by_experiment"]}
    assert chosen["preset.seed000.kfi_m_per_ns"] == "seed000-force-gains"
    # The drives' settling, checked against seed 000's "around 0.5 s" (a check, not a fit):
    # each flexion drive's time on the cup, every one after the closing began.
    checks = {c["name"]: c for c in report["checks"]}
    settle = checks["drives.settling"]
    assert settle["paper"] == 0.5
    times = [r["sim"] for r in settle["residuals"]]
    assert len(times) == 3 and all(0.05 < t < 1.0 for t in times)
    assert settle["agrees"] == (abs(settle["sim"] - 0.5) <= 0.25)
    # The drives' force limit (hand.motor_force_max, calibrated to it): no sensed fingertip's
    # stall force on the sturdy objects passes the FSR's 20 N range, and every fingertip
    # presses (the drives do pull at their limit).
    stall = checks["drives.stall_force"]
    forces = [r["sim"] for r in stall["residuals"]]
    assert stall["paper"] == 20.0 and len(forces) == 9
    assert stall["agrees"] and max(forces) <= 20.0 and min(forces) > 1.0


def test_table1_fit_reads_back_eq11_and_a_sensor_reading_low() -> None:
    """seed000-table1's fit (app.experiments.values): a sensor that reads the true force
    gives eq. 11's own S_m and no scatter; one that reads a contact's load at half (the
    contact half off the FSR's disc) gives a lower S_m; noise shows as the RMSE."""
    from grasplab.app.experiments.values import series_values

    t = np.arange(0.0, 6.0, 5e-4)
    true = 4.0 + 3.5 * np.sin(2.0 * np.pi * t / 2.0)
    half = np.where(t > 3.0, 0.5 * true, true)
    series = {"time_s": t}
    for f, sensed in zip(("thumb", "index", "middle"), (true, half, true), strict=True):
        series[f"true_normal_{f}_n"] = true
        series[f"force_{f}_n"] = sensed
    result = {"release_s": 3.0}
    names = [f"fsr_{v}_{f}" for v in ("sensitivity", "fit_rmse") for f in SENSED_TIPS]
    values = series_values(names, series, result)
    s_m = [values[f"fsr_sensitivity_{f}"] for f in SENSED_TIPS]
    rmse = [values[f"fsr_fit_rmse_{f}"] for f in SENSED_TIPS]
    assert s_m[0] == pytest.approx(TABLE1[0].sensitivity(), rel=1e-9)
    assert s_m[2] == pytest.approx(TABLE1[2].sensitivity(), rel=1e-9)
    assert rmse[0] < 1e-9 and rmse[2] < 1e-9
    assert s_m[1] < 0.8 * TABLE1[1].sensitivity()
    noisy = {**series, "force_thumb_n": true + np.random.default_rng(0).normal(0, 0.1, t.size)}
    assert series_values(["fsr_fit_rmse_thumb"], noisy, result)["fsr_fit_rmse_thumb"] > 0.01


def test_the_fsrs_read_as_table1_says_in_a_light_grasp() -> None:
    """The sensor through its cap in a grasp (seed000-table1's first row, shortened): the 8 cm
    cylinder held fixed, references a sine of 0.2-3.8 N, the placement varied: each sensed
    pad's S_m, fitted against the contact's true normal force, is eq. 11's within 2 %."""
    from grasplab.app.batch.trial import run_trial
    from grasplab.app.batch.trialspec import TrialSpec
    from grasplab.app.experiments.values import series_values

    spec = TrialSpec(
        object="cylinder80",
        preset="seed000",
        start="fixed",
        pushes=0,
        seed=3,
        force_ref_n=(2.0, 2.0, 2.0),
        force_profile="sine",
        force_sine_amplitude=0.9,
        force_sine_period_s=2.0,
        force_profile_at_s=2.5,
        duration_s=5.0,
    )
    r = run_trial(spec, record=True)
    assert r.series is not None and r.metrics.outcome == "held"
    names = [f"fsr_sensitivity_{f}" for f in SENSED_TIPS]
    s_m = series_values(names, r.series, r.to_dict())
    for i, name in enumerate(names):
        assert s_m[name] == pytest.approx(TABLE1[i].sensitivity(), rel=0.02), name
