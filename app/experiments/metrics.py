"""What an experiment measures and draws: its `[[metrics]]` (a per-trial value, its statistic
and the paper's numbers beside it) and its `[[plots]]`."""

from __future__ import annotations

import fnmatch
from dataclasses import dataclass
from typing import Any

from grasplab.app.batch.trial import LAW_PREFIX
from grasplab.app.experiments.cells import count_or_none
from grasplab.app.rig import SERIES_COLUMNS
from grasplab.core.params import ParamError

# The order statistics of STATS (app.experiments.schema): the cell's largest and smallest two
# (seed 002 Fig. 5 shows a grid's best and worst grasps).
ORDER_STATS = {"largest": -1, "second-largest": -2, "smallest": 0, "second-smallest": 1}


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


def _paper_cell(v: Any) -> tuple[float, float | None] | None:
    if v == "":
        return None
    if isinstance(v, list):
        return (float(v[0]), float(v[1]))
    return (float(v), None)


# The readers below take tables their models have checked (app.experiments.document): what
# they still check is the table's shape and the names of other tables.


def read_metric(d: dict[str, Any], where: str, shape: tuple[int, int], kind: str) -> Metric:
    paper = None
    if "paper" in d:
        rows = d["paper"]
        if len(rows) != shape[0]:
            raise ParamError(f"{where}.paper: expected {shape[0]} rows (one per [[rows]])")
        out = []
        for i, r in enumerate(rows):
            if len(r) != shape[1]:
                raise ParamError(
                    f"{where}.paper[{i}]: expected {shape[1]} values (one per [[columns]])"
                )
            out.append(tuple(_paper_cell(v) for v in r))
        paper = tuple(out)
    compare = d.get("agreement", "test")
    if compare == "none" and not str(d.get("why", "")).strip():
        raise ParamError(f'{where}.why: required with agreement = "none" (why not compared)')
    return Metric(
        str(d["name"]),
        str(d["of"]),
        d.get("stat", "mean"),
        str(d.get("label", "")),
        float(d.get("scale", 1.0)),
        d.get("where"),
        paper,
        _paper_n(d.get("paper_n"), f"{where}.paper_n", shape),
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
        n = count_or_none(v)
        return tuple((n,) * shape[1] for _ in range(shape[0]))
    if len(v) != shape[0] or not all(len(r) == shape[1] for r in v):
        raise ParamError(f"{where}: expected a count, or {shape[0]} rows of {shape[1]} counts")
    return tuple(tuple(count_or_none(x) for x in r) for r in v)


def _metric_name(d: dict[str, Any], where: str, names: list[str]) -> str:
    if d["metric"] not in names:
        raise ParamError(f"{where}.metric: unknown {d['metric']!r}; allowed: {', '.join(names)}")
    return str(d["metric"])


def read_plot(
    d: dict[str, Any], where: str, metrics: tuple[Metric, ...], shape: tuple[int, int]
) -> Plot:
    kind, title = d["kind"], str(d.get("title", ""))
    names = [m.name for m in metrics]
    if kind in ("bars", "grid"):  # grid: each trial's start offset by layer (seed 002)
        return Plot(kind, metric=_metric_name(d, where, names), title=title)
    if kind == "costs":  # a learning experiment's cost curves, one per cell (seed 000 Fig. 9)
        return Plot(kind, title=title)
    row, col, rep = d.get("row", 0), d.get("column", 0), d.get("seed", 0)
    for key, value, n in (("row", row, shape[0]), ("column", col, shape[1])):
        if not value < n:
            raise ParamError(f"{where}.{key}: {value} is out of range; allowed [0, {n - 1}]")
    series = d["series"]
    plot = Plot(kind, row=row, column=col, seed=rep, series=tuple(series), title=title)
    if len(plot.columns()) < 2 and not plot.law_patterns():
        raise ParamError(
            f"{where}.series: {series} match no recorded column; allowed: "
            + ", ".join(SERIES_COLUMNS)
            + f", or {LAW_PREFIX}KEY for an entry of the law's state"
        )
    return plot
