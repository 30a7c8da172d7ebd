"""trials.csv: one row per trial of a run, its cell, seed, key, outcome and values; read back
to judge a finished run again (app.experiments.review)."""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

from grasplab.app.experiments.cells import CellJob
from grasplab.app.experiments.experiment import Experiment
from grasplab.app.experiments.tasks import Task
from grasplab.app.experiments.values import WALL, trial_values


def write_trials_csv(
    path: Path,
    exp: Experiment,
    jobs: list[CellJob],
    tasks: list[Task],
    entries: dict[str, dict[str, Any]],
) -> None:
    """One row per trial: its cell, seed, key, outcome and every value; wall time last."""
    rows = []
    for job, task in zip(jobs, tasks, strict=True):
        e = entries[task.key]
        values = trial_values(e, exp.kind)
        rows.append((job, task, e, values))
    names = sorted({n for *_, v in rows for n in v} - {WALL})
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        head = ["row", "column", "row_label", "column_label", "repetition", "seed", "key"]
        w.writerow([*head, "outcome", "failure_reason", *names, "wall_s"])
        for job, task, e, values in rows:
            w.writerow(
                [job.row, job.column, exp.rows[job.row].label, exp.columns[job.column].label]
                + [job.repetition, job.spec.seed, task.key, e["result"]["outcome"]]
                + [e["result"].get("failure_reason", "")]
                + [_csv_num(values.get(n, math.nan)) for n in names]
                + [f"{e['wall_s']:.3f}"]
            )


def _csv_num(x: float) -> str:
    return "" if not math.isfinite(x) else repr(float(x))


def read_trials_csv(path: Path) -> dict[tuple[int, int], list[dict[str, float]]]:
    """trials.csv's values per cell (empty fields as NaN): what the cells were judged on."""
    out: dict[tuple[int, int], list[dict[str, float]]] = {}
    fixed = {"row", "column", "row_label", "column_label", "repetition", "seed", "key"}
    fixed |= {"outcome", "failure_reason"}
    with path.open(newline="") as fh:
        for r in csv.DictReader(fh):
            values = {k: float(v) if v != "" else math.nan for k, v in r.items() if k not in fixed}
            out.setdefault((int(r["row"]), int(r["column"])), []).append(values)
    return out
