"""What an experiment concludes and what it rests on: the paper's claims (one-sided comparisons
of cells), the scans of unstated values, and the register entries (core.register) it declares
or calibrates."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from typing import Any

from grasplab.app.experiments.checks import check_keys, indexes, is_number
from grasplab.app.experiments.declaring import entries
from grasplab.app.experiments.metrics import Metric
from grasplab.core.params import ParamError
from grasplab.core.register import KINDS as SOURCE_KINDS
from grasplab.core.register import REGISTER, Source

EXPECT = ("less", "greater")  # a claim's direction: the first selection's values below the other's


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


def _selection(
    d: Any, where: str, metric: str, names: list[str], shape: tuple[int, int]
) -> Selection:
    check_keys(d, where, ("metric", "rows", "columns"))
    name = d.get("metric", metric)
    if name not in names:
        raise ParamError(f"{where}.metric: unknown {name!r}; allowed: {', '.join(names)}")
    rows = indexes(d.get("rows"), f"{where}.rows", shape[0])
    cols = indexes(d.get("columns"), f"{where}.columns", shape[1])
    return Selection(str(name), rows, cols)


def read_claims(
    entries: Any, where: str, metrics: tuple[Metric, ...], shape: tuple[int, int]
) -> tuple[Claim, ...]:
    if not isinstance(entries, list):
        raise ParamError(f"{where}: expected [[claims]] tables")
    names = [m.name for m in metrics]
    out: list[Claim] = []
    for k, d in enumerate(entries):
        at = f"{where}[{k}]"
        check_keys(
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
        if than is not None and not is_number(than):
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


def read_scan(d: Any, where: str) -> Scan:
    """A scan: `path` and `values`, or `register = NAME`: the register entry's scan values
    (core.register), where the range is justified once."""
    check_keys(d, where, ("path", "values", "register"), ("path",))
    if ("values" in d) == ("register" in d):
        raise ParamError(f"{where}: give values or register (an entry's scan), one of them")
    if "register" in d:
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
    return read_scan({"path": path, "values": values}, "scan")


def read_declared(d: Any, where: str) -> Declared:
    check_keys(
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


def read_calibrates(names: Any, where: str) -> tuple[str, ...]:
    """The register entries a calibration experiment chooses: each declared, and declared
    as calibrated (a calibrated value names its target; a paper or assumed one has none)."""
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
