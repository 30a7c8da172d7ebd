"""A/B comparisons in the lab (app.batch.compare): a trial run in two configurations from the
same seeded start, in the lab's worker processes; the result and a report page."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, HTTPException, Path
from fastapi.responses import HTMLResponse

from grasplab.app.batch.compare import comparison
from grasplab.app.experiments.comparison_report import render
from grasplab.app.web import models
from grasplab.app.web.errors import error_responses
from grasplab.app.web.routes.common import READ, WRITE, Lab, job_or_404

MAX_QUEUED = 4  # comparisons queued or running at once


def router(lab: Lab) -> APIRouter:
    r = APIRouter(tags=["comparisons"])

    def job_of(job_id: int) -> Any:
        return job_or_404(lab.comparisons, job_id, "comparison")

    @r.get("/api/comparisons", responses=READ)
    def list_comparisons() -> list[dict[str, Any]]:
        """The comparisons of this session, oldest first (without their results)."""
        if lab.comparisons is None:
            return []
        return [
            {k: v for k, v in j.to_dict().items() if k != "result"} for j in lab.comparisons.list()
        ]

    @r.post("/api/comparisons", status_code=202, responses=WRITE | error_responses(429))
    def post_comparison(body: models.ComparisonIn) -> dict[str, Any]:
        """Run the trial (A, in its own configuration) and again in B's configuration, both
        from the trial's seeded start; poll GET /api/comparisons/{id} for both runs' slip
        metrics, traces and their difference B - A."""
        if lab.comparisons is None:
            raise HTTPException(503, "comparisons: this server runs no workers")
        busy = [j for j in lab.comparisons.list() if j.status in ("queued", "running")]
        if len(busy) >= MAX_QUEUED:
            raise HTTPException(
                429, f"comparisons: {len(busy)} queued or running; allowed {MAX_QUEUED} at once"
            )
        c = comparison(models.trial_spec(body.trial), models.config(body.b))
        return lab.comparisons.submit(c).to_dict()

    @r.get("/api/comparisons/{job_id}", responses=error_responses(404, 422))
    def get_comparison(job_id: int = Path(ge=1, le=2**31 - 1)) -> dict[str, Any]:
        """Its status; when done, both runs and their difference."""
        return dict(job_of(job_id).to_dict())

    @r.get("/api/comparisons/{job_id}/poses", responses=error_responses(404, 409, 422))
    def get_poses(job_id: int = Path(ge=1, le=2**31 - 1)) -> dict[str, Any]:
        """A's and B's drawn bodies' world poses from the same seeded start, at `hz` of
        simulated time (what the 3D view's ghost replays): `bodies` names them, `object`
        is the grasped object's index, and each side has `time_s` (n), `pos_m` (n x bodies
        x 3) and `quat` (n x bodies x 4, w x y z)."""
        job = job_of(job_id)
        if job.poses is None:
            why = job.status if job.result is None else "a trial diverged"
            raise HTTPException(409, f"comparison {job_id}: no poses ({why})")
        a, b = job.poses
        return {
            "hz": a.hz,
            "bodies": list(a.bodies),
            "object": a.object_body,
            "labels": list(job.comparison.labels),
            "a": a.to_dict(),
            "b": b.to_dict(),
        }

    @r.get(
        "/api/comparisons/{job_id}/report",
        responses={
            **error_responses(404, 409, 422),
            200: {"content": {"text/html": {}}, "description": "the report page"},
        },
        response_class=HTMLResponse,
    )
    def get_report(job_id: int = Path(ge=1, le=2**31 - 1)) -> HTMLResponse:
        """The comparison's report, one self-contained page."""
        job = job_of(job_id)
        if job.result is None:
            raise HTTPException(409, f"comparison {job_id}: no report yet ({job.status})")
        return HTMLResponse(render(job.result, f"A/B comparison {job_id}"))

    return r
