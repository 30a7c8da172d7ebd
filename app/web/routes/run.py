"""The run: pause, speed, single steps, resets."""

from __future__ import annotations

import asyncio
from typing import Any

from fastapi import APIRouter, Query, Request

from grasplab.app.live.history import FRAME_TICKS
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

    @r.get("/api/run/history", responses=READ | error_responses(422))
    def get_history(
        time_s: float | None = Query(
            None, ge=0.0, description="a frame to return: the newest at or before it"
        ),
    ) -> dict[str, Any]:
        """The history kept to scrub and fork from (app.live.history): every frame's tick and
        simulated time (the last 60 s of this episode, of the branch a fork continues);
        with time_s, that frame's body poses too."""
        history = engine.history()
        ticks, times = history.timeline()
        out: dict[str, Any] = {
            "frames": len(ticks),
            "frame_period_s": FRAME_TICKS * engine.rig.world.dt,
            "ticks": ticks.tolist(),
            "time_s": times.tolist(),
        }
        frame = history.frame_at(time_s) if time_s is not None else None
        if frame is not None:
            model = engine.snapshot().model
            out["frame"] = {
                "tick": frame.tick,
                "time_s": frame.time_s,
                "bodies": [
                    {"name": model.body(b).name, "pos_m": p.tolist(), "wxyz": q.tolist()}
                    for b, (p, q) in enumerate(zip(frame.body_pos, frame.body_quat, strict=True))
                ],
            }
        return out

    @r.post(
        "/api/run/forks",
        status_code=201,
        responses=WRITE | error_responses(409),
        openapi_extra=body_of({"fork": models.ForkIn}),
    )
    async def post_fork(request: Request) -> dict[str, Any]:
        """Continue from a frame of the history (its tick, or the newest at or before
        time_s) with its exact state restored: a new episode, logged, so it replays (409:
        no such frame kept)."""
        body = validate(models.ForkIn, await read_json(request))
        frame = await asyncio.to_thread(engine.fork, body.get("tick"), body.get("time_s"))
        return {"forked_from": {"tick": frame.tick, "time_s": frame.time_s}, **run_dict()}

    return r
