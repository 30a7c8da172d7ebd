"""Typed parameter specs: every gain and setting declared once, with unit, default and range.

A field of a frozen dataclass is declared with param (a number in a range), integer, switch
(a boolean), choice (one of a few names) or vector (a fixed-length list of numbers in a range),
each with its unit, a human label (the paper's symbol where it has one) and a line of doc.
The HTTP models, the dashboard controls, the command-line parsing and the error messages are
made from these declarations.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, TypeVar

from grasplab.core.register import Source, Uses, declare


class ParamError(ValueError):
    """A parameter value that is unknown, non-finite or out of range; the message names it."""


# A number, an integer, a switch, a choice's name, or a vector of numbers.
ParamValue = float | int | bool | str | tuple[float, ...]
KINDS = ("number", "integer", "switch", "choice", "vector")


@dataclass(frozen=True)
class ParamInfo:
    """What a GUI control or an API field needs to know about one parameter."""

    name: str
    unit: str
    default: ParamValue
    min: float
    max: float
    doc: str
    choices: tuple[str, ...] = ()
    kind: str = "number"
    label: str = ""
    length: int = 0  # vectors: how many numbers
    source: Source | None = None  # where the default comes from (core.register)
    optional: bool = False  # None is a value: "not given" (the default decides later)
    log_floor: float = 0.0  # numbers on a log scale: the least value its slider reaches

    @property
    def log_scale(self) -> bool:
        """Shown on a log scale: a slider over log10 of the value, with a number field."""
        return self.log_floor > 0.0

    @property
    def allowed(self) -> str:
        """The allowed values, as the error messages and the help text say them."""
        if self.kind == "choice":
            return "allowed: " + ", ".join(self.choices)
        if self.kind == "switch":
            return "allowed: true, false"
        span = f"[{_fmt(self.min)}, {_fmt(self.max)}] {self.unit}".rstrip()
        if self.kind == "vector":
            return f"allowed: {self.length} numbers, each in {span}"
        return f"allowed {span}"

    @property
    def title(self) -> str:
        """The control's caption: the label (or the name) with its unit."""
        text = self.label or self.name.replace("_", " ")
        return f"{text} ({self.unit})" if self.unit else text


