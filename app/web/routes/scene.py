"""The scene: which object, in which grasp."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from grasplab.app.web import models
from grasplab.app.web.routes.common import READ, WRITE, Lab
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
        }

    @r.put("/api/scene", responses=WRITE)
    def put_scene(body: models.SceneIn) -> dict[str, Any]:
        """Change object and grasp: a new episode starts with the hand open."""
        engine.set_scene(body.object, body.grasp)
        return get_scene()

    return r
