"""Telemetry: the ring of the last minute at 2 kHz (JSON or CSV), and a WebSocket stream."""

from __future__ import annotations

import asyncio
import math
import time
from typing import Any, Literal

from fastapi import APIRouter, Query, Response, WebSocket, WebSocketDisconnect

from grasplab.app.live.telemetry import CONTACT_COLUMNS, to_csv
from grasplab.app.rig import SERIES_COLUMNS
from grasplab.app.web.errors import error_responses
from grasplab.app.web.routes.common import Lab, json_response
from grasplab.core.params import ParamError

TELEMETRY_MAX_ROWS = 120_000
WS_PERIOD_S = 0.05
WS_SEND_TIMEOUT_S = 5.0  # a client that takes longer to take a batch is dropped
CSV_AND_JSON: dict[int | str, dict[str, Any]] = {
    200: {
        "description": "rows of the columns named in `columns` (JSON) or the CSV header",
        "content": {"application/json": {}, "text/csv": {"schema": {"type": "string"}}},
    }
}


def router(lab: Lab) -> APIRouter:
    r = APIRouter(tags=["telemetry"])
    engine = lab.engine

    @r.get("/api/telemetry", responses=CSV_AND_JSON | error_responses(422, 503))
    async def get_telemetry(
        since: float = Query(-1.0, description="simulated time, s; rows after it"),
        every: int = Query(1, ge=1, le=10000, description="every n-th row (2 kHz rows)"),
        max_rows: int = Query(20000, ge=1, le=TELEMETRY_MAX_ROWS),
        format: Literal["json", "csv"] = Query("json"),
    ) -> Response:
        """The telemetry ring (the last 60 s of this episode) since a time, as JSON or CSV."""
        if not math.isfinite(since):
            raise ParamError(f"since: {since!r} is not a finite number; allowed any finite time, s")
        rows = engine.telemetry.since(since, every, max_rows)
        if format == "csv":
            return Response(to_csv(SERIES_COLUMNS, rows), media_type="text/csv")
        return json_response(
            {
                "episode": engine.snapshot().episode,
                "columns": list(SERIES_COLUMNS),
                "rows": rows.tolist(),
            }
        )

    @r.get("/api/telemetry/contacts", responses=CSV_AND_JSON | error_responses(422, 503))
    async def get_contact_telemetry(
        since: float = Query(-1.0, description="simulated time, s; rows after it"),
        format: Literal["json", "csv"] = Query("json"),
    ) -> Response:
        """The contact ring (the last 60 s of this episode at the snapshot rate): per sensed
        fingertip, the most friction-cone use |f_t| / (mu f_n) of its contacts beside the
        slip detector's output, then each pad's 12 taxels, N (sim.tactile;
        app.live.telemetry.CONTACT_COLUMNS)."""
        if not math.isfinite(since):
            raise ParamError(f"since: {since!r} is not a finite number; allowed any finite time, s")
        rows = engine.contact_telemetry.since(since)
        if format == "csv":
            return Response(to_csv(CONTACT_COLUMNS, rows), media_type="text/csv")
        return json_response(
            {
                "episode": engine.snapshot().episode,
                "columns": list(CONTACT_COLUMNS),
                "rows": rows.tolist(),
            }
        )

    @r.websocket("/api/telemetry/stream")
    async def telemetry_stream(ws: WebSocket, every: int = 20) -> None:
        """Telemetry for headless clients: a header with the columns, then batches of rows
        (every n-th 2 kHz row) about 20 times a second. A client that does not take a batch
        within WS_SEND_TIMEOUT_S is dropped, so a stalled reader holds no growing buffer."""
        await ws.accept()
        every = min(max(int(every), 1), 10000)
        await ws.send_json({"columns": list(SERIES_COLUMNS), "every": every})
        last_t, episode = -1.0, engine.snapshot().episode
        quiet_since = time.monotonic()
        try:
            while True:
                snap = engine.snapshot()
                if snap.episode != episode:
                    last_t, episode = -1.0, snap.episode
                rows = engine.telemetry.since(last_t, every, 2000)
                if len(rows) or time.monotonic() - quiet_since > 1.0:
                    # While paused an empty batch once a second: a send is how a closed
                    # connection shows up, and the client learns the stream is alive.
                    if len(rows):
                        last_t = float(rows[-1, 0]) + 0.25 * every * 5e-4
                    batch = {"episode": episode, "rows": rows.tolist()}
                    await asyncio.wait_for(ws.send_json(batch), WS_SEND_TIMEOUT_S)
                    quiet_since = time.monotonic()
                await asyncio.sleep(WS_PERIOD_S)
        except (WebSocketDisconnect, RuntimeError, TimeoutError):
            return

    return r
