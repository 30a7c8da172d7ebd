"""The scene: which object, in which grasp."""

from __future__ import annotations

import asyncio
from typing import Any

from fastapi import APIRouter, Request

from grasplab.app.web import models
from grasplab.app.web.routes.common import READ, WRITE, Lab, body_of, read_json, validate
from grasplab.sim.objects import GRASPS, OBJECTS


def router(lab: Lab) -> APIRouter:
    r = APIRouter(tags=["scene"])
    engine = lab.engine

    @r.get("/api/scene", responses=READ)
    def get_scene() -> dict[str, Any]:
        st = engine.snapshot().settings
        return {
            "object": st.object,
            "grasp": st.grasp,
            "objects": list(OBJECTS),
            "grasps": list(GRASPS),
            "reachable": {g: list(objs) for g, objs in models.REACHABLE.items()},
        }

    @r.put("/api/scene", responses=WRITE, openapi_extra=body_of({"scene": models.SCENE_IN}))
    async def put_scene(request: Request) -> dict[str, Any]:
        """Change object and grasp: a new episode starts with the hand open."""
        body = validate(models.SCENE_IN, await read_json(request))
        await asyncio.to_thread(engine.set_scene, body["object"], body["grasp"])
        return get_scene()

    return r
