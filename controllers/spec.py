"""Typed parameter specs: every gain and setting declared once, with unit, default and range."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, TypeVar


class ParamError(ValueError):
    """A parameter value that is unknown, non-finite or out of range; the message names it."""


ParamValue = float | str  # a number in a range, or one of a few named choices


@dataclass(frozen=True)
class ParamInfo:
    """What a GUI control or an API field needs to know about one parameter: a number in
    [min, max] with its unit, or (choices not empty) one of the named choices."""

    name: str
    unit: str
    default: ParamValue
    min: float
    max: float
    doc: str
    choices: tuple[str, ...] = ()

    @property
    def allowed(self) -> str:
        """The allowed values, as the error messages and the help text say them."""
        if self.choices:
            return "allowed: " + ", ".join(self.choices)
        return f"allowed range [{self.min:g}, {self.max:g}] {self.unit}".rstrip()


def param(default: float, *, lo: float, hi: float, unit: str, doc: str) -> Any:
    """Declare a dataclass field that carries its unit and allowed range."""
    if not lo <= default <= hi:
        raise ValueError(f"default {default} outside [{lo}, {hi}]")
    meta = {"unit": unit, "min": lo, "max": hi, "doc": doc}
    return dataclasses.field(default=default, metadata=meta)


def choice(default: str, options: tuple[str, ...], *, doc: str) -> Any:
    """Declare a dataclass field that takes one of a few named values."""
    if default not in options:
        raise ValueError(f"default {default!r} not in {options}")
    meta = {"unit": "", "min": 0.0, "max": float(len(options) - 1), "doc": doc}
    return dataclasses.field(default=default, metadata=meta | {"choices": options})


def param_infos(cls: type) -> tuple[ParamInfo, ...]:
    """The spec of every parameter field of a params dataclass, in declaration order."""
    infos = []
    for f in dataclasses.fields(cls):
        if "unit" not in f.metadata:
            continue
        choices = tuple(f.metadata.get("choices", ()))
        default = f.default if choices else float(f.default)  # type: ignore[arg-type]
        infos.append(
            ParamInfo(
                name=f.name,
                unit=f.metadata["unit"],
                default=default,  # type: ignore[arg-type]
                min=f.metadata["min"],
                max=f.metadata["max"],
                doc=f.metadata["doc"],
                choices=choices,
            )
        )
    return tuple(infos)


def check_value(info: ParamInfo, value: object, *, prefix: str = "") -> ParamValue:
    """Return value as a float (or a choice's name), or raise ParamError naming the field
    and what it allows."""
    label = f"{prefix}{info.name}"
    allowed = info.allowed
    if info.choices:
        if isinstance(value, str) and value in info.choices:
            return value
        raise ParamError(f"{label}: unknown {value!r}; {allowed}")
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParamError(f"{label}: expected a number, got {value!r}; {allowed}")
    x = float(value)
    if not math.isfinite(x):
        raise ParamError(f"{label}: {value!r} is not finite; {allowed}")
    if not info.min <= x <= info.max:
        raise ParamError(f"{label}: {x:g} is out of range; {allowed}")
    return x


def check_range(
    name: str, v: object, lo: float, hi: float, unit: str = "", integer: bool = False
) -> float:
    """Return v as a float, or raise ParamError: not a (finite, integral) number, or outside
    [lo, hi]. The message starts with the name (none when empty) and gives the range."""
    allowed = f"allowed [{lo:g}, {hi:g}] {unit}".rstrip()
    prefix = f"{name}: " if name else ""
    if integer and (isinstance(v, bool) or not isinstance(v, int)):
        raise ParamError(f"{prefix}{v!r} is not an integer; {allowed}")
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise ParamError(f"{prefix}{v!r} is not a finite number; {allowed}")
    if not lo <= v <= hi:
        raise ParamError(f"{prefix}{v:g} is out of range; {allowed}")
    return float(v)


def integral_deadband(default: float = 0.05, *, note: str = "") -> Any:
    """Declare the dead band of a force integral: errors under it are not integrated."""
    doc = (
        "force errors under this do not feed the integral: one encoder count moves a "
        "fingertip by about 0.3 N, so smaller errors make the drive hunt between counts" + note
    )
    return param(default, lo=0.0, hi=2.0, unit="N", doc=doc)


def dead_zone(x: float, width: float) -> float:
    """x shrunk toward zero by width (zero inside +-width): what an integrator on a quantised
    drive should see, or it hunts between encoder counts."""
    if width <= 0.0:
        return x
    return x - width if x > width else x + width if x < -width else 0.0


P = TypeVar("P")


def replace_params(params: P, overrides: Mapping[str, object], *, prefix: str = "") -> P:
    """A copy of a params dataclass with validated overrides.

    Raises:
        ParamError: for an unknown name (listing the known ones) or a bad value.
    """
    infos = {i.name: i for i in param_infos(type(params))}
    clean: dict[str, ParamValue] = {}
    for name, value in overrides.items():
        if name not in infos:
            known = ", ".join(infos)
            raise ParamError(f"{prefix}{name}: unknown parameter; known: {known}")
        clean[name] = check_value(infos[name], value, prefix=prefix)
    return dataclasses.replace(params, **clean)  # type: ignore[type-var]


def params_dict(params: object) -> dict[str, ParamValue]:
    """The current values of a params dataclass, by name."""
    return {
        i.name: getattr(params, i.name) if i.choices else float(getattr(params, i.name))
        for i in param_infos(type(params))
    }


def parse_value(info: ParamInfo, text: str, *, prefix: str = "") -> ParamValue:
    """A value typed on the command line (NAME=VALUE), checked like any other."""
    if info.choices:
        return check_value(info, text, prefix=prefix)
    try:
        x = float(text)
    except ValueError:
        raise ParamError(f"{prefix}{info.name}: {text!r} is not a number; {info.allowed}") from None
    return check_value(info, x, prefix=prefix)
