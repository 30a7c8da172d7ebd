"""Experiments as declared data: a TOML file names the trials (rows x columns of a table, each
cell repeated over seeds), the per-trial values to aggregate, the paper's numbers beside them
and the plots to draw.

A file, every table optional but `name`, `[[metrics]]` and a row:

    name = "seed000-table6"            # how `grasplab experiment run` calls it
    paper = "seed 000 (Barone et al.)"
    figure = "Tables 6 and 7"
    measures = "failure % under probe pushes, with and without slip prevention"
    seeds = 6                          # repetitions per cell: seeds 0..5 (or a list)

    [trial]                            # every trial's settings: TrialSpec's fields
    preset = "seed000"

    [[rows]]                           # a table row: a label and its settings
    label = "cup (tri)"
    trial = { object = "cup", grasp = "tri" }

    [[columns]]                        # a table column, the same way
    label = "no slip, 2 pushes at 4 cm/s"
    trial = { slip = false, pushes = 2, speed_mps = 0.04 }
    vary = { "controller_params.x" = [0.0, 0.1] }  # a value per repetition, cycled

    [[metrics]]
    name = "failure_pct"               # the aggregate's name
    of = "failed"                      # a per-trial value (app.experiments.values)
    stat = "percent"                   # mean (mean, SD, n) or percent (of a 0/1 value)
    scale = 1                          # on each trial's value (1000: m shown as mm)
    paper = [[83, 0, 16]]              # rows x columns: a number, [mean, sd], or "" for none

    [[plots]]
    kind = "bars"                      # bars: sim beside paper with error bars, per metric
    metric = "failure_pct"
    # kind = "traces": row, column, seed, series columns (glob patterns), title

A cell's trial is [trial], then the row's settings, then the column's (controller_params and
slip_params merge key by key), then the repetition's `vary` values, then its seed. Each trial
is checked by TrialSpec.validate, the declaration the CLI, the API and the dashboard check
with, so a wrong key or value is one ParamError naming where it is.
"""

from __future__ import annotations

import copy
import dataclasses
import fnmatch
import json
import tomllib
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

from grasplab.app.batch.learningspec import LearningSpec
from grasplab.app.batch.trial import LAW_PREFIX
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.experiments import ALIASES
from grasplab.app.experiments.values import LEARNING_VALUES, VALUES
from grasplab.app.rig import SERIES_COLUMNS
from grasplab.core.params import ParamError
from grasplab.core.register import KINDS as SOURCE_KINDS
from grasplab.core.register import Source
from grasplab.sim.variability import START_GRASPS

# mean (SD), percent of a 0/1 value, its count; and order statistics of the cell's trials, the
# largest and smallest two (seed 002 Fig. 5 shows a grid's best and worst grasps).
STATS = ("mean", "percent", "count", "largest", "second-largest", "smallest", "second-smallest")
ORDER_STATS = {"largest": -1, "second-largest": -2, "smallest": 0, "second-smallest": 1}
PLOT_KINDS = ("bars", "traces", "costs", "grid")
KINDS = ("trials", "learning")
TRIAL_FIELDS = tuple(f.name for f in dataclasses.fields(TrialSpec))
LEARN_FIELDS = tuple(f.name for f in dataclasses.fields(LearningSpec))
LEARNED = "@learned/"  # a [[learn]] run's parameters: a trial's cpg, a learning run's init
_TUPLE_FIELDS = ("force_ref_n", "offset_m")
_MERGED = ("controller_params", "slip_params")
_TOP: tuple[str, ...] = ("name", "paper", "figure", "measures", "seeds", "trial", "rows")
_TOP += ("columns", "metrics", "plots", "kind", "learn", "skip", "paper_n", "claims", "scan")
_TOP += ("extends", "assumptions", "calibrates")
EXPECT = ("less", "greater")  # a claim's direction: the first selection's values below the other's
CATALOGUE = "catalogue"  # the package folder of the papers' experiments


@dataclass(frozen=True)
class Axis:
    """A row or a column: its label, its trial settings, per-repetition values."""

    label: str
    trial: dict[str, Any]
    vary: dict[str, list[Any]] = field(default_factory=dict)
    paper_n: int | None = None  # the paper's trials per cell in this row or column


@dataclass(frozen=True)
class Metric:
    name: str
    of: str
    stat: str = "mean"
    label: str = ""
    scale: float = 1.0  # applied to each trial's value (1000: m shown in mm)
    where: str | None = None  # only the trials whose value `where` is 1 (the successful ones)
    # The paper's value per cell (rows x columns): (mean, sd or None), or None where it has
    # none.
    paper: tuple[tuple[tuple[float, float | None] | None, ...], ...] | None = None
    # The paper's trials behind each cell's value (rows x columns; None: see the row, the
    # column, the experiment), and `agreement = "none"` with why for values that cannot be
    # compared (another simulator's cost units, another machine's wall time).
    paper_n: tuple[tuple[int | None, ...], ...] | None = None
    compare: bool = True
    why: str = ""

    @property
    def title(self) -> str:
        return self.label or self.name


