"""GUI controls generated from parameter specs: the control a spec's kind asks for, with the
human label, unit and paper symbol as its caption, and the value back in the spec's type."""

from __future__ import annotations

from typing import Any

import viser

from grasplab.core.params import ParamInfo, ParamValue, param_infos

Handle = Any  # a viser GUI input handle


def param_input(gui: viser.GuiApi, info: ParamInfo, value: ParamValue) -> Handle:
    """A slider for a number or an integer, a dropdown for a choice, a checkbox for a switch,
    three number fields for a vector; the caption is the spec's title ("position gain k_p
    (N/m)")."""
    label, hint = info.title, info.doc
    if info.kind == "choice":
        return gui.add_dropdown(label, info.choices, initial_value=str(value), hint=hint)
    if info.kind == "switch":
        return gui.add_checkbox(label, bool(value), hint=hint)
    if info.kind == "integer":
        lo, hi = int(info.min), int(info.max)
        return gui.add_slider(label, lo, hi, 1, int(value), hint=hint)  # type: ignore[arg-type]
    if info.kind == "vector":
        x, y, z = (float(v) for v in value)  # type: ignore[union-attr]
        lo3, hi3 = (info.min,) * 3, (info.max,) * 3
        return gui.add_vector3(label, (x, y, z), min=lo3, max=hi3, hint=hint)
    step = (info.max - info.min) / 1000.0
    return gui.add_slider(label, info.min, info.max, step, float(value), hint=hint)  # type: ignore[arg-type]


def spec_input(gui: viser.GuiApi, cls: type, name: str, value: ParamValue) -> Handle:
    """The control of one field of a spec'd dataclass, by name."""
    info = next(i for i in param_infos(cls) if i.name == name)
    return param_input(gui, info, value)


def coerce(info: ParamInfo, v: Any) -> ParamValue:
    """A control's value in its parameter's own type."""
    if info.kind == "choice":
        return str(v)
    if info.kind == "switch":
        return bool(v)
    if info.kind == "integer":
        return int(v)
    if info.kind == "vector":
        return tuple(float(x) for x in v)
    return float(v)
