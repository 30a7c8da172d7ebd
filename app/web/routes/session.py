"""The session: seed, start settings and every applied command, for `grasplab replay`."""

from __future__ import annotations

import asyncio

from fastapi import APIRouter, Response

from grasplab.app.web.routes.common import READ, Lab


def router(lab: Lab) -> APIRouter:
    r = APIRouter(tags=["session"])

    @r.get("/api/session", responses=READ)
    async def get_session() -> Response:
        """The session so far (seed, start settings, every applied command with its tick):
        `grasplab replay FILE` re-runs it headless to the same trajectory, bit for bit."""
        session = await asyncio.to_thread(lab.engine.session)
        return Response(
            session.to_json(),
            media_type="application/json",
            headers={"Content-Disposition": 'attachment; filename="grasplab-session.json"'},
        )

    return r