@dataclass(frozen=True)
class Selection:
    """Cells of a metric a claim pools: rows and columns (None: all of them)."""

    metric: str
    rows: tuple[int, ...] | None = None
    columns: tuple[int, ...] | None = None

    def cells(self, shape: tuple[int, int]) -> list[tuple[int, int]]:
        rows = range(shape[0]) if self.rows is None else self.rows
        cols = range(shape[1]) if self.columns is None else self.columns
        return [(i, j) for i in rows for j in cols]


@dataclass(frozen=True)
class Claim:
    """A conclusion of the paper as a one-sided comparison: `a`'s values are `expect`
    (less or greater) than `b`'s, or than the value `than`."""

    name: str
    expect: str
    a: Selection
    b: Selection | None = None
    than: float | None = None
    text: str = ""  # the paper's words


@dataclass(frozen=True)
class Scan:
    """An unstated value run at several settings: `path` as --set takes it."""

    path: str
    values: tuple[Any, ...]


@dataclass(frozen=True)
class Declared:
    """An unstated value that lives in the experiment file (a grid's spacing, a start
    pose): its register entry (core.register)."""

    name: str
    value: Any
    unit: str
    source: Source


@dataclass(frozen=True)
class Plot:
    kind: str
    metric: str | None = None
    row: int = 0
    column: int = 0
    seed: int | None = None
    series: tuple[str, ...] = ()
    title: str = ""

    def columns(self) -> list[str]:
        """The recorded series columns the patterns name, time first."""
        out = [c for c in SERIES_COLUMNS if any(fnmatch.fnmatch(c, p) for p in self.series)]
        return ["time_s", *[c for c in out if c != "time_s"]]

    def law_patterns(self) -> list[str]:
        """Patterns for the law's state over time (`law.KEY`: what the law's state holds is
        known only once it ran)."""
        return [p for p in self.series if p.startswith(LAW_PREFIX)]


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


PREPARED_KINDS = ("cpg", "poses")  # what a [[learn]] run learns


@dataclass(frozen=True)
class Prepared:
    """A `[[learn]]` run made before the cells, named for `@learned/NAME` references: a CPG
    (a trial's cpg, a learning run's init) or a pose model (a trial's pose_model)."""

    name: str
    spec: LearningSpec | PosesSpec


@dataclass(frozen=True)
class Experiment:
    name: str
    paper: str
    figure: str
    measures: str
    seeds: tuple[int, ...]
    trial: dict[str, Any]
    rows: tuple[Axis, ...]
    columns: tuple[Axis, ...]
    metrics: tuple[Metric, ...]
    plots: tuple[Plot, ...]
    declared: dict[str, Any]  # the file as read, for results.json
    kind: str = "trials"
    learn: tuple[Prepared, ...] = ()
    skip: frozenset[tuple[int, int]] = frozenset()  # cells not run (the paper has none)
    paper_n: int | None = None  # the paper's trials per cell, unless a row, column or cell says
    claims: tuple[Claim, ...] = ()
    scans: tuple[Scan, ...] = ()
    assumptions: tuple[Declared, ...] = ()
    # Register entries this experiment calibrates: its cells choose them, so none of its
    # numbers may then be compared as a validation (core.register).
    calibrates: tuple[str, ...] = ()

    def scan_trial_count(self, extra: tuple[Scan, ...] = ()) -> int:
        """The trials the scans add to the base run's (a value's trials that the base run
        or another value already has run once)."""
        base = {_key(j.spec) for j in self.jobs()}
        added = {
            _key(j.spec)
            for sc in (*self.scans, *extra)
            for v in sc.values
            for j in scanned(self, sc, v).jobs()
        }
        return len(added - base)

    @property
    def shape(self) -> tuple[int, int]:
        return (len(self.rows), len(self.columns))

    def paper_trials(self, metric: Metric, i: int, j: int) -> int | None:
        """The paper's n behind metric's cell (i, j): the cell's, else the row's, the
        column's, the experiment's; None where nothing declares it."""
        if metric.paper_n is not None and metric.paper_n[i][j] is not None:
            return metric.paper_n[i][j]
        for n in (self.rows[i].paper_n, self.columns[j].paper_n, self.paper_n):
            if n is not None:
                return n
        return None

    def metric(self, name: str) -> Metric:
        return next(m for m in self.metrics if m.name == name)

    @property
    def trial_count(self) -> int:
        cells = len(self.rows) * len(self.columns) - len(self.skip)
        return cells * len(self.seeds)

    def jobs(self) -> list[CellJob]:
        """Every run, rows outermost, then columns, then repetitions."""
        out = []
        cpgs = {p.name for p in self.learn if isinstance(p.spec, LearningSpec)}
        poses = {p.name for p in self.learn if isinstance(p.spec, PosesSpec)}
        for i, row in enumerate(self.rows):
            for j, col in enumerate(self.columns):
                if (i, j) in self.skip:
                    continue
                for k, seed in enumerate(self.seeds):
                    where = f"rows[{i}] {row.label!r}, columns[{j}] {col.label!r}"
                    d = _settings(self, row, col, k, seed)
                    spec: TrialSpec | LearningSpec = (
                        _learning_spec(d, where, cpgs)
                        if self.kind == "learning"
                        else _spec(d, where, cpgs, poses)
                    )
                    out.append(CellJob(i, j, k, spec))
        return out

    def series_values(self) -> list[str]:
        """The per-trial values that need the trial's recorded series."""
        if self.kind == "learning":
            return []
        return [m.of for m in self.metrics if VALUES[m.of].needs_series]

    def traced(self) -> set[tuple[int, int, int]]:
        """(row, column, repetition) of the trials a traces plot draws."""
        return {(p.row, p.column, p.seed or 0) for p in self.plots if p.kind == "traces"}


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


