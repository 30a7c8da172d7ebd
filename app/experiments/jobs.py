"""Experiments started from the live lab (app.batch.background): the runner's trials in the
lab's worker processes, each run in a folder of the lab's results folder, its report served
by the lab."""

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
from grasplab.app.experiments.spec import Experiment


@dataclass
class ExperimentJob(Job):
    experiment: Experiment | None = None
    out: Path = field(default_factory=Path)
    progress: runner.Progress = field(default_factory=lambda: runner.Progress(0, 0, 0, 0))
    results: dict[str, Any] | None = None

    def to_dict(self) -> dict[str, Any]:
        exp = self.experiment
        assert exp is not None
        p = self.progress
        total = p.total or exp.trial_count
        d: dict[str, Any] = {
            "id": self.id,
            "status": self.status,
            "name": exp.name,
            "paper": exp.paper,
            "figure": exp.figure,
            "measures": exp.measures,
            "submitted": self.submitted,
            "finished": self.finished,
            "trials": total,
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

    def submit(self, exp: Experiment) -> ExperimentJob:
        n = self.next_id()
        job = ExperimentJob(n, time.time(), experiment=exp, out=self.folder / f"{n}-{exp.name}")
        return self.enqueue(job)

    def run_job(self, job: ExperimentJob, pool: Executor) -> None:
        assert job.experiment is not None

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
