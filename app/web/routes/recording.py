"""Recording: the full-rate time series of this episode, up to ten minutes, as CSV."""

from __future__ import annotations

import asyncio
from typing import Any

from fastapi import APIRouter, Response

from grasplab.app.export import recordings
from grasplab.app.live.records import EngineError
from grasplab.app.live.telemetry import to_csv
from grasplab.app.rig import SERIES_COLUMNS
from grasplab.app.web import models
from grasplab.app.web.errors import error_responses
from grasplab.app.web.routes.common import READ, WRITE, Lab

MCAP: dict[int | str, dict[str, Any]] = {
    200: {
        "description": "the recording as an MCAP file",
        "content": {"application/octet-stream": {"schema": {"type": "string", "format": "binary"}}},
    },
    **error_responses(409, 503),
}
CSV: dict[int | str, dict[str, Any]] = {
    200: {
        "description": "the recorded rows",
        "content": {"text/csv": {"schema": {"type": "string"}}},
    }
}


def router(lab: Lab) -> APIRouter:
    r = APIRouter(tags=["recording"])
    engine = lab.engine

    @r.get("/api/recording", responses=READ)
    def get_recording() -> dict[str, Any]:
        s = engine.snapshot()
        return {"active": s.recording, "rows": s.recorded_rows, "csv": "/api/recording.csv"}

    @r.put("/api/recording", responses=WRITE)
    def put_recording(body: models.RecordingIn) -> dict[str, Any]:
        """Start (a fresh recording) or stop recording the full-rate time series."""
        engine.set_recording(body.active)
        return get_recording()

    @r.get("/api/recording.csv", response_class=Response, responses=CSV)
    def get_recording_csv() -> Response:
        return Response(
            to_csv(SERIES_COLUMNS, engine.recorded()),
            media_type="text/csv",
            headers={"Content-Disposition": 'attachment; filename="grasplab-recording.csv"'},
        )

    @r.get("/api/recording.mcap", response_class=Response, responses=MCAP)
    async def get_recording_mcap() -> Response:
        """The recording as MCAP for Foxglove and PlotJuggler (app.export.mcap): the rows as
        recorded, every body's pose, the contacts and taxels every 20 ms, the events, and the
        session, so `grasplab replay FILE.mcap` re-runs it; written in a worker (409: nothing
        recorded; 503: no workers)."""
        if lab.export is None:
            raise EngineError("recording: no workers to export it (serve starts them)")
        future = await asyncio.to_thread(recordings.live_recording, engine, lab.export)
        data = await asyncio.wrap_future(future)
        return Response(
            data,
            media_type="application/octet-stream",
            headers={"Content-Disposition": 'attachment; filename="grasplab-recording.mcap"'},
        )

    return r
