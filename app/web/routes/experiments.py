"""Experiments in the lab: a shipped one by name or a posted spec (app.experiments.spec) runs
in the lab's worker processes; its progress, then its results and its report."""

from __future__ import annotations

import asyncio
import multiprocessing
import threading
from concurrent.futures import Executor, Future, ProcessPoolExecutor
from typing import Any

from fastapi import APIRouter, HTTPException, Path, Request
from fastapi.responses import HTMLResponse

from grasplab.app.experiments.spec import catalogue, load, tables
from grasplab.app.web import models
from grasplab.app.web.errors import error_responses
from grasplab.app.web.routes.common import (
    READ,
    WRITE,
    Lab,
    body_of,
    job_or_404,
    read_json,
    validate,
)
from grasplab.core.params import ParamError

MAX_QUEUED = 4  # experiments queued or running at once
CATALOGUE_TIMEOUT_S = 120.0


def catalogue_listing() -> list[dict[str, Any]]:
    """The shipped experiments: name, paper, figure, what they measure, trial count (reading
    the 28 files expands every trial: seconds of CPU, run in a process of its own)."""
    out = []
    for name in catalogue():
        exp = load(name)
        out.append(
            {
                "name": name,
                "paper": exp.paper,
                "figure": exp.figure,
                "measures": exp.measures,
                "trials": exp.trial_count,
            }
        )
    return out


class _Listing:
    """The catalogue's listing, read once in a worker process (not a thread of the lab's:
    seconds under the GIL would make the engine drop ticks): the lab's workers, else a
    spawned process of its own; started when the router is made for a lab with
    experiment workers, and again after a failure."""

    def __init__(self, workers: Executor | None = None) -> None:
        self._future: Future[list[dict[str, Any]]] | None = None
        self._lock = threading.Lock()
        self._workers = workers

    def future(self) -> Future[list[dict[str, Any]]]:
        with self._lock:
            fut = self._future
            if fut is None or (fut.done() and fut.exception() is not None):
                if self._workers is not None:
                    fut = self._future = self._workers.submit(catalogue_listing)
                    return fut
                pool = ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn"))
                fut = self._future = pool.submit(catalogue_listing)
                pool.shutdown(wait=False)  # the process ends with its one job
            return fut


def router(lab: Lab) -> APIRouter:
    r = APIRouter(tags=["experiments"])
    # In the lab's workers, in a lane of its own: it waits for no experiment's trials.
    listing = _Listing(
        None if lab.experiments is None else lab.experiments.lane.pool.lane("catalogue")
    )
    if lab.experiments is not None:
        listing.future()  # ready by the time someone asks

    @r.get("/api/experiments", responses=READ)
    def list_experiments() -> list[dict[str, Any]]:
        """The experiments run in this session, oldest first (without their results)."""
        if lab.experiments is None:
            return []
        return [
            {k: v for k, v in j.to_dict().items() if k != "results"} for j in lab.experiments.list()
        ]

    @r.get("/api/experiment-catalogue", responses=READ)
    async def list_catalogue() -> list[dict[str, Any]]:
        """The papers' experiments shipped with the lab: name, paper, figure, trial count."""
        fut = asyncio.wrap_future(listing.future())
        try:
            return await asyncio.wait_for(asyncio.shield(fut), CATALOGUE_TIMEOUT_S)
        except TimeoutError:
            raise HTTPException(503, "experiment-catalogue: still being read; retry") from None

    @r.post(
        "/api/experiments",
        status_code=202,
        responses={**WRITE, **error_responses(429)},
        openapi_extra=body_of({"experiment": models.ExperimentIn}),
    )
    async def post_experiment(request: Request) -> dict[str, Any]:
        """Run a shipped experiment ({"name": ...}) or a posted one ({"spec": {...}}, the
        tables of an experiment file as JSON, under their schema); poll GET
        /api/experiments/{id}. The tables are read in a worker: what their schema cannot
        say (a paper matrix of the wrong shape, a cell outside the table, settings that do
        not fit together, more than the lab's trials) fails the job, its error naming the
        entry."""
        if lab.experiments is None:
            raise HTTPException(503, "experiments: this server runs no experiment workers")
        raw = await read_json(request)
        body = validate(models.ExperimentIn, raw)
        if ("name" in body) == ("spec" in body):
            raise ParamError("name: give either name (a shipped experiment) or spec, not both")
        busy = [j for j in lab.experiments.list() if j.status in ("queued", "running")]
        if len(busy) >= MAX_QUEUED:
            raise HTTPException(
                429, f"experiments: {len(busy)} queued or running; allowed {MAX_QUEUED} at once"
            )
        declared, where = tables(body["name"]) if "name" in body else (raw["spec"], "spec")
        return lab.experiments.submit(declared, where).to_dict()

    @r.get("/api/experiments/{job_id}", responses=error_responses(404, 422))
    def get_experiment(job_id: int = Path(ge=1, le=2**31 - 1)) -> dict[str, Any]:
        """Its progress; when done, its results (results.json) and its report's URL."""
        return _job(lab, job_id).to_dict()

    @r.delete("/api/experiments/{job_id}", responses=error_responses(401, 404, 422))
    def cancel_experiment(job_id: int = Path(ge=1, le=2**31 - 1)) -> dict[str, Any]:
        """Stop it after the trials under way (their results stay cached in its folder)."""
        job = _job(lab, job_id)
        job.cancel.set()
        return {k: v for k, v in job.to_dict().items() if k != "results"}

    @r.get(
        "/api/experiments/{job_id}/report",
        responses={
            **error_responses(404, 409, 422),
            200: {"content": {"text/html": {}}, "description": "the report page"},
        },
        response_class=HTMLResponse,
    )
    def get_report(job_id: int = Path(ge=1, le=2**31 - 1)) -> HTMLResponse:
        """The experiment's report, one self-contained page."""
        job = _job(lab, job_id)
        page = job.out / "report.html"
        if job.results is None or not page.is_file():
            raise HTTPException(409, f"experiment {job_id}: no report yet ({job.status})")
        return HTMLResponse(page.read_text())

    return r


def _job(lab: Lab, job_id: int) -> Any:
    return job_or_404(lab.experiments, job_id, "experiment")
