"""The run: pause, speed, single steps, resets."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from grasplab.app.web import models
from grasplab.app.web.errors import error_responses
from grasplab.app.web.routes.common import READ, WRITE, Lab


def router(lab: Lab) -> APIRouter:
    r = APIRouter(tags=["run"])
    engine = lab.engine

    def run_dict() -> dict[str, Any]:
        s = engine.snapshot()
        return {"paused": s.paused, "speed": s.speed, "time_s": s.time_s, "episode": s.episode}

    @r.get("/api/run", responses=READ)
    def get_run() -> dict[str, Any]:
        return run_dict()

    @r.patch("/api/run", responses=WRITE)
    def patch_run(body: models.RunPatch) -> dict[str, Any]:
        """Pause, resume, or set the speed factor (0.1x to 1x real time)."""
        engine.set_run(paused=body.paused, speed=body.speed)
        return run_dict()

    @r.post("/api/run/steps", status_code=201, responses=WRITE | error_responses(409))
    def post_steps(body: models.StepsIn) -> dict[str, Any]:
        """Advance a number of ticks while paused (409 while running)."""
        engine.step(body.count)
        return run_dict()

    @r.post("/api/run/resets", status_code=201, responses=error_responses(401, 503))
    def post_reset() -> dict[str, Any]:
        """Back to the open hand, settings kept: a new episode."""
        engine.reset()
        return run_dict()

    return r
