"""Gains that span decades: a log slider with a number field, and every published preset value
reachable exactly through the dashboard's controls (app.viewer.inputs)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import pytest
import viser

from grasplab.app.viewer.inputs import (
    LogInput,
    linear_step,
    log_position,
    log_value,
    number_reaches,
    param_input,
    slider_reaches,
)
from grasplab.controllers import CONTROLLERS
from grasplab.controllers.parallel import ParallelParams
from grasplab.controllers.presets import PRESETS
from grasplab.controllers.slip import SlipParams
from grasplab.core.params import ParamInfo, param, param_infos
from tests.conftest import free_port


def _info(cls: type, name: str) -> ParamInfo:
    return next(i for i in param_infos(cls) if i.name == name)


def _preset_numbers() -> list[tuple[str, ParamInfo, float]]:
    out = []
    for p in PRESETS.values():
        for cls, values in ((CONTROLLERS[p.law].params_type, p.params), (SlipParams, p.slip)):
            infos = {i.name: i for i in param_infos(cls)}
            for name, v in values.items():
                if infos[name].kind == "number":
                    out.append((f"{p.name}.{name}", infos[name], float(v)))  # type: ignore[arg-type]
    return out


def test_every_published_preset_value_can_be_set_exactly_from_its_control() -> None:
    cases = _preset_numbers()
    assert any(info.log_scale for _, info, _ in cases)  # the walk meets both kinds
    missed = [
        (where, v)
        for where, info, v in cases
        if not (number_reaches(info, v) if info.log_scale else slider_reaches(info, v))
    ]
    assert missed == []


def test_the_force_loop_gains_are_on_a_log_scale_from_their_floor() -> None:
    for name in ("kfp_m_per_n", "kfi_m_per_ns"):
        info = _info(ParallelParams, name)
        assert info.log_scale and info.min == 0.0 and info.log_floor == 1e-6
    kfi = _info(ParallelParams, "kfi_m_per_ns")
    # 1e-5 (seed 000's k_fi = 1,000 x 1e-8) lay between the old linear slider's steps of 2e-4.
    assert not slider_reaches(kfi, 1e-5) and number_reaches(kfi, 1e-5)
    assert number_reaches(kfi, 0.0)  # 0 through the number field, below the slider's floor


def test_a_range_over_two_decades_from_above_zero_is_log_by_rule() -> None:
    @dataclass(frozen=True)
    class Spec:
        wide: float = param(1.0, lo=0.01, hi=100.0, unit="N", doc="four decades")
        narrow: float = param(1.0, lo=0.5, hi=40.0, unit="N", doc="under two decades")
        floored: float = param(0.0, lo=0.0, hi=1.0, unit="N", doc="declared", log_floor=1e-4)

    wide, narrow, floored = param_infos(Spec)
    assert (wide.log_scale, wide.log_floor) == (True, 0.01)
    assert not narrow.log_scale
    assert (floored.log_scale, floored.log_floor) == (True, 1e-4)
    with pytest.raises(ValueError, match="log_floor"):
        param(0.0, lo=0.0, hi=1.0, unit="N", doc="floor above the range", log_floor=2.0)


def test_log_slider_positions_and_values() -> None:
    kfi = _info(ParallelParams, "kfi_m_per_ns")
    assert log_position(kfi, 1e-5) == -5.0
    assert log_position(kfi, 0.0) == -6.0  # 0 sits at the floor's end
    assert log_value(kfi, -5.0) == 1e-5
    assert log_value(kfi, math.log10(0.02)) == 0.02
    assert log_value(kfi, -1.3) == 0.0501  # three significant digits
    assert log_value(kfi, -6.0) == 1e-6 and log_value(kfi, 0.0) == 0.2  # within the scale


def test_linear_steps_put_round_values_on_the_grid() -> None:
    offset = _info(ParallelParams, "closure_offset_m")  # -5 to 10 mm
    assert linear_step(offset) == 1e-5
    assert slider_reaches(offset, 0.0) and slider_reaches(offset, 0.0025)
    assert not slider_reaches(offset, 1.5e-6)


def test_the_log_control_is_a_slider_and_a_number_field_kept_together() -> None:
    server = viser.ViserServer(host="127.0.0.1", port=free_port(), verbose=False)
    try:
        kfi = _info(ParallelParams, "kfi_m_per_ns")
        control = param_input(server.gui, kfi, 0.02)
        assert isinstance(control, LogInput)
        assert control.number.label == kfi.title and control.value == 0.02
        assert (control.slider.min, control.slider.max) == (-6.0, math.log10(0.2))
        assert control.number.precision >= 7  # the field keeps 1e-5's digits when typed
        control.value = 1e-5  # what sync_settings does with the engine's value
        assert control.value == 1e-5 and control.slider.value == -5.0
        control.disabled = True
        assert control.slider.disabled and control.number.disabled
        linear = param_input(server.gui, _info(ParallelParams, "kd_ns_per_m"), 1000.0)
        assert isinstance(linear, viser.GuiSliderHandle)
    finally:
        server.stop()
