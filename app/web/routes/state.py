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
        """The live world: simulated time, health, grasp, fingertips, drives, settings.

        `contacts` lists every contact between the hand and the object: `hand_body` and
        `object_body` (names), `fingertip` (thumb, index, middle, or null for another part
        of the hand), `pos_m` (the point, world, m), `normal` (unit, world, from the hand
        into the object), `normal_n` (f_n, N), `tangential_n` (f_t, the hand's tangential
        force on the object, world, N) and `tangential_mag_n` (|f_t|), `mu` (the contact's
        friction coefficient), `cone_use` (|f_t| / (mu f_n): 0 sticking, 1 on the friction
        cone), `sliding_mps` (the object's speed across the hand at the point, m/s) and
        `sliding` (faster than the ground truth's slip speed, 2 mm/s). Each fingertip's
        `cone_use` is the most of its contacts'; its `taxels_n` are the 12 taxels of its
        pad's tactile grid (ground truth: the normal force of the contacts inside each
        taxel's patch, N), row-major over 4 rows (row 0 nearest the pad's base, row 3 round
        its tip) of 3 (across the pad).
        """
        return json_response(state_dict(lab.engine.snapshot()))

    return r
