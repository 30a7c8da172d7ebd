"""What an experiment concludes and what it rests on: the paper's claims (one-sided comparisons
of cells), the scans of unstated values, and the register entries (core.register) it declares
or calibrates."""

from __future__ import annotations

import tomllib
from dataclasses import dataclass
from typing import Any

from grasplab.app.experiments.declaring import entries
from grasplab.app.experiments.document import Scan as ScanTable
from grasplab.app.experiments.metrics import Metric
from grasplab.app.experiments.schema import check
from grasplab.core.params import ParamError
from grasplab.core.register import Source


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


# The readers below take tables their models have checked (app.experiments.document): what
# they still check is the names of other tables and the cells inside the table.


def _indexes(v: Any, where: str, n: int) -> tuple[int, ...] | None:
    if v is None:
        return None
    items = v if isinstance(v, list) else [v]
    for x in items:
        if not x < n:
            raise ParamError(f"{where}: {x} is out of range; allowed [0, {n - 1}]")
    return tuple(items)


def _selection(
    d: dict[str, Any], where: str, metric: str, names: list[str], shape: tuple[int, int]
) -> Selection:
    name = d.get("metric") or metric
    if name not in names:
        raise ParamError(f"{where}.metric: unknown {name!r}; allowed: {', '.join(names)}")
    rows = _indexes(d.get("rows"), f"{where}.rows", shape[0])
    cols = _indexes(d.get("columns"), f"{where}.columns", shape[1])
    return Selection(str(name), rows, cols)


def read_claims(
    entries: list[dict[str, Any]], where: str, metrics: tuple[Metric, ...], shape: tuple[int, int]
) -> tuple[Claim, ...]:
    names = [m.name for m in metrics]
    out: list[Claim] = []
    for k, d in enumerate(entries):
        at = f"{where}[{k}]"
        metric = d.get("metric") or names[0]
        a = _selection(d["a"], f"{at}.a", metric, names, shape)
        b = _selection(d["b"], f"{at}.b", metric, names, shape) if "b" in d else None
        than = d.get("than")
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


def read_scan(d: dict[str, Any]) -> Scan:
    """A scan: `path` and `values`, or `register = NAME`: the register entry's scan values
    (core.register), where the range is justified once."""
    if "register" in d:
        known = {e.name: e for e in entries() if e.scan}
        return Scan(d["path"], tuple(known[d["register"]].scan))
    return Scan(d["path"], tuple(d["values"]))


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
    d = {"path": path, "values": values}
    check(ScanTable, d, "scan")
    return read_scan(d)


def read_declared(d: dict[str, Any], where: str) -> Declared:
    try:
        source = Source(d["source"], str(d["text"]))
    except TypeError as e:
        raise ParamError(f"{where}.text: {e}") from None
    return Declared(str(d["name"]), d["value"], str(d.get("unit", "")), source)
