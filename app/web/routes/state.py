"""GET /api/info and /api/state: what the server accepts, and the live world."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Response

from grasplab import __version__
from grasplab.app.web.routes.common import READ, Lab, json_response
from grasplab.app.web.serialize import state_dict
from grasplab.controllers import CONTROLLERS
from grasplab.controllers.presets import PRESETS
from grasplab.sim.objects import GRASPS, OBJECTS
from grasplab.sim.perturb import DIRECTIONS


def router(lab: Lab, *, token: str | None, viser_port: int | None) -> APIRouter:
    r = APIRouter(tags=["state"])

    @r.get("/api/info")
    def info() -> dict[str, Any]:
        """Where the viewer is, and what this server accepts."""
        return {
            "version": __version__,
            "viser_port": viser_port,
            "docs": "/docs",
            "token_required": bool(token),
            "objects": list(OBJECTS),
            "grasps": list(GRASPS),
            "controllers": list(CONTROLLERS),
            "presets": list(PRESETS),
            "directions": list(DIRECTIONS),
        }

    @r.get("/api/state", responses=READ)
    async def get_state() -> Response:
        """The live world: simulated time, health, grasp, fingertips, drives, settings."""
        return json_response(state_dict(lab.engine.snapshot()))

    return r
