"""results.json's content: each cell's statistics beside the paper's numbers and their
agreement, the claims' verdicts, and the scans' per value."""

from __future__ import annotations

import json
import math
from typing import Any

import numpy as np

from grasplab.app.experiments import agreement
from grasplab.app.experiments.cells import CellJob
from grasplab.app.experiments.claims import Scan
from grasplab.app.experiments.experiment import Experiment
from grasplab.app.experiments.metrics import ORDER_STATS, Metric
from grasplab.app.experiments.tasks import Task, version
from grasplab.app.experiments.values import trial_values

FORMAT = "grasplab-experiment-1"


def _merged_settings(exp: Experiment, i: int, j: int) -> dict[str, Any]:
    """A cell's declared settings: [trial], then the row's, then the column's."""
    d = {**exp.trial, **exp.rows[i].trial, **exp.columns[j].trial}
    return json.loads(json.dumps(d))


def _stats(metric: Metric, xs: list[float]) -> dict[str, Any]:
    """mean: mean, SD, n; percent: 100 x the mean of a 0/1 value; count: its sum; an order
    statistic: that trial's value."""
    finite = [x * metric.scale for x in xs if math.isfinite(x)]
    n = len(finite)
    factor = 100.0 if metric.stat == "percent" else 1.0
    if metric.stat in ORDER_STATS:  # one trial's value: no SD
        at = ORDER_STATS[metric.stat]
        ranked = sorted(finite)
        x = ranked[at] if len(ranked) > (at if at >= 0 else -at - 1) else math.nan
        return {"mean": _finite_or_none(x), "sd": None, "n": n, "missing": len(xs) - n}
    if metric.stat == "count":
        mean = float(np.sum(finite))
    else:
        mean = float(np.mean(finite)) * factor if n else math.nan
    sd = None
    if n > 1 and metric.stat != "count":
        sd = float(np.std(finite, ddof=1)) * factor
    return {"mean": _finite_or_none(mean), "sd": sd, "n": n, "missing": len(xs) - n}


def _finite_or_none(x: float) -> float | None:
    return x if math.isfinite(x) else None


def aggregate(
    exp: Experiment,
    jobs: list[CellJob],
    tasks: list[Task],
    entries: dict[str, dict[str, Any]],
) -> dict[str, Any]:
    """results.json's content (without the run's wall-clock figures)."""
    by_cell: dict[tuple[int, int], list[dict[str, float]]] = {}
    outcomes: dict[tuple[int, int], list[str]] = {}
    keys: dict[tuple[int, int], list[str]] = {}
    for job, task in zip(jobs, tasks, strict=True):
        e = entries[task.key]
        values = trial_values(e, exp.kind)
        by_cell.setdefault((job.row, job.column), []).append(values)
        outcomes.setdefault((job.row, job.column), []).append(e["result"]["outcome"])
        keys.setdefault((job.row, job.column), []).append(task.key)
    judged, claims = agreement.evaluate(exp, metric_values(exp, by_cell))
    cells = []
    for i, row in enumerate(exp.rows):
        for j, col in enumerate(exp.columns):
            vals = by_cell.get((i, j), [])
            metrics = {}
            for m in exp.metrics:
                s = _stats(m, _raw(m, vals))
                paper = m.paper[i][j] if m.paper is not None else None
                s["paper"] = None if paper is None else {"mean": paper[0], "sd": paper[1]}
                s["paper"] = s["paper"] and {**s["paper"], "n": exp.paper_trials(m, i, j)}
                if (i, j) in judged:
                    s["agreement"] = judged[i, j][m.name]
                metrics[m.name] = s
            cells.append(
                {
                    "row": i,
                    "column": j,
                    "row_label": row.label,
                    "column_label": col.label,
                    "trials": len(vals),
                    "skipped": (i, j) in exp.skip,
                    "outcomes": outcomes.get((i, j), []),
                    "keys": keys.get((i, j), []),
                    "settings": _merged_settings(exp, i, j),
                    "metrics": metrics,
                }
            )
    return {
        "format": FORMAT,
        "name": exp.name,
        "kind": exp.kind,
        "paper": exp.paper,
        "figure": exp.figure,
        "measures": exp.measures,
        "calibrates": list(exp.calibrates),
        "version": version(),
        "experiment": exp.declared,
        "trials": len(jobs),
        "metrics": [
            {
                "name": m.name,
                "of": m.of,
                "stat": m.stat,
                "label": m.title,
                "scale": m.scale,
                "where": m.where,
            }
            for m in exp.metrics
        ],
        "cells": cells,
        "claims": claims,
        "agreement": {"alpha": agreement.ALPHA, **agreement.totals(cells)},
    }


def metric_values(
    exp: Experiment, by_cell: dict[tuple[int, int], list[dict[str, float]]]
) -> agreement.CellValues:
    """Each cell's trial values per metric: `where` applied, scaled, the missing dropped."""
    out: agreement.CellValues = {}
    for cell, vals in by_cell.items():
        out[cell] = {}
        for m in exp.metrics:
            out[cell][m.name] = [x * m.scale for x in _raw(m, vals) if math.isfinite(x)]
    return out


def _raw(m: Metric, vals: list[dict[str, float]]) -> list[float]:
    """A metric's value of each trial that its `where` keeps, unscaled (NaN where missing)."""
    return [v.get(m.of, math.nan) for v in vals if m.where is None or v.get(m.where) == 1.0]


def add_scans(results: dict[str, Any], runs: list[tuple[Scan, list[dict[str, Any]]]]) -> None:
    """The scans into the base run's results: per scan its values' cells, claims and
    totals; per claim whether it holds for every value, and for which."""
    results["scans"] = [
        {
            "path": sc.path,
            "values": list(sc.values),
            "cells": [r["cells"] for r in per],
            "claims": [r["claims"] for r in per],
            "agreement": [r["agreement"] for r in per],
        }
        for sc, per in runs
    ]
    for k, c in enumerate(results["claims"]):
        c["per_value"] = [
            {
                "path": sc.path,
                "value": v,
                **brief(r["claims"][k]),
            }
            for sc, per in runs
            for v, r in zip(sc.values, per, strict=True)
        ]
        c["holds_for_every_value"] = all(x["holds"] is True for x in c["per_value"])
        c["holds_for"] = [
            {"path": x["path"], "value": x["value"]} for x in c["per_value"] if x["holds"] is True
        ]


def brief(c: dict[str, Any]) -> dict[str, Any]:
    return {
        "holds": c["holds"],
        "verdict": c["verdict"],
        "p": c["p"],
        "p_opposite": c.get("p_opposite"),
    }
