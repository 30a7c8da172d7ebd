"""Live uPlot charts: fingertip forces and slider positions against their references (seed 000
Fig. 10a-b), the slip signal with the probe's travel (Fig. 10c-d), and each fingertip's
friction-cone use beside the slip detector's output."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import viser

from grasplab.app.live.engine import Engine, Snapshot
from grasplab.app.live.telemetry import CONTACT_COLUMNS
from grasplab.app.rig import COL
from grasplab.app.viewer.tactile import TactileImage, TactileView
from grasplab.controllers.interface import numeric_state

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
        "mm; slip signal 0/1",
    ),
)
_SLIP_COLORS = ("#9467bd", "#ff7f0e", "#7f7f7f", "#8c564b")
# From the contact ring (Engine.contact_telemetry, at the snapshot rate), not the 2 kHz one.
CONE_CHART = Chart(
    "Friction-cone use |f_t| / (mu f_n); slip detector's output dashed",
    tuple(
        item
        for f in ("thumb", "index", "middle")
        for item in (
            (f"cone_use_{f}", f"{f}", 1.0, False),
            (f"slip_signal_{f}", f"{f} slip (0/1)", 1.0, True),
        )
    ),
    "cone use; slip 0/1",
)
CONTACT_COL = {c: i for i, c in enumerate(CONTACT_COLUMNS)}
# Half the other charts' points: its seven series at 400 points added 300 KB/s per viewer
# (grasplab bench --live); 200 over a 10 s window still draws every 50 ms.
CONE_POINTS = 200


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


CHART_ASPECT = 2.6  # width / height: the four stacked charts fit a 1000 px high page
PANEL_WIDTH_PX = 470  # each chart at least 400 px wide, beside the 3D view


def add_charts(
    client: viser.ClientHandle, orders: list[float] | None = None
) -> list[viser.GuiUplotHandle]:
    """The three charts, empty until the first update (at the given places, when they
    replace earlier ones)."""
    handles = []
    for k, chart in enumerate((*CHARTS, CONE_CHART)):
        empty = tuple(np.zeros(2, dtype=np.float32) for _ in range(len(chart.columns) + 1))
        handles.append(
            client.gui.add_uplot(
                data=empty,
                series=tuple(_series(chart, k)),  # type: ignore[arg-type]
                title=chart.title,
                # uPlot takes x for a Unix time unless told otherwise (DESIGN.md).
                scales={"x": {"time": False, "auto": True}, "y": {"auto": True}},
                axes=_axes(chart),  # type: ignore[arg-type]
                legend={"show": True},
                aspect=CHART_ASPECT,
                order=orders[k] if orders else None,
            )
        )
    return handles


def _axes(chart: Chart) -> tuple[dict[str, Any], ...]:
    """Axis captions with their units."""
    return ({"label": "time (s)"}, {"label": chart.unit or "value"})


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
        axes=({"label": "time (s)"}, {"label": key}),
        legend={"show": True},
        aspect=CHART_ASPECT,
    )


TAB_ICONS = (viser.Icon.CHART_LINE, viser.Icon.CHART_DOTS, viser.Icon.SCHOOL)


def load_tab_icons() -> None:
    """Read the tabs' icons now. viser reads an icon from its 4,000-entry zip on first use (90
    ms each, cached after): done on a browser's first connect, that stalled the engine thread
    for 150 ms (grasplab bench --live's tick lag)."""
    try:
        from viser._icons import svg_from_icon  # viser's cached reader (not public API)
    except ImportError:
        return
    for icon in TAB_ICONS:
        svg_from_icon(icon)


class ChartPanel:
    """One browser's charts, in a panel docked at the left of the 3D view rather than in
    the control panel: the live charts in the first tab (with the time window and the pads'
    taxels), one entry of the law's state in the second."""

    def __init__(
        self, client: viser.ClientHandle, snap: Snapshot, tactile_view: TactileView | None = None
    ) -> None:
        self.client = client
        gui = client.gui
        self.panel = gui.add_panel()
        live, law, learn = TAB_ICONS
        self.live_tab = self.panel.add_tab("Live charts", live)
        self.law_tab = self.panel.add_tab("Law state", law)
        self.learn_tab = self.panel.add_tab("Learning", learn)
        with self.learn_tab:
            self.learn_chart = client.gui.add_uplot(
                data=(np.zeros(2, dtype=np.float32), np.zeros(2, dtype=np.float32)),
                series=(
                    {"label": "period"},
                    {"label": "mean cost J_d", "stroke": "#1f77b4", "width": 1.5},
                ),
                title="Learning: mean cost per period (finger-seconds)",
                scales={"x": {"time": False, "auto": True}, "y": {"auto": True}},
                axes=({"label": "period"}, {"label": "J_d (finger s)"}),
                legend={"show": True},
                aspect=CHART_ASPECT,
            )
        self._learn_len = -1
        self.window_s = DEFAULT_WINDOW_S
        self.plotted_time: tuple[float, float | None] = (-1.0, None)  # (now, scrubbed to)
        with self.live_tab:
            self.charts = add_charts(client)
            self.tactile_view = tactile_view or TactileView()
            self.tactile = TactileImage(gui, snap.taxels_n, self.tactile_view)
            self.window = gui.add_slider(
                "window (s)", min=1.0, max=30.0, step=1.0, initial_value=DEFAULT_WINDOW_S
            )
        self.window.on_update(lambda _: setattr(self, "window_s", float(self.window.value)))
        self.charts_episode = snap.episode
        keys = numeric_keys(snap.controller_state) or ["(none)"]
        with self.law_tab:
            self.law_signal: Any = gui.add_dropdown(
                "law signal", tuple(keys), initial_value=keys[0], hint="an entry of the law's state"
            )
        self.law_key = keys[0] if keys[0] != "(none)" else ""
        self.law_signal.on_update(lambda _: self._pick_law_key(str(self.law_signal.value)))
        self.law_chart: viser.GuiUplotHandle | None = None
        self.law_chart_for: tuple[str, int] = ("", 0)
        self.panel.dock_left()
        self.panel.set_width(PANEL_WIDTH_PX)

    def _pick_law_key(self, key: str) -> None:
        self.law_key = "" if key == "(none)" else key

    def reset(self, episode: int) -> None:
        """New charts for a new episode: simulated time starts again at zero, and the
        browser's charts would keep the old episode's time range."""
        orders = [h.order for h in self.charts]
        for h in self.charts:
            h.remove()
        with self.live_tab:
            self.charts = add_charts(self.client, orders)
        if self.law_chart is not None:
            self.law_chart.remove()
            self.law_chart, self.law_chart_for = None, ("", 0)
        self.charts_episode = episode

    def replace_law_chart(self, key: str, dims: int) -> None:
        """A new chart for another entry (or another law): series follow its elements."""
        if self.law_chart is not None:
            self.law_chart.remove()
        with self.law_tab:
            self.law_chart = add_law_chart(self.client, key, dims)
        self.law_chart_for = (key, dims)

    def show_learning(self, costs: np.ndarray | None) -> None:
        """The cost curve of the learning run this client follows (when it grows)."""
        if costs is None or len(costs) == self._learn_len:
            return
        self._learn_len = len(costs)
        if len(costs) >= 2:
            x = np.arange(1, len(costs) + 1, dtype=np.float32)
            self.learn_chart.data = (x, costs.astype(np.float32))  # type: ignore[assignment]

    def sync(self, snap: Snapshot) -> None:
        """Offer the active law's plottable entries."""
        keys = tuple(numeric_keys(snap.controller_state)) or ("(none)",)
        if tuple(self.law_signal.options) != keys:
            self.law_signal.options = keys
            if self.law_key not in keys:
                self.law_signal.value = keys[0]
                self._pick_law_key(keys[0])


def _chart_data(chart: Chart, rows: np.ndarray, col: dict[str, int]) -> tuple[np.ndarray, ...]:
    if len(rows) < 2:
        rows = np.zeros((2, len(col)))
    t = rows[:, 0].astype(np.float32)
    columns = chart.columns
    return (t, *(rows[:, col[c]].astype(np.float32) * np.float32(s) for c, _, s, _ in columns))


class PlotSet:
    """Thins the telemetry window once per update and hands it to every client's charts."""

    def __init__(self, engine: Engine) -> None:
        self.engine = engine
        self.updates = 0
        self._law_cache: dict[tuple[str, float], tuple[np.ndarray, np.ndarray]] = {}

    def data(self, window_s: float, until_s: float | None = None) -> list[tuple[np.ndarray, ...]]:
        """Each chart's data (CHARTS, then CONE_CHART) over the last window_s (before until_s:
        the history scrubbed back to, app.viewer.scrub)."""
        rows = self.engine.telemetry.window(window_s, PLOT_POINTS, until_s)
        out = [_chart_data(ch, rows, COL) for ch in CHARTS]
        rows = self.engine.contact_telemetry.window(window_s, CONE_POINTS, until_s)
        return [*out, _chart_data(CONE_CHART, rows, CONTACT_COL)]

    def update(
        self, panels: Sequence[ChartPanel], snap: Snapshot, until_s: float | None = None
    ) -> None:
        cache: dict[float, list[tuple[np.ndarray, ...]]] = {}
        self._law_cache = {}
        shown = (snap.time_s, until_s)
        for panel in panels:
            panel.tactile.show(snap.taxels_n, panel.tactile_view)  # paused too: its toggle
            if snap.paused and panel.plotted_time == shown:
                continue
            if panel.charts_episode != snap.episode:
                panel.reset(snap.episode)
            w = panel.window_s
            if w not in cache:
                cache[w] = self.data(w, until_s)
            for handle, data in zip(panel.charts, cache[w], strict=True):
                handle.data = data
            self._law_chart(panel, w)
            panel.plotted_time = shown
        self.updates += 1

    def _law_chart(self, panel: ChartPanel, window_s: float) -> None:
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