def _settings(exp: Experiment, row: Axis, col: Axis, k: int, seed: int) -> dict[str, Any]:
    """A cell's settings: [trial], the row's, the column's, the repetition's, its seed."""
    d = _merge(_merge(exp.trial, row.trial), col.trial)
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


def _spec(d: dict[str, Any], where: str, cpgs: set[str], poses: set[str]) -> TrialSpec:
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
    return dataclasses.replace(spec, **refs) if refs else spec


def _learning_spec(d: dict[str, Any], where: str, names: set[str]) -> LearningSpec:
    ref = _learned_ref(d.get("init"), "init", where, names)
    spec = LearningSpec(**{**d, "init": "zero"} if ref is not None else d)
    try:
        spec.validate()
    except ParamError as e:
        raise ParamError(f"{where}: {e}") from None
    return spec if ref is None else dataclasses.replace(spec, init=LEARNED + ref)


def _prepared(entries: Any, where: str) -> tuple[Prepared, ...]:
    if not isinstance(entries, list):
        raise ParamError(f"{where}: expected [[learn]] tables")
    out: list[Prepared] = []
    for i, e in enumerate(entries):
        at = f"{where}[{i}]"
        what = e.get("what", "cpg") if isinstance(e, dict) else "cpg"
        if what not in PREPARED_KINDS:
            raise ParamError(f"{at}.what: unknown {what!r}; allowed: {', '.join(PREPARED_KINDS)}")
        if what == "poses":
            _keys(e, at, ("name", "what", "seeds", "start_grasp"), ("name",))
            n = e.get("seeds", 2)
            if isinstance(n, bool) or not isinstance(n, int) or not 1 <= n <= 20:
                raise ParamError(f"{at}.seeds: {n!r} is out of range; allowed [1, 20]")
            start = e.get("start_grasp", "planned")
            if start not in START_GRASPS:
                allowed = ", ".join(START_GRASPS)
                raise ParamError(f"{at}.start_grasp: unknown {start!r}; allowed: {allowed}")
            spec: LearningSpec | PosesSpec = PosesSpec(n, start)
        else:
            _keys(e, at, ("name", "what", *LEARN_FIELDS), ("name", "object", "grasp"))
            d = {k: v for k, v in e.items() if k not in ("name", "what")}
            # A run may start from an earlier one's mean (seed 000 Table 2's "from the cup").
            cpgs = {p.name for p in out if isinstance(p.spec, LearningSpec)}
            spec = _learning_spec(d, at, cpgs)
        name = str(e["name"])
        if any(p.name == name for p in out):
            raise ParamError(f"{at}.name: {name!r} is declared twice")
        out.append(Prepared(name, spec))
    return tuple(out)


def _keys(d: Any, where: str, allowed: tuple[str, ...], required: tuple[str, ...] = ()) -> None:
    if not isinstance(d, dict):
        raise ParamError(f"{where}: expected a table")
    for k in d:
        if k not in allowed:
            raise ParamError(f"{where}.{k}: unknown key; allowed: {', '.join(allowed)}")
    for k in required:
        if k not in d:
            raise ParamError(f"{where}.{k}: required")


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


# What each declared type of a TrialSpec or LearningSpec field takes from a file (TOML or a
# posted JSON): the type's name, and a check. Ranges and names are checked by the specs.
_TYPE_CHECKS: dict[str, tuple[str, Any]] = {
    "str": ("a string", lambda v: isinstance(v, str)),
    "bool": ("true or false", lambda v: isinstance(v, bool)),
    "int": ("an integer", lambda v: isinstance(v, int) and not isinstance(v, bool)),
    "float": ("a number", _is_number),
    "tuple[float, float, float]": (
        "three numbers",
        lambda v: isinstance(v, list | tuple) and len(v) == 3 and all(map(_is_number, v)),
    ),
    "Mapping[str, ParamValue]": (
        "a table of parameter values",
        lambda v: (
            isinstance(v, dict)
            and all(
                isinstance(x, str | bool | int | float)
                or (isinstance(x, list) and all(map(_is_number, x)))
                for x in v.values()
            )
        ),
    ),
}
_FIELD_TYPES = {
    f.name: str(f.type) for cls in (TrialSpec, LearningSpec) for f in dataclasses.fields(cls)
}


