"""Recording: the full-rate time series of this episode, up to ten minutes, as CSV."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter, Response

from grasplab.app.live.telemetry import to_csv
from grasplab.app.rig import SERIES_COLUMNS
from grasplab.app.web import models
from grasplab.app.web.routes.common import READ, WRITE, Lab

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

    return r
