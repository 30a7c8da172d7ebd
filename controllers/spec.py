"""Typed parameter specs: every gain and setting declared once, with unit, default and range."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, TypeVar


class ParamError(ValueError):
    """A parameter value that is unknown, non-finite or out of range; the message names it."""


@dataclass(frozen=True)
class ParamInfo:
    """What a GUI slider or an API field needs to know about one parameter."""

    name: str
    unit: str
    default: float
    min: float
    max: float
    doc: str


def param(default: float, *, lo: float, hi: float, unit: str, doc: str) -> Any:
    """Declare a dataclass field that carries its unit and allowed range."""
    if not lo <= default <= hi:
        raise ValueError(f"default {default} outside [{lo}, {hi}]")
    meta = {"unit": unit, "min": lo, "max": hi, "doc": doc}
    return dataclasses.field(default=default, metadata=meta)


def param_infos(cls: type) -> tuple[ParamInfo, ...]:
    """The spec of every parameter field of a params dataclass, in declaration order."""
    infos = []
    for f in dataclasses.fields(cls):
        if "unit" not in f.metadata:
            continue
        infos.append(
            ParamInfo(
                name=f.name,
                unit=f.metadata["unit"],
                default=float(f.default),  # type: ignore[arg-type]
                min=f.metadata["min"],
                max=f.metadata["max"],
                doc=f.metadata["doc"],
            )
        )
    return tuple(infos)


def check_value(info: ParamInfo, value: object, *, prefix: str = "") -> float:
    """Return value as a float, or raise ParamError naming the field and its range."""
    label = f"{prefix}{info.name}"
    allowed = f"allowed range [{info.min:g}, {info.max:g}] {info.unit}".rstrip()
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


P = TypeVar("P")


def replace_params(params: P, overrides: Mapping[str, object], *, prefix: str = "") -> P:
    """A copy of a params dataclass with validated overrides.

    Raises:
        ParamError: for an unknown name (listing the known ones) or a bad value.
    """
    infos = {i.name: i for i in param_infos(type(params))}
    clean: dict[str, float] = {}
    for name, value in overrides.items():
        if name not in infos:
            known = ", ".join(infos)
            raise ParamError(f"{prefix}{name}: unknown parameter; known: {known}")
        clean[name] = check_value(infos[name], value, prefix=prefix)
    return dataclasses.replace(params, **clean)  # type: ignore[type-var]


def params_dict(params: object) -> dict[str, float]:
    """The current values of a params dataclass, by name."""
    return {i.name: float(getattr(params, i.name)) for i in param_infos(type(params))}
