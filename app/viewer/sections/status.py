"""Status: time, health, the grasp, slip, quality, the last event; the access token."""

from __future__ import annotations

import hmac

import viser

from grasplab.app.live.engine import Snapshot
from grasplab.app.live.records import HEALTH_WINDOW_S
from grasplab.app.viewer.context import PanelContext


class StatusSection:
    def __init__(self, ctx: PanelContext, snap: Snapshot) -> None:
        self.ctx = ctx
        self.text = ctx.gui.add_markdown(self._text(snap))
        if ctx.token is not None:
            box = ctx.gui.add_text("Access token", initial_value="", hint="needed to change")

            @box.on_update
            def _(_: viser.GuiEvent) -> None:
                ok = hmac.compare_digest(box.value.encode(), (ctx.token or "").encode())
                ctx.authorized = ok
                ctx.set_enabled(ok)

    def sync(self, snap: Snapshot) -> None:
        self.text.content = self._text(snap)

    def _text(self, s: Snapshot) -> str:
        state = s.outcome if s.released else "closing (held by the scene)"
        if s.failure_reason:
            state += f" ({s.failure_reason})"
        lines = [
            _health_text(s),
            f"**grasp** {state}",
            f"**slip events** {s.slip_events} · **object slip** {s.object_slip_m * 1e3:.1f} mm"
            f" · **e_s** {s.slip_integral_m * 1e3:.2f} mm",
            _quality_text(s.quality),
        ]
        slip = next((e for e in reversed(s.events) if e.kind == "slip"), None)
        if slip is not None:  # the newest perturbation's slip figures (app.rig.events)
            lines.append(f"**last slip** (t={slip.time_s:.2f} s): {slip.message}")
        if s.events and s.events[-1] is not slip:
            ev = s.events[-1]
            lines.append(f"**last event** ({ev.kind}, t={ev.time_s:.2f} s): {ev.message}")
        if self.ctx.token is not None and not self.ctx.authorized:
            lines.append("*read-only: enter the access token to change the lab*")
        return "  \n".join(lines)


def _health_text(s: Snapshot) -> str:
    """The clock and its health over the last minute, or that it has not started yet."""
    if s.preparing:
        return (
            "**preparing**: loading the tick's kernels (a first run compiles them);"
            " the clock starts once they are ready"
        )
    window = f"{HEALTH_WINDOW_S:.0f} s"
    return (
        f"**t** {s.time_s:8.3f} s · **RTF** {s.rtf:.2f} · last {window}: lag p99"
        f" {s.tick_lag_p99_ms:.1f} ms, max {s.tick_lag_max_ms:.1f} ms · dropped {s.dropped_ticks}"
        f" ({s.dropped_ticks_total} since start)"
    )


def _quality_text(q: dict[str, object]) -> str:
    eps = q.get("epsilon")
    if eps is None:
        return "**grasp quality** (not yet computed)"
    closure = "force closure" if q.get("force_closure") else "no force closure"
    n = q.get("n_contacts")
    return f"**grasp quality** {closure} · **epsilon** {float(eps):.3f} ({n} contacts)"  # type: ignore[arg-type]
