"""The checks every table of an experiment file passes: only known keys, the required ones
present, and each trial setting of the type its TrialSpec or LearningSpec field declares (read
from the text of the field's annotation). Ranges and names are checked by the specs
themselves."""

from __future__ import annotations

import dataclasses
from typing import Any

from grasplab.app.batch.learningspec import LearningSpec
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.core.params import ParamError

TRIAL_FIELDS = tuple(f.name for f in dataclasses.fields(TrialSpec))
LEARN_FIELDS = tuple(f.name for f in dataclasses.fields(LearningSpec))


def check_keys(
    d: Any, where: str, allowed: tuple[str, ...], required: tuple[str, ...] = ()
) -> None:
    if not isinstance(d, dict):
        raise ParamError(f"{where}: expected a table")
    for k in d:
        if k not in allowed:
            raise ParamError(f"{where}.{k}: unknown key; allowed: {', '.join(allowed)}")
    for k in required:
        if k not in d:
            raise ParamError(f"{where}.{k}: required")


def is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


# What each declared type of a TrialSpec or LearningSpec field takes from a file (TOML or a
# posted JSON): the type's name, and a check. Ranges and names are checked by the specs.
_TYPE_CHECKS: dict[str, tuple[str, Any]] = {
    "str": ("a string", lambda v: isinstance(v, str)),
    "bool": ("true or false", lambda v: isinstance(v, bool)),
    "int": ("an integer", lambda v: isinstance(v, int) and not isinstance(v, bool)),
    "float": ("a number", is_number),
    "tuple[float, float, float]": (
        "three numbers",
        lambda v: isinstance(v, list | tuple) and len(v) == 3 and all(map(is_number, v)),
    ),
    "Mapping[str, ParamValue]": (
        "a table of parameter values",
        lambda v: (
            isinstance(v, dict)
            and all(
                isinstance(x, str | bool | int | float)
                or (isinstance(x, list) and all(map(is_number, x)))
                for x in v.values()
            )
        ),
    ),
}
_FIELD_TYPES = {
    f.name: str(f.type) for cls in (TrialSpec, LearningSpec) for f in dataclasses.fields(cls)
}


def check_type(name: str, value: Any, where: str) -> None:
    declared = _FIELD_TYPES[name.partition(".")[0]]
    if "." in name:  # a vary path into controller_params / slip_params: one value
        ok = isinstance(value, str | bool | int | float) or (
            isinstance(value, list) and all(map(is_number, value))
        )
        if not ok:
            raise ParamError(f"{where}: expected a parameter value, got {value!r}")
        return
    base = declared.removesuffix(" | None")
    what, check = _TYPE_CHECKS[base]
    if not check(value):
        raise ParamError(f"{where}: expected {what}, got {value!r}")


def trial_settings(d: Any, where: str, fields: tuple[str, ...] = TRIAL_FIELDS) -> dict[str, Any]:
    check_keys(d, where, fields)
    for k, v in d.items():
        check_type(k, v, f"{where}.{k}")
    if "seed" in d:
        raise ParamError(f"{where}.seed: set by the experiment's seeds, not per trial")
    return dict(d)


def count_or_none(v: Any, where: str) -> int | None:
    if v is None or v == "":
        return None
    if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 100000:
        raise ParamError(f"{where}: expected a count of trials in [1, 100000], got {v!r}")
    return v


def indexes(v: Any, where: str, n: int) -> tuple[int, ...] | None:
    if v is None:
        return None
    items = v if isinstance(v, list) else [v]
    if not items or not all(isinstance(x, int) and not isinstance(x, bool) for x in items):
        raise ParamError(f"{where}: expected an index or a list of indexes")
    for x in items:
        if not 0 <= x < n:
            raise ParamError(f"{where}: {x} is out of range; allowed [0, {n - 1}]")
    return tuple(items)


def table_list(declared: dict[str, Any], key: str, where: str) -> list[Any]:
    out = declared.get(key, [])
    if not isinstance(out, list):
        raise ParamError(f"{where}.{key}: expected [[{key}]] tables")
    return out
