"""The grip: desired fingertip forces (the grip strength)."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from grasplab.app.rig import grip_refs
from grasplab.app.web import models
from grasplab.app.web.routes.common import READ, WRITE, Lab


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

    @r.put("/api/grip", responses=WRITE)
    def put_grip(body: models.GripIn) -> dict[str, Any]:
        """A grip strength (the thumb's force; the opposing fingers share it), some fingers'
        own forces (the others kept), or default: true. An empty body changes nothing."""
        st = engine.snapshot().settings
        if body.default:
            engine.set_force_refs(None)
        elif body.grip_n is not None:
            engine.set_force_refs(grip_refs(body.grip_n, st.grasp))
        else:
            given = (body.thumb_n, body.index_n, body.middle_n)
            if any(v is not None for v in given):
                thumb, index, middle = (
                    c if v is None else v for v, c in zip(given, st.force_ref_n, strict=True)
                )
                engine.set_force_refs((thumb, index, middle))
        return grip_dict()

    return r
