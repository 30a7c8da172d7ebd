"""Run: pause, single steps, reset, speed (from app.live.settings.RunControls)."""

from __future__ import annotations

from grasplab.app.live.engine import Snapshot
from grasplab.app.live.settings import RunControls
from grasplab.app.viewer.context import PanelContext
from grasplab.app.viewer.inputs import spec_input


class RunSection:
    def __init__(self, ctx: PanelContext, snap: Snapshot) -> None:
        gui, e = ctx.gui, ctx.engine
        self.paused = ctx.control(
            spec_input(gui, RunControls, "paused", snap.paused),
            lambda v: e.set_run(paused=bool(v)),
        )
        ctx.button("Step 1 tick", lambda: e.step(1))
        ctx.button("Step 10 ms", lambda: e.step(20))
        ctx.button("Reset", e.reset, color="red")
        self.speed = ctx.control(
            spec_input(gui, RunControls, "speed", snap.speed),
            lambda v: e.set_run(speed=float(v)),
        )

    def sync(self, snap: Snapshot) -> None:
        self.paused.value = snap.paused
        self.speed.value = snap.speed