def _check_type(name: str, value: Any, where: str) -> None:
    declared = _FIELD_TYPES[name.partition(".")[0]]
    if "." in name:  # a vary path into controller_params / slip_params: one value
        ok = isinstance(value, str | bool | int | float) or (
            isinstance(value, list) and all(map(_is_number, value))
        )
        if not ok:
            raise ParamError(f"{where}: expected a parameter value, got {value!r}")
        return
    base = declared.removesuffix(" | None")
    what, check = _TYPE_CHECKS[base]
    if not check(value):
        raise ParamError(f"{where}: expected {what}, got {value!r}")


def _trial_settings(d: Any, where: str, fields: tuple[str, ...] = TRIAL_FIELDS) -> dict[str, Any]:
    _keys(d, where, fields)
    for k, v in d.items():
        _check_type(k, v, f"{where}.{k}")
    if "seed" in d:
        raise ParamError(f"{where}.seed: set by the experiment's seeds, not per trial")
    return dict(d)


def _axis(d: Any, where: str, fields: tuple[str, ...] = TRIAL_FIELDS) -> Axis:
    _keys(d, where, ("label", "trial", "vary", "paper_n"), ("label",))
    trial = _trial_settings(d.get("trial", {}), f"{where}.trial", fields)
    vary = d.get("vary", {})
    if not isinstance(vary, dict):
        raise ParamError(f"{where}.vary: expected a table of value lists")
    for path, values in vary.items():
        head = path.partition(".")[0]
        if head not in fields or head == "seed":
            allowed = ", ".join(f for f in fields if f != "seed")
            raise ParamError(f"{where}.vary.{path}: unknown field; allowed: {allowed}")
        if not isinstance(values, list) or not values:
            raise ParamError(f"{where}.vary.{path}: expected a non-empty list of values")
        for k, v in enumerate(values):
            _check_type(path, v, f"{where}.vary.{path}[{k}]")
    n = _count_or_none(d.get("paper_n"), f"{where}.paper_n")
    return Axis(str(d["label"]), trial, dict(vary), n)


def _count_or_none(v: Any, where: str) -> int | None:
    if v is None or v == "":
        return None
    if isinstance(v, bool) or not isinstance(v, int) or not 1 <= v <= 100000:
        raise ParamError(f"{where}: expected a count of trials in [1, 100000], got {v!r}")
    return v


def _paper_cell(v: Any, where: str) -> tuple[float, float | None] | None:
    if v == "" or v is None:
        return None
    if isinstance(v, bool):
        raise ParamError(f'{where}: expected a number, [mean, sd] or ""')
    if isinstance(v, int | float):
        return (float(v), None)
    if (
        isinstance(v, list)
        and len(v) == 2
        and all(isinstance(x, int | float) and not isinstance(x, bool) for x in v)
    ):
        return (float(v[0]), float(v[1]))
    raise ParamError(f'{where}: expected a number, [mean, sd] or ""')


def _metric(d: Any, where: str, shape: tuple[int, int], kind: str = "trials") -> Metric:
    allowed_keys: tuple[str, ...] = ("name", "of", "stat", "label", "scale", "where", "paper")
    allowed_keys += ("paper_n", "agreement", "why")
    _keys(d, where, allowed_keys, ("name", "of"))
    values = LEARNING_VALUES if kind == "learning" else VALUES
    for key in ("of", "where"):
        if key in d and d[key] not in values:
            raise ParamError(f"{where}.{key}: unknown {d[key]!r}; allowed: {', '.join(values)}")
    stat = d.get("stat", "mean")
    if stat not in STATS:
        raise ParamError(f"{where}.stat: unknown {stat!r}; allowed: {', '.join(STATS)}")
    paper = None
    if "paper" in d:
        rows = d["paper"]
        if not isinstance(rows, list) or len(rows) != shape[0]:
            raise ParamError(f"{where}.paper: expected {shape[0]} rows (one per [[rows]])")
        out = []
        for i, r in enumerate(rows):
            if not isinstance(r, list) or len(r) != shape[1]:
                raise ParamError(
                    f"{where}.paper[{i}]: expected {shape[1]} values (one per [[columns]])"
                )
            out.append(tuple(_paper_cell(v, f"{where}.paper[{i}][{j}]") for j, v in enumerate(r)))
        paper = tuple(out)
    scale = d.get("scale", 1.0)
    if isinstance(scale, bool) or not isinstance(scale, int | float) or scale == 0:
        raise ParamError(f"{where}.scale: expected a non-zero number")
    paper_n = _paper_n(d.get("paper_n"), f"{where}.paper_n", shape)
    compare = d.get("agreement", "test")
    if compare not in ("test", "none"):
        raise ParamError(f"{where}.agreement: unknown {compare!r}; allowed: test, none")
    if compare == "none" and not str(d.get("why", "")).strip():
        raise ParamError(f'{where}.why: required with agreement = "none" (why not compared)')
    return Metric(
        str(d["name"]),
        str(d["of"]),
        stat,
        str(d.get("label", "")),
        float(scale),
        d.get("where"),
        paper,
        paper_n,
        compare == "test",
        str(d.get("why", "")),
    )


