"""Headless trials posted to the server: each runs in a worker process."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, HTTPException, Path

from grasplab.app.web import models
from grasplab.app.web.errors import error_responses
from grasplab.app.web.routes.common import WRITE, Lab


def router(lab: Lab) -> APIRouter:
    r = APIRouter(tags=["trials"])
    jobs = lab.jobs

    @r.get("/api/trials")
    def list_trials() -> list[dict[str, Any]]:
        return [] if jobs is None else [j.to_dict() for j in jobs.list()]

    @r.post("/api/trials", status_code=202, responses=WRITE | error_responses(429))
    def post_trial(body: models.TrialIn) -> dict[str, Any]:
        """Run one trial in a worker process (`controller` names the law, whose parameters
        and presets the request may set); poll GET /api/trials/{id} for its result."""
        if jobs is None:
            raise HTTPException(503, "trials: this server runs no trial workers")
        try:
            job = jobs.submit(models.trial_spec(body))
        except OverflowError as e:
            raise HTTPException(429, str(e)) from None
        return job.to_dict()

    @r.get("/api/trials/{trial_id}", responses=error_responses(404, 422))
    def get_trial(trial_id: int = Path(ge=1, le=2**31 - 1)) -> dict[str, Any]:
        if jobs is None:
            raise HTTPException(404, f"trial {trial_id}: not found; this server runs no trials")
        try:
            return jobs.get(trial_id).to_dict()
        except KeyError as e:
            raise HTTPException(404, str(e.args[0])) from None

    return r
