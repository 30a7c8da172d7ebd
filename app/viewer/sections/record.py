"""Record: the full-rate time series, and its download as CSV or MCAP (app.export.mcap)."""

from __future__ import annotations

from concurrent.futures import Executor

from grasplab.app.export import recordings
from grasplab.app.live.engine import Snapshot
from grasplab.app.live.telemetry import to_csv
from grasplab.app.rig import SERIES_COLUMNS
from grasplab.app.viewer.context import PanelContext


class RecordSection:
    def __init__(self, ctx: PanelContext, export: Executor | None = None) -> None:
        self.ctx, self.export = ctx, export
        self.recording = ctx.control(
            ctx.gui.add_checkbox(
                "Recording", False, hint="the full-rate time series, up to 10 min"
            ),
            lambda v: ctx.engine.set_recording(bool(v)),
        )
        ctx.button("Download CSV", self._download)
        if export is not None:
            ctx.button("Download MCAP (Foxglove)", self._download_mcap)

    def _download(self) -> None:
        engine = self.ctx.engine
        rows = engine.recorded()
        name = "grasplab-recording.csv"
        if len(rows) == 0:  # nothing recorded: the telemetry ring (this episode, 60 s)
            rows, name = engine.telemetry.rows(), "grasplab-last-60s.csv"
        self.ctx.client.send_file_download(name, to_csv(SERIES_COLUMNS, rows).encode())

    def _download_mcap(self) -> None:
        """The recording as MCAP: a worker re-simulates the session for the poses; the file
        comes once it is made (the callback's thread waits, the engine does not)."""
        assert self.export is not None
        future = recordings.live_recording(self.ctx.engine, self.export)  # ConflictError: notified
        self.ctx.client.send_file_download("grasplab-recording.mcap", future.result(timeout=600))

    def sync(self, snap: Snapshot) -> None:
        self.recording.value = snap.recording