def _paper_n(
    v: Any, where: str, shape: tuple[int, int]
) -> tuple[tuple[int | None, ...], ...] | None:
    """A metric's paper n: one count for every cell, or rows x columns of counts ("": none)."""
    if v is None:
        return None
    if not isinstance(v, list):
        n = _count_or_none(v, where)
        return tuple((n,) * shape[1] for _ in range(shape[0]))
    if len(v) != shape[0] or not all(isinstance(r, list) and len(r) == shape[1] for r in v):
        raise ParamError(f"{where}: expected a count, or {shape[0]} rows of {shape[1]} counts")
    return tuple(
        tuple(_count_or_none(x, f"{where}[{i}][{j}]") for j, x in enumerate(r))
        for i, r in enumerate(v)
    )


def _plot(d: Any, where: str, metrics: tuple[Metric, ...], shape: tuple[int, int]) -> Plot:
    _keys(d, where, ("kind", "metric", "row", "column", "seed", "series", "title"), ("kind",))
    kind = d["kind"]
    if kind not in PLOT_KINDS:
        raise ParamError(f"{where}.kind: unknown {kind!r}; allowed: {', '.join(PLOT_KINDS)}")
    names = [m.name for m in metrics]
    if kind == "bars":
        if d.get("metric") not in names:
            raise ParamError(
                f"{where}.metric: unknown {d.get('metric')!r}; allowed: {', '.join(names)}"
            )
        return Plot(kind, metric=str(d["metric"]), title=str(d.get("title", "")))
    if kind == "costs":  # a learning experiment's cost curves, one per cell (seed 000 Fig. 9)
        return Plot(kind, title=str(d.get("title", "")))
    if kind == "grid":  # each trial's start offset, by layer, marked by a value (seed 002)
        if d.get("metric") not in names:
            raise ParamError(
                f"{where}.metric: unknown {d.get('metric')!r}; allowed: {', '.join(names)}"
            )
        return Plot(kind, metric=str(d["metric"]), title=str(d.get("title", "")))
    for key in ("row", "column", "seed"):
        if key in d and not (isinstance(d[key], int) and not isinstance(d[key], bool)):
            raise ParamError(f"{where}.{key}: expected an integer, got {d[key]!r}")
    row, col, rep = int(d.get("row", 0)), int(d.get("column", 0)), int(d.get("seed", 0))
    for key, value, n in (("row", row, shape[0]), ("column", col, shape[1])):
        if not 0 <= value < n:
            raise ParamError(f"{where}.{key}: {value} is out of range; allowed [0, {n - 1}]")
    series = d.get("series", [])
    if not isinstance(series, list) or not series or not all(isinstance(x, str) for x in series):
        raise ParamError(f"{where}.series: expected a list of series column patterns")
    plot = Plot(kind, row=row, column=col, seed=rep, series=tuple(series), title=d.get("title", ""))
    if len(plot.columns()) < 2 and not plot.law_patterns():
        raise ParamError(
            f"{where}.series: {series} match no recorded column; allowed: "
            + ", ".join(SERIES_COLUMNS)
            + f", or {LAW_PREFIX}KEY for an entry of the law's state"
        )
    return plot


