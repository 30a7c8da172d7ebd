"""Seed 000 Table 7's metrics as the paper defines them, on hand-made ticks."""

from __future__ import annotations

import pytest

from grasplab.core.signals import Command, Observation
from grasplab.sim.metrics import MetricsRecorder
from grasplab.sim.truth import Truth

TRUTH = Truth(
    normal_n=(1.0, 0.5, 0.5),
    tangential_n=(0.1, 0.1, 0.1),
    slip_speed_mps=(0.0, 0.0, 0.0),
    tip_contact=(True, True, True),
    finger_contact=(True, True, True, False, False),
    palm_contact=False,
    floor_contact=False,
    object_pos_palm_m=(0.05, 0.02, -0.08),
)


def test_position_error_is_over_the_sliders_and_thumb_aa_on_its_own() -> None:
    rec = MetricsRecorder(("thumb", "index", "middle"), None, 0.0005)
    obs, cmd = Observation(), Command()
    obs.drive_active[:] = [True, True, True, True, False]
    obs.sensed_active[:] = [True, True, True]
    # x_ds of eq. 10 against the sliders: errors 1, 2 and 3 mm; thumb A/A 0.1 rad off.
    obs.drive_ref[:] = [0.010, 0.010, 0.004, 0.30, 0.0]
    obs.drive_pos[:] = [0.011, 0.012, 0.001, 0.20, 0.0]
    # The inner loop's target is 0.5 mm past each slider.
    cmd.drive_target[:] = [0.0115, 0.0125, 0.0015, 0.20, 0.0]
    obs.force_ref_n[:] = [1.0, 0.5, 0.5]
    obs.force_n[:] = [0.7, 0.6, 0.5]  # errors 0.3, 0.1, 0 N
    obs.slip_force_n[:] = [2.0, 2.0, 2.0]  # slip prevention's raise is not the desired force
    for _ in range(10):
        rec.update(0.0, TRUTH.sensordata(), obs, cmd, held=True)
    m = rec.finish()
    assert m.mean_position_error_m == pytest.approx(0.002)  # (1 + 2 + 3) / 3 mm
    assert m.mean_thumb_aa_error_rad == pytest.approx(0.1)
    assert m.mean_tracking_error_m == pytest.approx(0.0005)
    assert m.mean_force_error_n == pytest.approx(0.4 / 3)
    # Ring and little (inactive) and the closing phase do not count.
    rec2 = MetricsRecorder(("thumb", "index", "middle"), None, 0.0005)
    rec2.update(0.0, TRUTH.sensordata(), obs, cmd, held=False)
    assert rec2.finish().mean_position_error_m == 0.0
