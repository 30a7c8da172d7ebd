"""Run: pause, single steps, reset, speed (from app.live.settings.RunControls), and the
history: scrub back while paused, then continue from there (a fork, app.live.history)."""

from __future__ import annotations

from grasplab.app.live.engine import Snapshot
from grasplab.app.live.history import HISTORY_S
from grasplab.app.live.settings import RunControls
from grasplab.app.viewer.context import PanelContext
from grasplab.app.viewer.inputs import Handle, spec_input
from grasplab.app.viewer.scrub import Scrub


class RunSection:
    def __init__(self, ctx: PanelContext, snap: Snapshot, scrub: Scrub) -> None:
        gui, e = ctx.gui, ctx.engine
        self.ctx, self.scrub = ctx, scrub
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
        # A view setting (like the contact drawing), so not locked by the access token.
        self.back: Handle = gui.add_slider(
            "History (s back)",
            min=0.0,
            max=HISTORY_S,
            step=0.02,
            initial_value=0.0,
            hint="paused: show the hand and the charts this long before now",
        )
        self.back.on_update(lambda _: scrub.set(float(self.back.value)))
        self.where = gui.add_markdown("")
        ctx.button("Continue from here", self._fork)

    def _fork(self) -> None:
        """The shown frame becomes the present: a fork, logged, a new episode."""
        snap = self.ctx.engine.snapshot()
        frame = self.scrub.frame(self.ctx.engine, snap)
        if frame is None:
            self.ctx.notify("Nothing to continue from", "pause, then scrub back in History")
            return
        self.ctx.engine.fork(tick=frame.tick)
        self.scrub.set(0.0)
        self.back.value = 0.0

    def sync(self, snap: Snapshot) -> None:
        self.paused.value = snap.paused
        self.speed.value = snap.speed
        self.back.disabled = not snap.paused
        if not snap.paused and self.back.value != 0.0:
            self.back.value = 0.0  # running: the view is live again
            self.scrub.set(0.0)
        frame = self.scrub.frame(self.ctx.engine, snap)
        span = self.ctx.engine.history().span()
        kept = f"{span[1] - span[0]:.1f} s kept" if span else "nothing kept yet"
        if frame is None:
            self.where.content = f"history: live, {kept}"
        else:
            back = snap.time_s - frame.time_s
            self.where.content = (
                f"history: **t = {frame.time_s:.2f} s** ({back:.2f} s back), {kept}"
            )