def parse(declared: dict[str, Any], where: str) -> Experiment:
    """An Experiment from a TOML file's tables; raises ParamError naming the bad entry."""
    _keys(declared, where, _TOP, ("name", "rows", "metrics"))
    seeds = declared.get("seeds", 1)
    if isinstance(seeds, int) and not isinstance(seeds, bool) and 1 <= seeds <= 1000:
        seed_list = tuple(range(seeds))
    elif (
        isinstance(seeds, list)
        and seeds
        and all(isinstance(s, int) and not isinstance(s, bool) and s >= 0 for s in seeds)
    ):
        seed_list = tuple(seeds)
    else:
        raise ParamError(f"{where}.seeds: expected a count in [1, 1000] or a list of seeds")
    kind = declared.get("kind", "trials")
    if kind not in KINDS:
        raise ParamError(f"{where}.kind: unknown {kind!r}; allowed: {', '.join(KINDS)}")
    fields = LEARN_FIELDS if kind == "learning" else TRIAL_FIELDS
    trial = _trial_settings(declared.get("trial", {}), f"{where}.trial", fields)
    learn = _prepared(declared.get("learn", []), f"{where}.learn")
    rows = declared["rows"]
    if not isinstance(rows, list) or not rows:
        raise ParamError(f"{where}.rows: expected at least one [[rows]] table")
    row_axes = tuple(_axis(r, f"{where}.rows[{i}]", fields) for i, r in enumerate(rows))
    cols = declared.get("columns", [{"label": "all"}])
    if not isinstance(cols, list) or not cols:
        raise ParamError(f"{where}.columns: expected at least one [[columns]] table")
    col_axes = tuple(_axis(c, f"{where}.columns[{j}]", fields) for j, c in enumerate(cols))
    shape = (len(row_axes), len(col_axes))
    skip = _skip(declared.get("skip", []), f"{where}.skip", shape)
    ms = declared["metrics"]
    if not isinstance(ms, list) or not ms:
        raise ParamError(f"{where}.metrics: expected at least one [[metrics]] table")
    metrics = tuple(_metric(m, f"{where}.metrics[{i}]", shape, kind) for i, m in enumerate(ms))
    if not isinstance(declared.get("plots", []), list):
        raise ParamError(f"{where}.plots: expected [[plots]] tables")
    plots = tuple(
        _plot(p, f"{where}.plots[{i}]", metrics, shape)
        for i, p in enumerate(declared.get("plots", []))
    )
    if kind == "learning" and any(p.kind == "traces" for p in plots):
        raise ParamError(f"{where}.plots: a learning experiment draws bars and costs, no traces")
    claims = _claims(declared.get("claims", []), f"{where}.claims", metrics, shape)
    scans = tuple(
        _scan(x, f"{where}.scan[{k}]") for k, x in enumerate(_tables(declared, "scan", where))
    )
    assumptions = tuple(
        _declared(x, f"{where}.assumptions[{k}]")
        for k, x in enumerate(_tables(declared, "assumptions", where))
    )
    exp = Experiment(
        name=str(declared["name"]),
        paper=str(declared.get("paper", "")),
        figure=str(declared.get("figure", "")),
        measures=str(declared.get("measures", "")),
        seeds=seed_list,
        trial=trial,
        rows=row_axes,
        columns=col_axes,
        metrics=metrics,
        plots=plots,
        declared=declared,
        kind=kind,
        learn=learn,
        skip=skip,
        paper_n=_count_or_none(declared.get("paper_n"), f"{where}.paper_n"),
        claims=claims,
        scans=scans,
        assumptions=assumptions,
        calibrates=_calibrates(declared.get("calibrates", []), f"{where}.calibrates"),
    )
    for k, sc in enumerate(scans):  # each scanned value must make a valid experiment
        check_scan(exp, sc, f"{where}.scan[{k}]")
    exp.jobs()  # every trial checked now, before anything runs
    return exp


def _tables(declared: dict[str, Any], key: str, where: str) -> list[Any]:
    out = declared.get(key, [])
    if not isinstance(out, list):
        raise ParamError(f"{where}.{key}: expected [[{key}]] tables")
    return out


def _indexes(v: Any, where: str, n: int) -> tuple[int, ...] | None:
    if v is None:
        return None
    items = v if isinstance(v, list) else [v]
    if not items or not all(isinstance(x, int) and not isinstance(x, bool) for x in items):
        raise ParamError(f"{where}: expected an index or a list of indexes")
    for x in items:
        if not 0 <= x < n:
            raise ParamError(f"{where}: {x} is out of range; allowed [0, {n - 1}]")
    return tuple(items)


def _selection(
    d: Any, where: str, metric: str, names: list[str], shape: tuple[int, int]
) -> Selection:
    _keys(d, where, ("metric", "rows", "columns"))
    name = d.get("metric", metric)
    if name not in names:
        raise ParamError(f"{where}.metric: unknown {name!r}; allowed: {', '.join(names)}")
    rows = _indexes(d.get("rows"), f"{where}.rows", shape[0])
    cols = _indexes(d.get("columns"), f"{where}.columns", shape[1])
    return Selection(str(name), rows, cols)


def _claims(
    entries: Any, where: str, metrics: tuple[Metric, ...], shape: tuple[int, int]
) -> tuple[Claim, ...]:
    if not isinstance(entries, list):
        raise ParamError(f"{where}: expected [[claims]] tables")
    names = [m.name for m in metrics]
    out: list[Claim] = []
    for k, d in enumerate(entries):
        at = f"{where}[{k}]"
        _keys(
            d, at, ("name", "metric", "expect", "a", "b", "than", "text"), ("name", "expect", "a")
        )
        if d["expect"] not in EXPECT:
            raise ParamError(f"{at}.expect: unknown {d['expect']!r}; allowed: {', '.join(EXPECT)}")
        if ("b" in d) == ("than" in d):
            raise ParamError(f"{at}: give b (cells to compare with) or than (a value), one of them")
        metric = d.get("metric", names[0])
        a = _selection(d["a"], f"{at}.a", metric, names, shape)
        b = _selection(d["b"], f"{at}.b", metric, names, shape) if "b" in d else None
        than = d.get("than")
        if than is not None and not _is_number(than):
            raise ParamError(f"{at}.than: expected a number, got {than!r}")
        if any(c.name == d["name"] for c in out):
            raise ParamError(f"{at}.name: {d['name']!r} is declared twice")
        out.append(
            Claim(
                str(d["name"]),
                d["expect"],
                a,
                b,
                None if than is None else float(than),
                str(d.get("text", "")),
            )
        )
    return tuple(out)


