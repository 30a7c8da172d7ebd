"""The grip: desired fingertip forces (the grip strength)."""

from __future__ import annotations

import asyncio
from typing import Any

from fastapi import APIRouter, Request

from grasplab.app.rig import grip_refs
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
        await asyncio.to_thread(_set_grip, body)
        return grip_dict()

    def _set_grip(body: dict[str, Any]) -> None:
        st = engine.snapshot().settings
        if body.get("default"):
            engine.set_force_refs(None)
        elif body.get("grip_n") is not None:
            engine.set_force_refs(grip_refs(body["grip_n"], st.grasp))
        else:
            given = (body.get("thumb_n"), body.get("index_n"), body.get("middle_n"))
            if any(v is not None for v in given):
                thumb, index, middle = (
                    c if v is None else v for v, c in zip(given, st.force_ref_n, strict=True)
                )
                engine.set_force_refs((thumb, index, middle))

    return r
