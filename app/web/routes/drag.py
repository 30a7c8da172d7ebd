"""Dragging the object (sim.drag): a bounded spring from a point the user holds, as a logged
engine command, so a session with drags replays bit for bit."""

from __future__ import annotations

import asyncio
from typing import Any

from fastapi import APIRouter, Request

from grasplab.app.web import models
from grasplab.app.web.routes.common import WRITE, Lab, body_of, read_json, validate
from grasplab.app.web.serialize import spec_list
from grasplab.sim.drag import DragRequest


def router(lab: Lab) -> APIRouter:
    r = APIRouter(tags=["drag"])
    engine = lab.engine

    @r.get("/api/drag")
    def get_drag() -> dict[str, Any]:
        """The drag's settings as declared (sim.drag.DragRequest)."""
        return {"spec": spec_list(DragRequest)}

    @r.put("/api/drag", responses=WRITE, openapi_extra=body_of({"drag": models.DRAG_IN}))
    async def put_drag(request: Request) -> dict[str, Any]:
        """Pull the object's grab point toward target_m with a spring of the given stiffness,
        its force at most max_force_n, from the next tick until DELETE /api/drag (each move
        of the held point is another PUT)."""
        values = validate(models.DRAG_IN, await read_json(request))
        full = {**{i["name"]: i["default"] for i in spec_list(DragRequest)}, **values}
        await asyncio.to_thread(
            engine.drag,
            tuple(full["target_m"]),
            full["stiffness_n_per_m"],
            full["max_force_n"],
            tuple(full["grab_m"]),
        )
        return {"dragging": True, **full}

    @r.delete("/api/drag", responses=WRITE)
    async def delete_drag() -> dict[str, Any]:
        """Let go of the object."""
        await asyncio.to_thread(engine.release_drag)
        return {"dragging": False}

    return r
