"""Scrubbing the live lab's history (app.live.history) in the 3D view and the charts: a view
setting of the viewer, shared by every browser like the contact drawing; the engine does not
rewind, the publisher draws a kept frame instead of the live state."""

from __future__ import annotations

import dataclasses
import threading

from grasplab.app.live.engine import Engine, Snapshot
from grasplab.app.live.history import Frame


class Scrub:
    """How far back the view looks while the run is paused (0: the live state)."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self.back_s = 0.0

    def set(self, back_s: float) -> None:
        with self._lock:
            self.back_s = max(0.0, float(back_s))

    def frame(self, engine: Engine, snap: Snapshot) -> Frame | None:
        """The frame the view shows (None: the live state; scrubbing needs a paused run)."""
        if not snap.paused or self.back_s <= 0.0:
            return None
        return engine.history().frame_at(snap.time_s - self.back_s)

    def view(self, engine: Engine, snap: Snapshot) -> tuple[Snapshot, float | None]:
        """The snapshot to draw (the frame's poses, contacts and taxels over the live one)
        and the time the charts end at (None: now)."""
        frame = self.frame(engine, snap)
        if frame is None:
            return snap, None
        drawn = dataclasses.replace(
            snap,
            body_pos=frame.body_pos,
            body_quat=frame.body_quat,
            contacts=frame.contacts,
            taxels_n=frame.taxels_n,
        )
        return drawn, frame.time_s
