"""Experiments started from the live lab (app.batch.background): the runner's trials in the
lab's worker processes, each run in a folder of the lab's results folder, its report served
by the lab.

A request's tables are accepted once their schema holds (app.experiments.document, checked
by the web route) and read in a worker: expanding and checking every trial takes seconds of
CPU that the server process's engine thread must not lose. What the schema cannot say (a
paper matrix of the wrong shape, a cell index outside the table, settings that do not fit
together, more trials than the lab runs) fails the job with the entry it names, as a trial
that fails is reported failed."""

from __future__ import annotations

import tempfile
import time
from concurrent.futures import Executor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from grasplab.app.batch.background import BackgroundJobs, Job
from grasplab.app.batch.pool import WorkerPool
from grasplab.app.experiments import runner
from grasplab.app.experiments.spec import Experiment, read
from grasplab.core.params import ParamError

# A posted experiment runs in the lab's few workers: bounded, as every request is.
MAX_TRIALS = 2000
# Its trials are expanded one by one to be checked: bounded before that, from the raw
# tables, so that a huge table costs a worker nothing (the base run's trials times the
# scans' values is what the expansion visits).
MAX_EXPANDED = 20 * MAX_TRIALS


def _count(x: object, default: int = 1) -> int:
    return len(x) if isinstance(x, list) else default


def planned_trials(declared: dict[str, Any]) -> int | None:
    """The trials of a request's tables, counted before they are read (None where it
    extends another experiment: its tables are not all here)."""
    if "rows" not in declared:
        return None
    seeds = declared.get("seeds", 1)
    n_seeds = seeds if isinstance(seeds, int) else _count(seeds)
    cells = _count(declared["rows"]) * _count(declared.get("columns"))
    return max(cells - len({tuple(c) for c in declared.get("skip", [])}), 0) * n_seeds


def expansion_bound(declared: dict[str, Any]) -> int:
    """An upper bound of the runs reading the tables expands: the cells times the seeds,
    times one plus the scans' values."""
    base = planned_trials(declared) or 0
    values = sum(_count(sc.get("values"), 0) for sc in declared.get("scan", []))
    return base * (1 + values)


def read_request(declared: dict[str, Any], where: str) -> Experiment:
    """A request's experiment, read and checked in a worker.

    Raises:
        ParamError: an entry the tables' schema allows that does not fit the rest, or more
            trials than the lab runs.
    """
    if (size := expansion_bound(declared)) > MAX_EXPANDED:
        raise ParamError(
            f"{where}: up to {size} trials to check is too many for the lab; allowed up to "
            f"{MAX_TRIALS} trials (run larger ones with grasplab experiment run)"
        )
    exp = read(declared, where)
    count = exp.trial_count + exp.scan_trial_count()  # a scan runs the table per value
    if count > MAX_TRIALS:
        raise ParamError(
            f"{where}: {count} trials is too many for the lab; allowed up to "
            f"{MAX_TRIALS} (run larger ones with grasplab experiment run)"
        )
    return exp


@dataclass
class ExperimentJob(Job):
    declared: dict[str, Any] = field(default_factory=dict)  # the request's tables
    where: str = "spec"  # what its errors call it
    experiment: Experiment | None = None  # once read
    out: Path = field(default_factory=Path)
    progress: runner.Progress = field(default_factory=lambda: runner.Progress(0, 0, 0, 0))
    results: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        exp, d0 = self.experiment, self.declared
        p = self.progress
        total = p.total or (exp.trial_count if exp else planned_trials(d0))
        d: dict[str, Any] = {
            "id": self.id,
            "status": self.status,
            "name": exp.name if exp else str(d0.get("name", "")),
            "paper": exp.paper if exp else str(d0.get("paper", "")),
            "figure": exp.figure if exp else str(d0.get("figure", "")),
            "measures": exp.measures if exp else str(d0.get("measures", "")),
            "submitted": self.submitted,
            "finished": self.finished,
            "trials": total,  # null until read, where the tables extend another's
            "done": p.done,
            "cached": p.cached,
            "failed": p.failed,
            "progress": p.done / total if total else 0.0,
        }
        if self.results is not None:
            d["results"] = self.results
            d["report"] = f"/api/experiments/{self.id}/report"
        if self.error:
            d["error"] = self.error
        return d


class ExperimentJobs(BackgroundJobs[ExperimentJob]):
    """The lab's experiments, one at a time, trials in the lab's worker pool.

    folder: where each run's output folder goes (default: a temporary folder of this
    server's, gone with the machine's temporary files)."""

    kind = "experiment"

    def __init__(self, pool: WorkerPool, folder: Path | None = None) -> None:
        super().__init__(pool)
        self.folder = folder or Path(tempfile.mkdtemp(prefix="grasplab-experiments-"))

    def submit(self, declared: dict[str, Any], where: str = "spec") -> ExperimentJob:
        """Queue an experiment's tables (their schema checked): read in a worker, then run."""
        job = ExperimentJob(self.next_id(), time.time(), declared=declared, where=where)
        return self.enqueue(job)

    def run_job(self, job: ExperimentJob, pool: Executor) -> None:
        job.experiment = exp = pool.submit(read_request, job.declared, job.where).result()
        job.out = self.folder / f"{job.id}-{exp.name}"

        def on_trial(p: runner.Progress) -> None:
            job.progress = runner.Progress(p.done, p.total, p.cached, p.failed)

        job.results = runner.run(
            job.experiment,
            job.out,
            workers=self.workers,
            executor=pool,
            on_trial=on_trial,
            stop=job.cancel.is_set,
        )
