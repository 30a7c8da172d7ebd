"""An experiment's table of cells: its rows and columns (each an Axis of trial settings), the
`[[learn]]` runs its cells may name (`@learned/NAME`), and each cell's repetition made into its
checked spec (a trial, or in a learning experiment a learning run)."""

from __future__ import annotations

import copy
import dataclasses
from dataclasses import dataclass, field
from typing import Any, TypeVar

from grasplab.app.batch.learningspec import LearningSpec
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.experiments.schema import LEARNED
from grasplab.core.params import ParamError, check_value, param_infos

S = TypeVar("S", TrialSpec, LearningSpec)
_TUPLE_FIELDS = ("force_ref_n", "offset_m")
_MERGED = ("controller_params", "slip_params")


@dataclass(frozen=True)
class Axis:
    """A row or a column: its label, its trial settings, per-repetition values."""

    label: str
    trial: dict[str, Any]
    vary: dict[str, list[Any]] = field(default_factory=dict)
    paper_n: int | None = None  # the paper's trials per cell in this row or column


@dataclass(frozen=True)
class CellJob:
    """One run of an experiment's cell: where it goes in the table and its spec (a trial, or
    in a learning experiment a learning run)."""

    row: int
    column: int
    repetition: int
    spec: TrialSpec | LearningSpec


@dataclass(frozen=True)
class PosesSpec:
    """Seed 001's stable-pose model, learned from shaken sim grasps (app.batch.pose_learning,
    as `grasplab learn-poses`): `seeds` demonstrations per object and alpha_o shift, each
    from the planned grasp or from a random start grasp (`start_grasp`)."""

    seeds: int = 2
    start_grasp: str = "planned"


@dataclass(frozen=True)
class Prepared:
    """A `[[learn]]` run made before the cells, named for `@learned/NAME` references: a CPG
    (a trial's cpg, a learning run's init) or a pose model (a trial's pose_model)."""

    name: str
    spec: LearningSpec | PosesSpec


def _merge(base: dict[str, Any], over: dict[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for k, v in over.items():
        if k in _MERGED and isinstance(v, dict):
            out[k] = {**out.get(k, {}), **v}
        else:
            out[k] = v
    return out


def _set_path(d: dict[str, Any], path: str, value: Any) -> None:
    head, _, rest = path.partition(".")
    if rest:
        d.setdefault(head, {})[rest] = value
    else:
        d[head] = value


def cell_settings(trial: dict[str, Any], row: Axis, col: Axis, k: int, seed: int) -> dict[str, Any]:
    """A cell's settings: [trial], the row's, the column's, the repetition's, its seed."""
    d = _merge(_merge(trial, row.trial), col.trial)
    for axis in (row, col):
        for path, values in axis.vary.items():
            _set_path(d, path, values[k % len(values)])
    d["seed"] = seed
    return d


def _learned_ref(value: Any, field_name: str, where: str, names: set[str]) -> str | None:
    """The NAME of an `@learned/NAME` value (checked against the [[learn]] runs)."""
    if not isinstance(value, str) or not value.startswith(LEARNED):
        return None
    name = value[len(LEARNED) :]
    if name not in names:
        allowed = ", ".join(sorted(names)) or "none declared"
        raise ParamError(
            f"{where}: {field_name}: {value!r} names no [[learn]] run; allowed: {allowed}"
        )
    return name


def trial_spec(d: dict[str, Any], where: str, cpgs: set[str], poses: set[str]) -> TrialSpec:
    for key in _TUPLE_FIELDS:
        if isinstance(d.get(key), list):
            d[key] = tuple(d[key])
    for key in _MERGED:
        d[key] = {n: tuple(v) if isinstance(v, list) else v for n, v in d.get(key, {}).items()}
    refs: dict[str, Any] = {}
    for key, names in (("cpg", cpgs), ("pose_model", poses)):
        ref = _learned_ref(d.get(key), key, where, names)
        if ref is not None:
            refs[key] = LEARNED + ref
            d[key] = None  # checked once learned; the run's file replaces it (runner)
    spec = TrialSpec(**d)
    try:
        spec.validate()
    except ParamError as e:
        raise ParamError(f"{where}: {e}") from None
    return dataclasses.replace(_declared_types(spec), **refs)


def learning_spec(d: dict[str, Any], where: str, names: set[str]) -> LearningSpec:
    ref = _learned_ref(d.get("init"), "init", where, names)
    spec = LearningSpec(**{**d, "init": "zero"} if ref is not None else d)
    try:
        spec.validate()
    except ParamError as e:
        raise ParamError(f"{where}: {e}") from None
    spec = _declared_types(spec)
    return spec if ref is None else dataclasses.replace(spec, init=LEARNED + ref)


def _declared_types(spec: S) -> S:
    """A checked spec with each declared field in its declared type: a repetition's `vary`
    value 2.0 for an integer is 2 (the same trial, and the same cache key, as 2)."""
    typed: dict[str, Any] = {}
    for info in param_infos(type(spec)):
        value = getattr(spec, info.name)
        if value is not None or not info.optional:
            typed[info.name] = check_value(info, value)
    return dataclasses.replace(spec, **typed)


def count_or_none(v: Any) -> int | None:
    """A paper's trials per cell as a file gives it: a count, or "" (or absent) for none."""
    return None if v is None or v == "" else int(v)


# The readers below take tables their models have checked (app.experiments.document): what
# they still check relates one table to another.


def read_axis(d: dict[str, Any], where: str) -> Axis:
    vary = {path: list(values) for path, values in d.get("vary", {}).items()}
    for path in vary:
        if path != path.strip():  # the schema's pattern ends with `$`, which allows a newline
            raise ParamError(f"{where}.vary.{path.strip()}: the key has spaces or a line end")
    return Axis(str(d["label"]), dict(d.get("trial", {})), vary, count_or_none(d.get("paper_n")))


def read_skip(d: list[list[int]], where: str, shape: tuple[int, int]) -> frozenset[tuple[int, int]]:
    for i, j in d:
        if not (i < shape[0] and j < shape[1]):
            raise ParamError(f"{where}: [{i}, {j}] is no cell of the {shape[0]} x {shape[1]} table")
    return frozenset((i, j) for i, j in d)


def read_learn(entries: list[dict[str, Any]], where: str) -> tuple[Prepared, ...]:
    out: list[Prepared] = []
    for i, e in enumerate(entries):
        at = f"{where}[{i}]"
        if e.get("what") == "poses":
            spec: LearningSpec | PosesSpec = PosesSpec(
                e.get("seeds", 2), e.get("start_grasp", "planned")
            )
        else:
            d = {k: v for k, v in e.items() if k not in ("name", "what")}
            # A run may start from an earlier one's mean (seed 000 Table 2's "from the cup").
            cpgs = {p.name for p in out if isinstance(p.spec, LearningSpec)}
            spec = learning_spec(d, at, cpgs)
        name = str(e["name"])
        if any(p.name == name for p in out):
            raise ParamError(f"{at}.name: {name!r} is declared twice")
        out.append(Prepared(name, spec))
    return tuple(out)
