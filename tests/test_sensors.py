"""FSR calibration (seed 000 eq. 11, Table 1), drive friction (seed 003 eq. 19), encoder."""

from __future__ import annotations

import math

import pytest

from grasplab.sim.drive import assist_force, encoder_counts, friction_force
from grasplab.sim.sensors import TABLE1, FsrParams


@pytest.mark.parametrize("finger", [0, 1, 2])
@pytest.mark.parametrize("force", [0.2, 0.5, 1.0, 3.0, 8.0, 19.0])
def test_fsr_round_trip_recovers_the_force(finger: int, force: float) -> None:
    cal = TABLE1[finger]
    assert cal.force(cal.voltage(force)) == pytest.approx(force, rel=1e-9)


def test_fsr_eq11_by_hand_and_table1_sensitivity() -> None:
    thumb = TABLE1[0]
    # V = 4955 / (1500 + 10^(1.028 log10 1 + 2.766)) + 0.652 = 4955 / 2083.2 + 0.652.
    assert thumb.voltage(1.0) == pytest.approx(4955 / (1500 + 10**2.766) + 0.652)
    # Mean slope over the calibration range 0.2-8 N against Table 1's S_m.
    sens = [(c.voltage(0.2) - c.voltage(8.0)) / 7.8 for c in TABLE1]
    for s, table in zip(sens, (0.31, 0.35, 0.27), strict=True):
        assert s == pytest.approx(table, abs=0.035)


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


def test_encoder_counts_span_0_to_255() -> None:
    assert encoder_counts(0.0, 0.025) == 0
    assert encoder_counts(0.025, 0.025) == 255
    assert encoder_counts(0.0125, 0.025) == 128
    assert encoder_counts(0.03, 0.025) == 255
