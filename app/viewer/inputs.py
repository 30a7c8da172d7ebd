"""GUI controls generated from parameter specs: the control a spec's kind asks for, with the
human label, unit and paper symbol as its caption, and the value back in the spec's type."""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import viser

from grasplab.core.params import ParamInfo, ParamValue, param_infos

Handle = Any  # a viser GUI input handle

LINEAR_STEPS = 1000  # a linear slider's steps over its range, at least
LOG_STEP = 0.01  # a log slider's step, in decades (2.3 % of the value)
LOG_DIGITS = 3  # significant digits of a value chosen on a log slider
NUMBER_DIGITS = 7  # decimals a number field takes (viser's precision stops at 7)


def param_input(gui: viser.GuiApi, info: ParamInfo, value: ParamValue) -> Handle:
    """A slider for a number or an integer (a log slider and a number field for a number on
    a log scale: LogInput), a dropdown for a choice, a checkbox for a switch, three number
    fields for a vector; the caption is the spec's title ("position gain k_p (N/m)")."""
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
    if info.log_scale:
        return LogInput(gui, info, float(value))  # type: ignore[arg-type]
    step = linear_step(info)
    return gui.add_slider(label, info.min, info.max, step, float(value), hint=hint)  # type: ignore[arg-type]


def linear_step(info: ParamInfo) -> float:
    """A linear slider's step: the power of ten at or below a thousandth of the range, so
    that round values (0, the presets' gains) lie on the slider's grid."""
    return float(10.0 ** math.floor(math.log10((info.max - info.min) / LINEAR_STEPS)))


def slider_reaches(info: ParamInfo, value: float) -> bool:
    """Whether a linear slider's grid (min + k step, shown to the step's decimals) holds
    value exactly."""
    step = linear_step(info)
    digits = max(0, -math.floor(math.log10(step)))
    k = round((value - info.min) / step)
    return round(info.min + k * step, digits) == value


def number_reaches(info: ParamInfo, value: float) -> bool:
    """Whether a log control's number field takes value exactly: in range, with no more
    decimals than the field takes."""
    return info.min <= value <= info.max and round(value, NUMBER_DIGITS) == value


def log_position(info: ParamInfo, value: float) -> float:
    """Where value sits on a log slider: log10 of it, clamped to [log_floor, max]."""
    return math.log10(min(max(value, info.log_floor), info.max))


def log_value(info: ParamInfo, position: float) -> float:
    """The value a log slider's position chooses: 10^position to LOG_DIGITS significant
    digits, within [log_floor, max] (below the floor only the number field goes)."""
    v = 10.0**position
    v = round(v, LOG_DIGITS - 1 - math.floor(math.log10(v)))
    return min(max(v, info.log_floor), info.max)


class LogInput:
    """A number on a log scale: a slider over log10 of the value (from its log_floor to its
    max) and beside it a number field that takes any value in range exactly (0 included);
    each follows the other. Behaves as one viser input handle: value, on_update, disabled,
    remove."""

    def __init__(self, gui: viser.GuiApi, info: ParamInfo, value: float) -> None:
        self.info = info
        lo, hi = math.log10(info.log_floor), math.log10(info.max)
        short = info.label or info.name.replace("_", " ")
        marks = tuple((float(e), f"1e{e}") for e in range(math.ceil(lo), math.floor(hi) + 1))
        self.slider: Handle = gui.add_slider(
            f"{short}, log scale",
            lo,
            hi,
            LOG_STEP,
            log_position(info, value),
            marks=marks,
            hint=f"log10 of {short}; type an exact value in the field below",
        )
        self.number: Handle = gui.add_number(
            info.title,
            value,
            min=info.min,
            max=info.max,
            step=10.0**-NUMBER_DIGITS,
            hint=info.doc,
        )
        self._callbacks: list[Callable[[viser.GuiEvent], None]] = []
        self.slider.on_update(self._slid)
        self.number.on_update(self._typed)

    def _slid(self, event: viser.GuiEvent) -> None:
        if event.client is None:
            return  # set from here (sync, or the number field): not the user's choice
        self.number.value = log_value(self.info, float(self.slider.value))
        self._notify(event)

    def _typed(self, event: viser.GuiEvent) -> None:
        if event.client is None:
            return
        self.slider.value = log_position(self.info, float(self.number.value))
        self._notify(event)

    def _notify(self, event: viser.GuiEvent) -> None:
        for cb in self._callbacks:
            cb(event)

    def on_update(self, cb: Callable[[viser.GuiEvent], None]) -> None:
        self._callbacks.append(cb)

    @property
    def value(self) -> float:
        """The exact value: the number field's."""
        return float(self.number.value)

    @value.setter
    def value(self, v: float) -> None:
        self.number.value = float(v)
        self.slider.value = log_position(self.info, float(v))

    @property
    def disabled(self) -> bool:
        return bool(self.number.disabled)

    @disabled.setter
    def disabled(self, off: bool) -> None:
        self.slider.disabled = self.number.disabled = off

    def remove(self) -> None:
        self.slider.remove()
        self.number.remove()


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
