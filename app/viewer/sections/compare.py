"""Compare: show a finished A/B comparison (started from the header's A/B drop-down or POST
/api/comparisons) as two ghosts in the 3D view, with playback, its charts in the chart panel's
A/B tab and its slip metrics side by side. A view setting: it sends no engine command."""

from __future__ import annotations

from typing import Any

import numpy as np
import viser

from grasplab.app.viewer.abcharts import AB_CHARTS, chart_data, metrics_table, series
from grasplab.app.viewer.charts import CHART_ASPECT, ChartPanel
from grasplab.app.viewer.ghost import GhostView

NONE = "(none finished)"
LEGEND = (
    "A in **blue**, B in **orange**, both from the same seeded start; the live hand is "
    "hidden while they are shown."
)


def _option(job_id: int, labels: tuple[str, str]) -> str:
    return f"#{job_id}: {labels[0]} vs {labels[1]}"


class CompareSection:
    def __init__(self, gui: viser.GuiApi, charts: ChartPanel, ghost: GhostView) -> None:
        self.gui = gui
        self.ghost = ghost
        self._ids: dict[str, int] = {}
        self.pick: Any = gui.add_dropdown(
            "comparison", (NONE,), initial_value=NONE, hint="a finished A/B comparison"
        )
        self.show = gui.add_button("Show in 3D", hint="replay A and B as ghosts")
        self.hide = gui.add_button("Hide", visible=False)
        self.time: Any = gui.add_slider("time (s)", min=0.0, max=1.0, step=0.02, initial_value=0.0)
        self.play = gui.add_button("Play / pause")
        self.speed = gui.add_slider(
            "speed (x real time)", min=0.05, max=1.0, step=0.05, initial_value=ghost.speed
        )
        self.legend = gui.add_markdown("Run one from the header's A/B drop-down. " + LEGEND)
        self.show.on_click(lambda _: self._show())
        self.hide.on_click(lambda _: ghost.hide())
        self.play.on_click(lambda _: self._play())
        self.time.on_update(self._seek)
        self.speed.on_update(lambda _: ghost.set_speed(float(self.speed.value)))
        self.tab = charts.panel.add_tab("A/B compare")
        with self.tab:
            self.note = gui.add_markdown("No comparison shown: **Compare** in the control panel.")
            self.table = gui.add_markdown("", visible=False)
        self.charts: list[viser.GuiUplotHandle] = []
        self._version = -1
        self._following = False
        self.sync()

    def _show(self) -> None:
        job_id = self._ids.get(str(self.pick.value))
        if job_id is None:
            return
        try:
            self.ghost.show(job_id)
        except KeyError as e:  # gone since offered (a lab that restarted its jobs)
            self.legend.content = f"Not shown: {e.args[0]}"

    def _play(self) -> None:
        self.ghost.play(not self.ghost.playing)
        self._following = True

    def _seek(self, event: viser.GuiEvent) -> None:
        if event.client is not None:  # not the playback's own updates (sync)
            self.ghost.seek(float(self.time.value))

    def sync(self) -> None:
        """Offer the finished comparisons; follow the playback; redraw on a new one shown."""
        ghost = self.ghost
        ids = {_option(j.id, j.comparison.labels): j.id for j in ghost.finished() if j.comparison}
        if ids != self._ids:
            self._ids = ids
            options = tuple(reversed(ids)) or (NONE,)  # the newest first
            self.pick.options = options
            if self.pick.value not in options:
                self.pick.value = options[0]
        if ghost.version != self._version:
            self._version = ghost.version
            self._redraw()
        # The slider follows the replay while it plays (and to where it stopped), never
        # while the user drags it: a value sent back then would be a stale one.
        if ghost.shown is not None and (ghost.playing or self._following):
            self._following = ghost.playing
            t = round(ghost.t_s / 0.02) * 0.02
            if abs(self.time.value - t) > 1e-9:
                self.time.value = t

    def _redraw(self) -> None:
        shown = self.ghost.shown
        for h in self.charts:
            h.remove()
        self.charts = []
        self.hide.visible = shown is not None
        self.note.visible = shown is None
        self.table.visible = shown is not None
        if shown is None:
            self.legend.content = LEGEND
            return
        self.time.max = max(0.02, round(shown.duration_s, 2))
        self.time.value = 0.0
        self.legend.content = f"Shown: **{_option(shown.job_id, shown.labels)}**. {LEGEND}"
        self.table.content = "Slip metrics, A and B side by side:\n\n" + metrics_table(shown.result)
        with self.tab:
            for chart in AB_CHARTS:
                data = chart_data(chart, shown.result)
                if len(data[0]) < 2:
                    data = tuple(np.zeros(2, dtype=np.float32) for _ in data)
                self.charts.append(
                    self.gui.add_uplot(
                        data=data,
                        series=series(shown.labels),  # type: ignore[arg-type]
                        title=chart.title,
                        # uPlot takes x for a Unix time unless told otherwise (DESIGN.md).
                        scales={"x": {"time": False, "auto": True}, "y": {"auto": True}},
                        axes=({"label": "time (s)"}, {"label": chart.unit}),
                        legend={"show": True},
                        aspect=CHART_ASPECT,
                    )
                )
