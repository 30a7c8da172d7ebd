"""Slip prevention: on or off for whichever law runs, and its detector and e_s settings."""

from __future__ import annotations

import asyncio
from typing import Any

from fastapi import APIRouter, Request

from grasplab.app.web import models
from grasplab.app.web.routes.common import READ, WRITE, Lab, body_of, read_json, validate
from grasplab.app.web.serialize import spec_list
from grasplab.controllers.slip import SlipParams
from grasplab.core.params import ParamValue


def router(lab: Lab) -> APIRouter:
    r = APIRouter(tags=["slip"])
    engine = lab.engine

    @r.get("/api/slip", responses=READ)
    def get_slip() -> dict[str, Any]:
        st = engine.snapshot().settings
        return {"enabled": st.slip_enabled, "params": st.slip_params, "spec": spec_list(SlipParams)}

    @r.put("/api/slip", responses=WRITE)
    def put_slip(body: models.SlipIn) -> dict[str, Any]:
        """Slip prevention on or off (off sets e_s to zero, as the paper's interface did)."""
        engine.set_slip(body.enabled)
        return get_slip()

    @r.patch(
        "/api/slip/params", responses=WRITE, openapi_extra=body_of({"slip": models.SLIP_PATCH})
    )
    async def patch_slip_params(request: Request) -> dict[str, ParamValue]:
        values = validate(models.SLIP_PATCH, await read_json(request))
        values = {k: v for k, v in values.items() if v is not None}
        return await asyncio.to_thread(engine.set_slip_params, values)

    return r