def _field(default: Any, meta: dict[str, Any]) -> Any:
    if isinstance(default, list | tuple):
        return dataclasses.field(default=tuple(default), metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def param(
    default: float | None,
    *,
    lo: float,
    hi: float,
    unit: str,
    doc: str,
    label: str = "",
    source: Source | None = None,
    optional: bool = False,
    log_floor: float | None = None,
) -> Any:
    """Declare a number in [lo, hi]; source: where its default comes from (the register);
    optional: None allowed (and the default may be None); log_floor: shown on a log scale
    from log_floor up (a range from 0 needs one; 0 stays reachable through the number field).
    A range from lo > 0 that spans more than two decades is shown on a log scale from lo."""
    if default is None and not optional:
        raise ValueError("default None for a number that is not optional")
    if default is not None and not lo <= default <= hi:
        raise ValueError(f"default {default} outside [{lo}, {hi}]")
    if log_floor is None:
        log_floor = lo if lo > 0 and hi / lo > LOG_DECADES_RATIO else 0.0
    elif not max(lo, 0.0) < log_floor < hi:
        raise ValueError(f"log_floor {log_floor} outside ({max(lo, 0.0)}, {hi})")
    meta = {"unit": unit, "min": lo, "max": hi, "doc": doc, "label": label, "source": source}
    return _field(default, meta | {"optional": optional, "log_floor": log_floor})


def integer(
    default: int,
    *,
    lo: int,
    hi: int,
    unit: str,
    doc: str,
    label: str = "",
    source: Source | None = None,
) -> Any:
    """Declare a whole number in [lo, hi]."""
    if not lo <= default <= hi:
        raise ValueError(f"default {default} outside [{lo}, {hi}]")
    meta = {"unit": unit, "min": lo, "max": hi, "doc": doc, "label": label, "kind": "integer"}
    return _field(default, meta | {"source": source})


def switch(default: bool, *, doc: str, label: str = "", source: Source | None = None) -> Any:
    """Declare an on/off setting (a checkbox)."""
    meta = {"unit": "", "min": 0.0, "max": 1.0, "doc": doc, "label": label, "kind": "switch"}
    return _field(bool(default), meta | {"source": source})


def choice(
    default: str,
    options: tuple[str, ...],
    *,
    doc: str,
    label: str = "",
    source: Source | None = None,
) -> Any:
    """Declare a field that takes one of a few named values."""
    if default not in options:
        raise ValueError(f"default {default!r} not in {options}")
    meta = {"unit": "", "min": 0.0, "max": float(len(options) - 1), "doc": doc, "label": label}
    return _field(default, meta | {"choices": options, "kind": "choice", "source": source})


def vector(
    default: tuple[float, ...] | None,
    *,
    lo: float,
    hi: float,
    unit: str,
    doc: str,
    label: str = "",
    source: Source | None = None,
    length: int = 0,
) -> Any:
    """Declare a fixed-length list of numbers, each in [lo, hi]; a default of None (with its
    length given) makes it optional."""
    if default is not None and not all(lo <= v <= hi for v in default):
        raise ValueError(f"default {default} outside [{lo}, {hi}]")
    size = len(default) if default is not None else length
    meta = {"unit": unit, "min": lo, "max": hi, "doc": doc, "label": label, "kind": "vector"}
    return _field(default, meta | {"length": size, "source": source, "optional": default is None})


# A range wider than this ratio (two decades) is shown on a log scale: a linear slider's
# thousand steps cannot reach its small values.
LOG_DECADES_RATIO = 100.0

_INFOS: dict[type, tuple[ParamInfo, ...]] = {}


def param_infos(cls: type) -> tuple[ParamInfo, ...]:
    """The spec of every parameter field of a params dataclass, in declaration order (read
    once per class: an experiment's expansion asks tens of thousands of times)."""
    infos = _INFOS.get(cls)
    if infos is None:
        infos = _INFOS[cls] = _read_infos(cls)
    return infos


def _read_infos(cls: type) -> tuple[ParamInfo, ...]:
    infos = []
    for f in dataclasses.fields(cls):
        if "unit" not in f.metadata:
            continue
        md = f.metadata
        kind = md.get("kind", "number")
        default: Any = f.default
        if kind == "number" and default is not None:
            default = float(default)
        infos.append(
            ParamInfo(
                name=f.name,
                unit=md["unit"],
                default=default,
                min=md["min"],
                max=md["max"],
                doc=md["doc"],
                choices=tuple(md.get("choices", ())),
                kind=kind,
                label=md.get("label", ""),
                length=md.get("length", 0),
                source=md.get("source"),
                optional=md.get("optional", False),
                log_floor=md.get("log_floor", 0.0),
            )
        )
    return tuple(infos)


def _number(info: ParamInfo, label: str, value: object) -> float:
    return check_range(label, value, info.min, info.max, info.unit)


def check_value(info: ParamInfo, value: object, *, prefix: str = "") -> ParamValue:
    """Return value in the parameter's own type, or raise ParamError naming the field and
    what it allows."""
    label = f"{prefix}{info.name}"
    if info.kind == "choice":
        if isinstance(value, str) and value in info.choices:
            return value
        raise ParamError(f"{label}: unknown {value!r}; {info.allowed}")
    if info.kind == "switch":
        if isinstance(value, bool):
            return value
        raise ParamError(f"{label}: expected true or false, got {value!r}; {info.allowed}")
    if info.kind == "integer":
        if not _integral(value):
            raise ParamError(f"{label}: {value!r} is not an integer; {info.allowed}")
        return int(_number(info, label, value))
    if info.kind == "vector":
        if not isinstance(value, list | tuple) or len(value) != info.length:
            raise ParamError(f"{label}: {value!r} is not {info.length} numbers; {info.allowed}")
        return tuple(_number(info, f"{label}[{i}]", v) for i, v in enumerate(value))
    return _number(info, label, value)


def check_field(cls: type, name: str, value: object) -> ParamValue:
    """Check one field of a spec'd dataclass by name (see check_value)."""
    for info in param_infos(cls):
        if info.name == name:
            return check_value(info, value)
    raise KeyError(f"{cls.__name__} has no field {name!r}")


def _integral(v: object) -> bool:
    """A whole number: an int, or a float without a fraction (JSON Schema counts 2.0 as an
    integer)."""
    if isinstance(v, bool):
        return False
    return isinstance(v, int) or (isinstance(v, float) and v.is_integer())


def _fmt(x: float) -> str:
    """A bound as people write it: whole numbers in full, others short."""
    return str(int(x)) if float(x).is_integer() and abs(x) < 1e15 else f"{x:g}"


def check_range(
    name: str, v: object, lo: float, hi: float, unit: str = "", integer: bool = False
) -> float:
    """Return v as a float, or raise ParamError: not a (finite, integral) number, or outside
    [lo, hi]. The message starts with the name (none when empty) and gives the range."""
    number = isinstance(v, int | float) and not isinstance(v, bool)
    if number and (not integer or _integral(v)) and math.isfinite(v) and lo <= v <= hi:  # type: ignore[arg-type,operator]
        return float(v)  # type: ignore[arg-type]
    allowed = f"allowed [{_fmt(lo)}, {_fmt(hi)}] {unit}".rstrip()
    prefix = f"{name}: " if name else ""
    if integer and not _integral(v):
        raise ParamError(f"{prefix}{v!r} is not an integer; {allowed}")
    if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
        raise ParamError(f"{prefix}{v!r} is not a finite number; {allowed}")
    if not lo <= v <= hi:
        raise ParamError(f"{prefix}{v:g} is out of range; {allowed}")
    return float(v)


def register_params(
    prefix: str,
    cls: type,
    *,
    laws: tuple[str, ...] = (),
    when: tuple[str, ...] = (),
    skip: type | None = None,
) -> None:
    """Put every parameter of a params dataclass in the assumption register as PREFIX.NAME,
    with its default, unit and source: used by the trials of `laws` that do not set the
    parameter themselves (by their preset or their own params). The fields of `skip`, a base
    class registered under its own prefix, are left out where the default is the base's.
    Slip prevention's parameters (prefix "slip") are named slip.NAME in Uses.param.

    Raises:
        TypeError: a parameter without a source.
    """
    inherited = {i.name: i.default for i in param_infos(skip)} if skip is not None else {}
    for info in param_infos(cls):
        if info.name in inherited and inherited[info.name] == info.default:
            continue
        if info.source is None:
            raise TypeError(
                f"{cls.__name__}.{info.name}: no source; declare it with "
                "source=paper(where), assumed(why) or calibrated(to)"
            )
        field = f"slip.{info.name}" if prefix == "slip" else info.name
        uses = Uses(laws=laws, when=when, param=field)
        declare(f"{prefix}.{info.name}", info.default, info.unit, info.source, uses=uses)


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
    """The current values of a params dataclass, by name (plain JSON-ready values)."""
    out: dict[str, ParamValue] = {}
    for i in param_infos(type(params)):
        v = getattr(params, i.name)
        out[i.name] = float(v) if i.kind == "number" else v
    return out


_TRUE, _FALSE = ("true", "on", "yes", "1"), ("false", "off", "no", "0")


def parse_value(info: ParamInfo, text: str, *, prefix: str = "") -> ParamValue:
    """A value typed on the command line (NAME=VALUE), checked like any other."""
    label = f"{prefix}{info.name}"
    if info.kind == "choice":
        return check_value(info, text, prefix=prefix)
    if info.kind == "switch":
        low = text.lower()
        if low not in _TRUE + _FALSE:
            raise ParamError(f"{label}: {text!r} is not true or false; {info.allowed}")
        return check_value(info, low in _TRUE, prefix=prefix)
    try:
        if info.kind == "integer":
            return check_value(info, int(text), prefix=prefix)
        if info.kind == "vector":
            return check_value(info, [float(p) for p in text.split(",")], prefix=prefix)
        x = float(text)
    except ValueError:
        raise ParamError(f"{label}: {text!r} is not a number; {info.allowed}") from None
    return check_value(info, x, prefix=prefix)
