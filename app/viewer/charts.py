"""Live uPlot charts: fingertip forces and slider positions against their references (seed 000
Fig. 10a-b), and the slip signal with the probe's travel (Fig. 10c-d)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np
import viser

from grasplab.app.live.engine import Engine, Snapshot
from grasplab.app.rig import COL
from grasplab.controllers.interface import numeric_state

if TYPE_CHECKING:
    from grasplab.app.viewer.panels import Panel

PLOT_POINTS = 400  # per series and update: about the pixel width of a chart
DEFAULT_WINDOW_S = 10.0
TIP_COLORS = {"thumb": "#d62728", "index": "#1f77b4", "middle": "#2ca02c"}


@dataclass(frozen=True)
class Chart:
    title: str
    columns: tuple[tuple[str, str, float, bool], ...]  # (column, label, scale, dashed)
    unit: str


CHARTS = (
    Chart(
        "Fingertip force (N): measured, reference dashed",
        tuple(
            item
            for f in ("thumb", "index", "middle")
            for item in (
                (f"force_{f}_n", f"{f}", 1.0, False),
                (f"force_ref_{f}_n", f"{f} ref", 1.0, True),
            )
        ),
        "N",
    ),
    Chart(
        "Slider position (mm): measured, reference dashed",
        tuple(
            item
            for f, d in (("thumb", "thumb_fe"), ("index", "index"), ("middle", "middle"))
            for item in (
                (f"pos_{d}", f"{f}", 1e3, False),
                (f"pos_ref_{d}", f"{f} ref", 1e3, True),
            )
        ),
        "mm",
    ),
    Chart(
        "Slip signal, e_s, probe travel and object slip",
        (
            ("slip_signal", "slip signal (0/1)", 1.0, False),
            ("slip_integral_m", "e_s (mm)", 1e3, False),
            ("probe_travel_m", "probe (mm)", 1e3, True),
            ("object_slip_m", "object slip (mm)", 1e3, False),
        ),
        "",
    ),
)
_SLIP_COLORS = ("#9467bd", "#ff7f0e", "#7f7f7f", "#8c564b")


def _series(chart: Chart, index: int) -> list[dict[str, Any]]:
    out: list[dict[str, Any]] = [{"label": "t (s)"}]
    for i, (_, label, _, dashed) in enumerate(chart.columns):
        finger = label.split()[0]
        color = TIP_COLORS.get(finger, _SLIP_COLORS[i % len(_SLIP_COLORS)])
        s: dict[str, Any] = {"label": label, "stroke": color, "width": 1.5}
        if dashed:
            s["dash"] = [6, 4]
        out.append(s)
    return out


def add_charts(
    client: viser.ClientHandle, orders: list[float] | None = None
) -> list[viser.GuiUplotHandle]:
    """The three charts in a client's panel, empty until the first update (at the given
    places in the panel, when they replace earlier ones)."""
    handles = []
    for k, chart in enumerate(CHARTS):
        empty = tuple(np.zeros(2, dtype=np.float32) for _ in range(len(chart.columns) + 1))
        handles.append(
            client.gui.add_uplot(
                data=empty,
                series=tuple(_series(chart, k)),  # type: ignore[arg-type]
                title=chart.title,
                # uPlot takes x for a Unix time unless told otherwise (DESIGN.md).
                scales={"x": {"time": False, "auto": True}, "y": {"auto": True}},
                legend={"show": True},
                aspect=1.6,
                order=orders[k] if orders else None,
            )
        )
    return handles


def numeric_keys(state: dict[str, object]) -> list[str]:
    """Entries of a law's state that the law-state chart can plot."""
    return list(numeric_state(state))


def add_law_chart(client: viser.ClientHandle, key: str, dims: int) -> viser.GuiUplotHandle:
    """A chart of one entry of the law's state over time: one series per element."""
    names = ("thumb", "index", "middle") if dims == 3 else tuple(f"[{i}]" for i in range(dims))
    series: list[dict[str, Any]] = [{"label": "t (s)"}]
    for i, n in enumerate(names[:dims] if dims > 1 else (key,)):
        color = TIP_COLORS.get(n, _SLIP_COLORS[i % len(_SLIP_COLORS)])
        series.append({"label": n, "stroke": color, "width": 1.5})
    empty = tuple(np.zeros(2, dtype=np.float32) for _ in range(len(series)))
    return client.gui.add_uplot(
        data=empty,
        series=tuple(series),  # type: ignore[arg-type]
        title=f"law state: {key}",
        scales={"x": {"time": False, "auto": True}, "y": {"auto": True}},
        legend={"show": True},
        aspect=1.6,
    )


class PlotSet:
    """Thins the telemetry window once per update and hands it to every client's charts."""

    def __init__(self, engine: Engine) -> None:
        self.engine = engine
        self.updates = 0
        self._law_cache: dict[tuple[str, float], tuple[np.ndarray, np.ndarray]] = {}

    def data(self, window_s: float) -> list[tuple[np.ndarray, ...]]:
        rows = self.engine.telemetry.window(window_s, PLOT_POINTS)
        if len(rows) < 2:
            rows = np.zeros((2, len(COL)))
        t = rows[:, 0].astype(np.float32)
        return [
            (
                t,
                *(
                    rows[:, COL[c]].astype(np.float32) * np.float32(scale)
                    for c, _, scale, _ in ch.columns
                ),
            )
            for ch in CHARTS
        ]

    def update(self, panels: Sequence[Panel], snap: Snapshot) -> None:
        cache: dict[float, list[tuple[np.ndarray, ...]]] = {}
        self._law_cache = {}
        for panel in panels:
            if not panel.plots_visible or (snap.paused and panel.plotted_time == snap.time_s):
                continue
            if panel.charts_episode != snap.episode:
                panel.reset_charts(snap.episode)
            w = panel.window_s
            if w not in cache:
                cache[w] = self.data(w)
            for handle, data in zip(panel.charts, cache[w], strict=True):
                handle.data = data
            self._law_chart(panel, w)
            panel.plotted_time = snap.time_s
        self.updates += 1

    def _law_chart(self, panel: Panel, window_s: float) -> None:
        key = panel.law_key
        if not key:
            return
        if (key, window_s) not in self._law_cache:  # once per update for all clients
            self._law_cache[key, window_s] = self.engine.law_trace(key, window_s)
        t, v = self._law_cache[key, window_s]
        if len(t) < 2:
            return
        dims = v.shape[1]
        if panel.law_chart is None or panel.law_chart_for != (key, dims):
            panel.replace_law_chart(key, dims)
        if panel.law_chart is not None:
            step = max(1, len(t) // PLOT_POINTS)
            data: list[np.ndarray] = [t[::step].astype(np.float32)]
            data += [v[::step, i].astype(np.float32) for i in range(dims)]
            panel.law_chart.data = tuple(data)
