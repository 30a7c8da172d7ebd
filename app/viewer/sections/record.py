"""Record: the full-rate time series, and its download as CSV."""

from __future__ import annotations

from grasplab.app.live.engine import Snapshot
from grasplab.app.live.telemetry import to_csv
from grasplab.app.rig import SERIES_COLUMNS
from grasplab.app.viewer.context import PanelContext


class RecordSection:
    def __init__(self, ctx: PanelContext) -> None:
        self.ctx = ctx
        self.recording = ctx.control(
            ctx.gui.add_checkbox(
                "Recording", False, hint="the full-rate time series, up to 10 min"
            ),
            lambda v: ctx.engine.set_recording(bool(v)),
        )
        ctx.button("Download CSV", self._download)

    def _download(self) -> None:
        engine = self.ctx.engine
        rows = engine.recorded()
        name = "grasplab-recording.csv"
        if len(rows) == 0:  # nothing recorded: the telemetry ring (this episode, 60 s)
            rows, name = engine.telemetry.rows(), "grasplab-last-60s.csv"
        self.ctx.client.send_file_download(name, to_csv(SERIES_COLUMNS, rows).encode())

    def sync(self, snap: Snapshot) -> None:
        self.recording.value = snap.recording
