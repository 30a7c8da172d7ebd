"""What every subcommand shares: one-line errors with exit code 2, and option types that check
their values against the same declarations the HTTP schema and the dashboard use."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable

from grasplab.core.params import ParamError, ParamInfo, check_range, param_infos

EXIT_BAD_INPUT = 2


class Parser(argparse.ArgumentParser):
    """argparse that reports bad input as one line and exit code 2, without usage noise."""

    def error(self, message: str) -> None:  # type: ignore[override]
        fail(message)
        raise SystemExit(EXIT_BAD_INPUT)


def fail(message: str) -> int:
    """Print one error line on stderr; the exit code for bad input."""
    print(f"grasplab: error: {message}", file=sys.stderr)
    return EXIT_BAD_INPUT


def ranged(
    lo: float, hi: float, unit: str = "", integer: bool = False
) -> Callable[[str], float | int]:
    """An option type: the number in [lo, hi], or argparse's one-line error naming the option
    with the allowed range (the message check_range gives every other surface)."""

    def parse(text: str) -> float | int:
        try:
            v: float | int = int(text) if integer else float(text)
        except ValueError:
            v = text  # type: ignore[assignment]  # check_range names what it is not
        try:
            check_range("", v, lo, hi, unit, integer)
        except ParamError as e:
            raise argparse.ArgumentTypeError(str(e)) from None
        return v

    return parse


def vector3(unit: str, names: str = "x,y,z") -> Callable[[str], tuple[float, float, float]]:
    """An option type: three comma-separated numbers."""

    def parse(text: str) -> tuple[float, float, float]:
        parts = text.split(",")
        try:
            if len(parts) != 3:
                raise ValueError
            a, b, c = (float(p) for p in parts)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{text!r} is not three numbers {names} ({unit})"
            ) from None
        return (a, b, c)

    return parse


def spec_options(
    parser: argparse.ArgumentParser,
    spec: type,
    names: tuple[str, ...] | None = None,
    *,
    required: tuple[str, ...] = (),
    flags: dict[str, tuple[str, ...]] | None = None,
) -> tuple[str, ...]:
    """Options generated from a spec'd dataclass's declarations (core.params): --NAME with the
    field's type, range or choices, default and doc, so that the command line allows what the
    HTTP schema and the dashboard allow, by construction. names: which fields (default: every
    declared one); flags: other spellings of a field's option (--speed for speed_mps).
    Returns the fields given options."""
    infos = {i.name: i for i in param_infos(spec)}
    chosen = tuple(infos) if names is None else names
    for name in chosen:
        info = infos[name]
        spellings = ("--" + name.replace("_", "-"), *(flags or {}).get(name, ()))
        kw: dict[str, object] = {"help": _help(info, name in required), "dest": name}
        if name in required:
            kw["required"] = True
        else:
            kw["default"] = info.default
        if info.kind == "choice":
            kw["choices"] = list(info.choices)
        elif info.kind == "switch":
            kw["action"] = argparse.BooleanOptionalAction
        elif info.kind in ("number", "integer"):
            kw["type"] = ranged(info.min, info.max, info.unit, info.kind == "integer")
            kw["metavar"] = _metavar(info)
        elif info.kind == "vector":
            kw["type"] = numbers(info.length, info.min, info.max, info.unit, info.allowed)
            kw["metavar"] = ",".join([_metavar(info)] * info.length)
        else:
            raise TypeError(f"{spec.__name__}.{name}: no option for a {info.kind}")
        parser.add_argument(*spellings, **kw)  # type: ignore[arg-type]
    return chosen


def _metavar(info: ParamInfo) -> str:
    return info.unit.upper().replace("/", "_").replace(" ", "_") or "N"


def _help(info: ParamInfo, required: bool) -> str:
    text = info.doc
    if info.kind in ("number", "integer", "vector"):
        text += f"; {info.allowed}"
    if not required and info.kind != "switch" and info.default is not None:
        default = info.default
        shown = ",".join(f"{v:g}" for v in default) if isinstance(default, tuple) else default
        text += f" (default: {shown})"
    return text.replace("%", "%%")


def numbers(
    n: int, lo: float, hi: float, unit: str = "", allowed: str = ""
) -> Callable[[str], tuple[float, ...]]:
    """An option type: n comma-separated numbers, each in [lo, hi]; allowed: what the error
    says is allowed (the declaration's words)."""
    each = ranged(lo, hi, unit)

    def parse(text: str) -> tuple[float, ...]:
        parts = text.split(",")
        if len(parts) != n:
            raise argparse.ArgumentTypeError(f"{text!r} is not {n} numbers; {allowed}".rstrip("; "))
        return tuple(float(each(p)) for p in parts)

    return parse
