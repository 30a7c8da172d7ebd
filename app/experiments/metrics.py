"""What an experiment measures and draws: its `[[metrics]]` (a per-trial value, its statistic
and the paper's numbers beside it) and its `[[plots]]`."""

from __future__ import annotations

import fnmatch
from dataclasses import dataclass
from typing import Any

from grasplab.app.batch.trial import LAW_PREFIX
from grasplab.app.experiments.checks import check_keys, count_or_none
from grasplab.app.experiments.values import LEARNING_VALUES, VALUES
from grasplab.app.rig import SERIES_COLUMNS
from grasplab.core.params import ParamError

# mean (SD), percent of a 0/1 value, its count; and order statistics of the cell's trials, the
# largest and smallest two (seed 002 Fig. 5 shows a grid's best and worst grasps).
STATS = ("mean", "percent", "count", "largest", "second-largest", "smallest", "second-smallest")
ORDER_STATS = {"largest": -1, "second-largest": -2, "smallest": 0, "second-smallest": 1}
PLOT_KINDS = ("bars", "traces", "costs", "grid")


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


def read_metric(d: Any, where: str, shape: tuple[int, int], kind: str = "trials") -> Metric:
    allowed_keys: tuple[str, ...] = ("name", "of", "stat", "label", "scale", "where", "paper")
    allowed_keys += ("paper_n", "agreement", "why")
    check_keys(d, where, allowed_keys, ("name", "of"))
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
        n = count_or_none(v, where)
        return tuple((n,) * shape[1] for _ in range(shape[0]))
    if len(v) != shape[0] or not all(isinstance(r, list) and len(r) == shape[1] for r in v):
        raise ParamError(f"{where}: expected a count, or {shape[0]} rows of {shape[1]} counts")
    return tuple(
        tuple(count_or_none(x, f"{where}[{i}][{j}]") for j, x in enumerate(r))
        for i, r in enumerate(v)
    )


def read_plot(d: Any, where: str, metrics: tuple[Metric, ...], shape: tuple[int, int]) -> Plot:
    check_keys(d, where, ("kind", "metric", "row", "column", "seed", "series", "title"), ("kind",))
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
