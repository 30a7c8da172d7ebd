"""Where the fingers' references x_ds come from: the planner, a CPG (a Table 5 preset or a
finished learning job), or another object's planned slider positions."""

from __future__ import annotations

import asyncio
from typing import Any

from fastapi import APIRouter, HTTPException, Request

from grasplab.app.live.records import ConflictError
from grasplab.app.live.settings import REFERENCE_SOURCES
from grasplab.app.web import models
from grasplab.app.web.errors import error_responses
from grasplab.app.web.routes.common import READ, WRITE, Lab, body_of, read_json, validate
from grasplab.controllers.cpg import CPG_PRESETS
from grasplab.controllers.spec import ParamError, params_dict
from grasplab.sim.objects import OBJECTS


def router(lab: Lab) -> APIRouter:
    r = APIRouter(tags=["references"])
    engine = lab.engine

    def references_dict() -> dict[str, Any]:
        return {
            "source": engine.lab.references_cmd.source,
            "label": engine.snapshot().settings.references,
            "sources": list(REFERENCE_SOURCES),
            "cpg_presets": list(CPG_PRESETS),
            "objects": list(OBJECTS),
        }

    @r.get("/api/references", responses=READ)
    def get_references() -> dict[str, Any]:
        return references_dict()

    @r.put(
        "/api/references",
        responses=WRITE | error_responses(404, 409),
        openapi_extra=body_of({"references": models.REFERENCES_IN}),
    )
    async def put_references(request: Request) -> dict[str, Any]:
        """{"source": "planner"}, {"source": "cpg", "preset": NAME} or {"source": "cpg",
        "job": ID} (a finished learning job), or {"source": "object", "object": NAME}. The
        grasp starts again with the new references."""
        body = validate(models.REFERENCES_IN, await read_json(request))
        source = body.get("source")
        if source is None:
            raise ParamError("source: required; allowed: " + ", ".join(REFERENCE_SOURCES))
        if source == "cpg":
            cpg, label = _cpg_of(lab, body)
            await asyncio.to_thread(engine.set_references, "cpg", cpg=cpg, label=label)
        elif source == "object":
            if not body.get("object"):
                raise ParamError(
                    "object: required with source object; allowed: " + ", ".join(OBJECTS)
                )
            await asyncio.to_thread(engine.set_references, "object", object_name=body["object"])
        else:
            await asyncio.to_thread(engine.set_references, "planner")
        return references_dict()

    return r


def _cpg_of(lab: Lab, body: dict[str, Any]) -> tuple[dict[str, float], str]:
    preset, job_id = body.get("preset"), body.get("job")
    if (preset is None) == (job_id is None):
        raise ParamError("preset: give a preset or a learning job id with source cpg")
    if preset is not None:
        params = params_dict(CPG_PRESETS[preset].params)
        return {k: float(v) for k, v in params.items()}, str(preset)  # type: ignore[arg-type]
    assert job_id is not None
    if lab.learning is None:
        raise HTTPException(404, f"learning job {job_id}: not found; no learning here")
    try:
        job = lab.learning.get(int(job_id))
    except KeyError as e:
        raise HTTPException(404, str(e.args[0])) from None
    if job.status != "done" or job.run is None:
        raise ConflictError(f"job: learning job {job_id} is {job.status}, not done")
    d = job.to_dict()["params"]
    return {k: float(v) for k, v in d.items()}, f"job {job_id}"
