"""The grip: desired fingertip forces (the grip strength)."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Request

from grasplab.app.live import commands as c
from grasplab.app.web import models
from grasplab.app.web.routes.common import READ, WRITE, Lab, body_of, read_json, validate


def router(lab: Lab) -> APIRouter:
    r = APIRouter(tags=["grip"])
    engine = lab.engine

    def grip_dict() -> dict[str, Any]:
        st = engine.snapshot().settings
        thumb, index, middle = st.force_ref_n
        return {
            "thumb_n": thumb,
            "index_n": index,
            "middle_n": middle,
            "custom": st.custom_force_ref,
        }

    @r.get("/api/grip", responses=READ)
    def get_grip() -> dict[str, Any]:
        """Desired fingertip forces (the grip strength), N."""
        return grip_dict()

    @r.put("/api/grip", responses=WRITE, openapi_extra=body_of({"grip": models.GRIP_IN}))
    async def put_grip(request: Request) -> dict[str, Any]:
        """A grip strength (the thumb's force; the opposing fingers share it), some fingers'
        own forces (the others kept), or default: true. An empty body changes nothing."""
        body = validate(models.GRIP_IN, await read_json(request))
        given = {k: v for k, v in body.items() if v is not None}  # null: not given
        await engine.submit_async(c.SetGrip(**given))  # merged on the engine thread
        return grip_dict()

    return r