def _scan(d: Any, where: str) -> Scan:
    """A scan: `path` and `values`, or `register = NAME`: the register entry's scan values
    (core.register), where the range is justified once."""
    _keys(d, where, ("path", "values", "register"), ("path",))
    if ("values" in d) == ("register" in d):
        raise ParamError(f"{where}: give values or register (an entry's scan), one of them")
    if "register" in d:
        from grasplab.app.experiments.declaring import entries

        known = {e.name: e for e in entries() if e.scan}
        if d["register"] not in known:
            allowed = ", ".join(known)
            raise ParamError(
                f"{where}.register: no scan declared for {d['register']!r}; allowed: {allowed}"
            )
        d = {**d, "values": list(known[d["register"]].scan)}
    values = d["values"]
    if not isinstance(d["path"], str) or not d["path"]:
        raise ParamError(f"{where}.path: expected a setting's path, e.g. trial.safety_factor")
    if not isinstance(values, list) or len(values) < 2:
        raise ParamError(f"{where}.values: expected a list of at least two values")
    return Scan(d["path"], tuple(values))


def _declared(d: Any, where: str) -> Declared:
    _keys(
        d, where, ("name", "value", "unit", "source", "text"), ("name", "value", "source", "text")
    )
    if d["source"] not in SOURCE_KINDS:
        allowed = ", ".join(SOURCE_KINDS)
        raise ParamError(f"{where}.source: unknown {d['source']!r}; allowed: {allowed}")
    try:
        source = Source(d["source"], str(d["text"]))
    except TypeError as e:
        raise ParamError(f"{where}.text: {e}") from None
    return Declared(str(d["name"]), d["value"], str(d.get("unit", "")), source)


def _calibrates(names: Any, where: str) -> tuple[str, ...]:
    """The register entries a calibration experiment chooses: each declared, and declared
    as calibrated (a calibrated value names its target; a paper or assumed one has none)."""
    from grasplab.app.experiments.declaring import entries
    from grasplab.core.register import REGISTER

    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        raise ParamError(f"{where}: expected a list of register entry names")
    entries()
    for n in names:
        if n not in REGISTER:
            raise ParamError(f"{where}: {n!r} is not a register entry (grasplab assumptions)")
        if REGISTER[n].source.kind != "calibrated":
            kind = REGISTER[n].source.kind
            raise ParamError(f"{where}: {n!r} is declared {kind}, not calibrated")
    return tuple(names)


def scan_assignment(path: str, value: Any) -> str:
    """The --set assignment of one scanned value (a JSON literal is a TOML one here)."""
    return f"{path}={json.dumps(value)}"


def _without_scans(declared: dict[str, Any]) -> dict[str, Any]:
    return {k: v for k, v in declared.items() if k != "scan"}


def scanned(exp: Experiment, scan: Scan, value: Any) -> Experiment:
    """The experiment with the scan's path set to value (and no scans of its own)."""
    declared = _without_scans(override(exp.declared, scan_assignment(scan.path, value)))
    return parse(declared, f"{exp.name} ({scan.path} = {value!r})")


def _key(spec: Any) -> str:
    """A run's spec as one comparable string (a spec holds dicts: not hashable)."""
    return json.dumps(dataclasses.asdict(spec), sort_keys=True, default=str)


def _effective(spec: Any) -> str:
    """_key without the fields a trial does not use: a register entry's field where the
    trial sets one of the entry's `unless` fields (the safety factor under given force
    references)."""
    from grasplab.app.experiments.declaring import entries

    d = dataclasses.asdict(spec)
    for e in entries():
        if e.uses.field in d and any(d.get(f) is not None for f in e.uses.unless):
            d[e.uses.field] = None
    return json.dumps(d, sort_keys=True, default=str)


def check_scan(exp: Experiment, scan: Scan, where: str = "scan") -> None:
    """Refuse a scan whose values all make the same trials: its path is set by every row
    or column, or by another setting that replaces it (the safety factor under given force
    references), and a claim would look robust to a value it never saw.

    Raises:
        ParamError: a value that makes no valid experiment, or a scan that changes nothing.
    """
    runs = [tuple(_effective(j.spec) for j in scanned(exp, scan, v).jobs()) for v in scan.values]
    if all(r == runs[0] for r in runs[1:]):
        raise ParamError(
            f"{where}.path: {scan.path} changes no trial of {exp.name} (its rows, columns or "
            "other settings set what it would change); scan a setting the trials use"
        )


