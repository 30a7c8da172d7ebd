"""An experiment: its declared parts, its runs (rows x columns x repetitions) and `parse`,
which builds it from a file's tables and checks every trial. A scan's variants are the
experiment parsed again with one setting changed, so they are made here too (`scanned`)."""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass
from typing import Any

from grasplab.app.batch.learningspec import LearningSpec
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.experiments.cells import (
    Axis,
    CellJob,
    PosesSpec,
    Prepared,
    cell_settings,
    count_or_none,
    learning_spec,
    read_axis,
    read_learn,
    read_skip,
    trial_spec,
)
from grasplab.app.experiments.claims import (
    Claim,
    Declared,
    Scan,
    read_claims,
    read_declared,
    read_scan,
)
from grasplab.app.experiments.declaring import entries
from grasplab.app.experiments.document import check_file
from grasplab.app.experiments.metrics import Metric, Plot, read_metric, read_plot
from grasplab.app.experiments.override import override, scan_assignment
from grasplab.app.experiments.values import VALUES
from grasplab.core.params import ParamError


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
                    d = cell_settings(self.trial, row, col, k, seed)
                    spec: TrialSpec | LearningSpec = (
                        learning_spec(d, where, cpgs)
                        if self.kind == "learning"
                        else trial_spec(d, where, cpgs, poses)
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


def parse(declared: dict[str, Any], where: str) -> Experiment:
    """An Experiment from a file's tables; raises ParamError naming the bad entry. The
    tables are checked against their models first (app.experiments.document), so what is
    read below is of the declared shape; what relates one table to another is checked here
    and by the modules that read each part."""
    declared = check_file(declared, where)  # its values in their declared types
    if "extends" in declared:  # its tables are the shipped one's, then its own: spec.load
        raise ParamError(f"{where}.extends: read it with the experiment it extends")
    seeds = declared.get("seeds", 1)
    seed_list = tuple(range(seeds)) if isinstance(seeds, int) else tuple(seeds)
    kind = declared.get("kind", "trials")
    trial = dict(declared.get("trial", {}))
    learn = read_learn(declared.get("learn", []), f"{where}.learn")
    row_axes = tuple(read_axis(r, f"{where}.rows[{i}]") for i, r in enumerate(declared["rows"]))
    cols = declared.get("columns", [{"label": "all"}])
    col_axes = tuple(read_axis(c, f"{where}.columns[{j}]") for j, c in enumerate(cols))
    shape = (len(row_axes), len(col_axes))
    skip = read_skip(declared.get("skip", []), f"{where}.skip", shape)
    metrics = tuple(
        read_metric(m, f"{where}.metrics[{i}]", shape, kind)
        for i, m in enumerate(declared["metrics"])
    )
    plots = tuple(
        read_plot(p, f"{where}.plots[{i}]", metrics, shape)
        for i, p in enumerate(declared.get("plots", []))
    )
    claims = read_claims(declared.get("claims", []), f"{where}.claims", metrics, shape)
    scans = tuple(read_scan(x) for x in declared.get("scan", []))
    assumptions = tuple(
        read_declared(x, f"{where}.assumptions[{k}]")
        for k, x in enumerate(declared.get("assumptions", []))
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
        paper_n=count_or_none(declared.get("paper_n")),
        claims=claims,
        scans=scans,
        assumptions=assumptions,
        calibrates=tuple(declared.get("calibrates", [])),
    )
    for k, sc in enumerate(scans):  # each scanned value must make a valid experiment
        check_scan(exp, sc, f"{where}.scan[{k}]")
    exp.jobs()  # every trial checked now, before anything runs
    return exp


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
