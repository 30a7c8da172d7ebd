"""The run: pause, speed, single steps, resets."""

from __future__ import annotations

import asyncio
from typing import Any

from fastapi import APIRouter, Request

from grasplab.app.web import models
from grasplab.app.web.errors import error_responses
from grasplab.app.web.routes.common import READ, WRITE, Lab, body_of, read_json, validate


def router(lab: Lab) -> APIRouter:
    r = APIRouter(tags=["run"])
    engine = lab.engine

    def run_dict() -> dict[str, Any]:
        s = engine.snapshot()
        return {"paused": s.paused, "speed": s.speed, "time_s": s.time_s, "episode": s.episode}

    @r.get("/api/run", responses=READ)
    def get_run() -> dict[str, Any]:
        return run_dict()

    @r.patch("/api/run", responses=WRITE, openapi_extra=body_of({"run": models.RUN_PATCH}))
    async def patch_run(request: Request) -> dict[str, Any]:
        """Pause, resume, or set the speed factor (0.1x to 1x real time)."""
        body = validate(models.RUN_PATCH, await read_json(request))
        await asyncio.to_thread(engine.set_run, paused=body.get("paused"), speed=body.get("speed"))
        return run_dict()

    @r.post(
        "/api/run/steps",
        status_code=201,
        responses=WRITE | error_responses(409),
        openapi_extra=body_of({"steps": models.STEPS_IN}),
    )
    async def post_steps(request: Request) -> dict[str, Any]:
        """Advance a number of ticks while paused (409 while running)."""
        body = validate(models.STEPS_IN, await read_json(request))
        await asyncio.to_thread(engine.step, int(body.get("count", 1)))
        return run_dict()

    @r.post("/api/run/resets", status_code=201, responses=error_responses(401, 503))
    def post_reset() -> dict[str, Any]:
        """Back to the open hand, settings kept: a new episode."""
        engine.reset()
        return run_dict()

    return r