def parse_scan(text: str) -> Scan:
    """A command line's `PATH=V1,V2,...` (each value in TOML syntax, a bare word a string).

    Raises:
        ParamError: no `=`, or fewer than two values.
    """
    path, eq, rest = text.partition("=")
    if not eq or not path:
        raise ParamError(f"scan: {text!r} is not PATH=V1,V2,...")
    try:  # a TOML array's items: numbers, quoted strings, lists
        values: list[Any] = tomllib.loads(f"v = [{rest}]")["v"]
    except tomllib.TOMLDecodeError:  # bare words: down,up,forward
        values = [item.strip() for item in rest.split(",")]
    return _scan({"path": path, "values": values}, "scan")


def _skip(d: Any, where: str, shape: tuple[int, int]) -> frozenset[tuple[int, int]]:
    ok = isinstance(d, list) and all(
        isinstance(c, list) and len(c) == 2 and all(isinstance(x, int) for x in c) for c in d
    )
    if not ok:
        raise ParamError(f"{where}: expected a list of [row, column] pairs")
    for i, j in d:
        if not (0 <= i < shape[0] and 0 <= j < shape[1]):
            raise ParamError(f"{where}: [{i}, {j}] is no cell of the {shape[0]} x {shape[1]} table")
    return frozenset((i, j) for i, j in d)


def catalogue() -> dict[str, Path]:
    """The papers' experiments shipped in the package, by name."""
    folder = resources.files(__package__).joinpath(CATALOGUE)
    out = {}
    for entry in sorted(folder.iterdir(), key=lambda e: e.name):
        if entry.name.endswith(".toml"):
            out[entry.name.removesuffix(".toml")] = Path(str(entry))
    return out


def load(ref: str) -> Experiment:
    """A shipped experiment by name (or an old alias), or a TOML file.

    Raises:
        ParamError: an unknown name, a file that does not parse, or a bad entry in it.
    """
    names = catalogue()
    name = ALIASES.get(ref, ref)
    path = names.get(name)
    if path is None:
        path = Path(ref)
        if not path.is_file():
            raise ParamError(
                f"experiment: {ref!r} is neither a shipped experiment ({', '.join(names)}) "
                "nor a file"
            )
    try:
        declared = tomllib.loads(path.read_text())
    except (OSError, tomllib.TOMLDecodeError) as e:
        raise ParamError(f"experiment: cannot read {str(path)!r}: {e}") from None
    declared = _extended(declared, path.name, names)
    exp = parse(declared, path.name)
    if path == names.get(name) and exp.name != name:
        raise ParamError(f"{path.name}: name {exp.name!r} differs from the file's")
    return exp


def _extended(declared: dict[str, Any], where: str, names: dict[str, Path]) -> dict[str, Any]:
    """A file with `extends = "NAME"`: the shipped experiment NAME's tables, then this file's
    (a sensitivity experiment is its base with [[scan]] tables and a name of its own)."""
    base = declared.get("extends")
    if base is None:
        return declared
    if base not in names:
        raise ParamError(f"{where}.extends: unknown {base!r}; allowed: {', '.join(names)}")
    parent = tomllib.loads(names[base].read_text())
    if "extends" in parent:
        raise ParamError(f"{where}.extends: {base!r} extends another experiment itself")
    return {**parent, **{k: v for k, v in declared.items() if k != "extends"}}


def override(declared: dict[str, Any], assignment: str) -> dict[str, Any]:
    """The declared tables with one setting changed: `PATH=VALUE`, PATH dotted with list
    indexes (`seeds`, `trial.preset`, `rows[0].trial.object`), VALUE in TOML syntax (a bare
    word is a string). The result is checked again by parse.

    Raises:
        ParamError: no `=`, or a path through something that is not a table or a list.
    """
    path, eq, text = assignment.partition("=")
    if not eq or not path:
        raise ParamError(f"set: {assignment!r} is not PATH=VALUE")
    try:
        value = tomllib.loads(f"v = {text}")["v"]
    except tomllib.TOMLDecodeError:
        value = text
    out = copy.deepcopy(declared)
    node: Any = out
    parts = path.replace("]", "").replace("[", ".").split(".")
    for i, part in enumerate(parts):
        last = i == len(parts) - 1
        if isinstance(node, list):
            if not part.isdigit() or int(part) >= len(node):
                raise ParamError(f"set: {path}: no entry {part!r} (it has {len(node)})")
            if last:
                node[int(part)] = value
            else:
                node = node[int(part)]
        elif isinstance(node, dict):
            if last:
                node[part] = value
            else:
                node = node.setdefault(part, {})
        else:
            raise ParamError(f"set: {path}: {'.'.join(parts[:i])} is not a table")
    return out


def load_with(ref: str, assignments: list[str]) -> Experiment:
    """load(ref) with `--set` assignments applied, in order."""
    exp = load(ref)
    if not assignments:
        return exp
    declared = exp.declared
    for a in assignments:
        declared = override(declared, a)
    return parse(declared, f"{exp.name} (with --set)")
