"""Learning jobs: seed 000's CPG learned by PIBB off the engine thread, their progress and
cost curve; a finished job's parameters go on the live hand with PUT /api/references."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, HTTPException, Path, Request

from grasplab.app.batch.learningspec import LearningSpec
from grasplab.app.web import models
from grasplab.app.web.errors import error_responses
from grasplab.app.web.routes.common import WRITE, Lab, body_of, read_json, validate


def router(lab: Lab) -> APIRouter:
    r = APIRouter(tags=["learning"])

    @r.get("/api/learning")
    def list_learning() -> list[dict[str, Any]]:
        return [] if lab.learning is None else [j.to_dict() for j in lab.learning.list()]

    @r.post(
        "/api/learning",
        status_code=202,
        responses=WRITE,
        openapi_extra=body_of({"learning": models.LEARNING_IN}),
    )
    async def post_learning(request: Request) -> dict[str, Any]:
        """Start learning the CPG for an object and grasp (PIBB, K rollouts per period, in
        worker processes); poll GET /api/learning/{id}."""
        if lab.learning is None:
            raise HTTPException(503, "learning: this server runs no learning workers")
        body = validate(models.LEARNING_IN, await read_json(request))
        return lab.learning.submit(LearningSpec(**body)).to_dict()

    @r.get("/api/learning/{job_id}", responses=error_responses(404, 422))
    def get_learning(job_id: int = Path(ge=1, le=2**31 - 1)) -> dict[str, Any]:
        if lab.learning is None:
            raise HTTPException(404, f"learning job {job_id}: not found; no learning here")
        try:
            return lab.learning.get(job_id).to_dict()
        except KeyError as e:
            raise HTTPException(404, str(e.args[0])) from None

    return r
