"""Where the fingers' references x_ds come from: the planner, a CPG (a Table 5 preset or a
finished learning job), or another object's planned slider positions."""

from __future__ import annotations

import asyncio
from typing import Any

from fastapi import APIRouter, HTTPException

from grasplab.app.live.records import ConflictError
from grasplab.app.web import models
from grasplab.app.web.errors import error_responses
from grasplab.app.web.routes.common import READ, WRITE, Lab
from grasplab.controllers.cpg import CPG_PRESETS
from grasplab.sim.objects import OBJECTS


def router(lab: Lab) -> APIRouter:
    r = APIRouter(tags=["references"])
    engine = lab.engine

    def references_dict() -> dict[str, Any]:
        return {
            "source": engine.lab.references_cmd.source,
            "label": engine.snapshot().settings.references,
            "sources": list(models.REFERENCE_SOURCES),
            "cpg_presets": list(CPG_PRESETS),
            "objects": list(OBJECTS),
        }

    @r.get("/api/references", responses=READ)
    def get_references() -> dict[str, Any]:
        return references_dict()

    @r.put("/api/references", responses=WRITE | error_responses(404, 409))
    async def put_references(body: models.ReferencesIn) -> dict[str, Any]:
        """{"source": "planner"}, {"source": "cpg", "preset": NAME}, {"source": "job", "job":
        ID} (a finished learning job's CPG), or {"source": "object", "object": NAME}. The
        grasp starts again with the new references."""
        source = getattr(body, "source", "planner")
        if source == "cpg":
            preset = body.preset  # type: ignore[attr-defined]
            cpg = CPG_PRESETS[preset].params.as_dict()
            await asyncio.to_thread(engine.set_references, "cpg", cpg=cpg, label=preset)
        elif source == "job":
            cpg, label = _job_cpg(lab, int(body.job))  # type: ignore[attr-defined]
            await asyncio.to_thread(engine.set_references, "cpg", cpg=cpg, label=label)
        elif source == "object":
            name = body.object  # type: ignore[attr-defined]
            await asyncio.to_thread(engine.set_references, "object", object_name=name)
        else:
            await asyncio.to_thread(engine.set_references, "planner")
        return references_dict()

    return r


def _job_cpg(lab: Lab, job_id: int) -> tuple[dict[str, float], str]:
    if lab.learning is None:
        raise HTTPException(404, f"learning job {job_id}: not found; no learning here")
    try:
        job = lab.learning.get(job_id)
    except KeyError as e:
        raise HTTPException(404, str(e.args[0])) from None
    if job.status != "done" or job.run is None:
        raise ConflictError(f"job: learning job {job_id} is {job.status}, not done")
    return {k: float(v) for k, v in job.to_dict()["params"].items()}, f"job {job_id}"
