"""The report's plots, drawn with matplotlib's object API (a Figure of its own, no pyplot: the
lab's server draws reports in a thread, and importing this changes no process's backend) and
returned as inline SVG."""

from __future__ import annotations

import fnmatch
import html
import io
from typing import Any

import matplotlib
import numpy as np
from matplotlib.figure import Figure
from scipy.stats import binomtest

from grasplab.app.experiments.cache import Cache
from grasplab.app.experiments.experiment import Experiment
from grasplab.app.experiments.labels import human
from grasplab.app.experiments.metrics import Plot
from grasplab.app.experiments.values import trial_values

TRACE_POINTS = 2000  # points drawn per trace (the trial's 2 kHz series thinned)


def svg(fig: Figure) -> str:
    buf = io.StringIO()
    # Glyphs as paths, the page needs no font (matplotlib's default, held against a user's
    # matplotlibrc for this one save rather than set for the whole process).
    with matplotlib.rc_context({"svg.fonttype": "path"}):
        fig.savefig(buf, format="svg", bbox_inches="tight")
    text = buf.getvalue()
    return text[text.index("<svg") :]


def bars(exp: Experiment, results: dict[str, Any], name: str, title: str = "") -> str:
    """Grouped bars: per row, a bar per column (sim, SD as error bar) and the paper's value
    beside it as a hatched bar."""
    metric = next(m for m in exp.metrics if m.name == name)
    cells = {(c["row"], c["column"]): c["metrics"][name] for c in results["cells"]}
    nr, nc = len(exp.rows), len(exp.columns)
    width = 0.8 / (2 * nc)
    fig = Figure(figsize=(max(6.0, 1.6 * nr * nc / 2 + 3), 3.6))
    ax = fig.subplots()
    x = np.arange(nr)
    colours = matplotlib.colormaps["tab10"]
    rate = metric.stat == "percent"
    for j, col in enumerate(exp.columns):
        sim = [cells[i, j]["mean"] for i in range(nr)]
        paper = [(cells[i, j]["paper"] or {}).get("mean") for i in range(nr)]
        if rate:  # a rate's 95 % Wilson interval, not the SD of 0/1 values
            sd = _wilson_errors([_counts(cells[i, j], "sim") for i in range(nr)], sim)
            psd = _wilson_errors([_counts(cells[i, j], "paper") for i in range(nr)], paper)
        else:
            sd = [cells[i, j]["sd"] or 0.0 for i in range(nr)]
            psd = [(cells[i, j]["paper"] or {}).get("sd") or 0.0 for i in range(nr)]
        pos = x - 0.4 + (2 * j + 0.5) * width
        ax.bar(
            pos,
            [np.nan if v is None else v for v in sim],
            width,
            yerr=sd,
            capsize=2,
            color=colours(j),
            label=f"sim: {col.label}",
        )
        if any(p is not None for p in paper):
            ax.bar(
                pos + width,
                [np.nan if v is None else v for v in paper],
                width,
                yerr=psd,
                capsize=2,
                color="white",
                edgecolor=colours(j),
                hatch="///",
                label=f"paper: {col.label}",
            )
    ax.set_xticks(x, [r.label for r in exp.rows], fontsize=8)
    ax.set_ylabel(metric.title, fontsize=8)
    ax.set_title(title or metric.title, fontsize=10)
    if rate:
        ax.set_ylim(0.0, 105.0)
        ax.set_title((title or metric.title) + " (bars: 95 % Wilson intervals)", fontsize=10)
    # Below the axes, never over the bars.
    ax.legend(fontsize=7, ncols=2, loc="upper center", bbox_to_anchor=(0.5, -0.12))
    ax.grid(axis="y", alpha=0.3)
    return svg(fig)


def _counts(s: dict[str, Any], side: str) -> tuple[int, int] | None:
    a = s.get("agreement") or {}
    if side in a:
        return int(a[side][0]), int(a[side][1])
    if side == "sim" and s.get("mean") is not None and s["n"]:
        return round(s["mean"] / 100.0 * s["n"]), int(s["n"])
    return None


def _wilson_errors(counts: list[tuple[int, int] | None], means: list[float | None]) -> Any:
    """Bar error lengths (below, above) of each rate's 95 % Wilson interval, in percent."""
    lo, hi = [], []
    for c, m in zip(counts, means, strict=True):
        if c is None or m is None or c[1] == 0:
            lo.append(0.0)
            hi.append(0.0)
            continue
        ci = binomtest(c[0], c[1]).proportion_ci(method="wilson")
        lo.append(max(m - 100.0 * ci.low, 0.0))
        hi.append(max(100.0 * ci.high - m, 0.0))
    return np.array([lo, hi])


def traces(exp: Experiment, plot: Plot, results: dict[str, Any], cache: Cache) -> str:
    """A traced trial's series against time."""
    cell = next(c for c in results["cells"] if (c["row"], c["column"]) == (plot.row, plot.column))
    rep = plot.seed or 0
    series = cache.trace(cell["keys"][rep]) if rep < len(cell["keys"]) else None
    if series is None:
        return "<p>(no trace: the trial did not record one)</p>"
    fig = Figure(figsize=(9.0, 3.4))
    ax = fig.subplots()
    every = max(1, len(series["time_s"]) // TRACE_POINTS)  # a page, not a data file
    t = series["time_s"][::every]
    for c in plot.columns()[1:]:
        ax.plot(t, series[c][::every], lw=1.0, label=human(c))
    law = [
        c
        for c in series
        if c != "law.time_s" and any(fnmatch.fnmatch(c, p) for p in plot.law_patterns())
    ]
    for c in law:  # the law's state, sampled every 10 ms
        ax.plot(series["law.time_s"], series[c], lw=1.2, label=human(c))
    ax.set_xlabel("time (s)")
    ax.legend(fontsize=7, ncols=3, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.grid(alpha=0.3)
    seed = exp.seeds[rep]
    label = f"{exp.rows[plot.row].label}, {exp.columns[plot.column].label}, seed {seed}"
    ax.set_title(plot.title or label, fontsize=10)
    return svg(fig)


def costs(exp: Experiment, plot: Plot, results: dict[str, Any], cache: Cache) -> str:
    """A learning experiment's cost per period, one curve per cell (its first seed), as
    seed 000 Fig. 9 draws them."""
    fig = Figure(figsize=(9.0, 3.4))
    ax = fig.subplots()
    for c in results["cells"]:
        if not c["keys"]:
            continue
        entry = cache.entry(c["keys"][0])
        curve = (entry or {}).get("result", {}).get("costs", [])
        if curve:
            label = f"{c['row_label']}, {c['column_label']}"
            ax.plot(range(1, len(curve) + 1), curve, marker="*", ms=4, lw=1.0, label=label)
    ax.set_xlabel("period")
    ax.set_ylabel("mean rollout cost J_d (finger s)")
    ax.set_title(plot.title or "cost during learning", fontsize=10)
    ax.legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    ax.grid(alpha=0.3)
    return svg(fig)


def grid(exp: Experiment, plot: Plot, results: dict[str, Any], cache: Cache) -> str:
    """Each trial's start offset (x, y) in a panel per layer (z), filled where the metric's
    value is 1 (seed 002 Fig. 3: force closure), crossed where the open hand touched the
    object at the start; the caption gives, per layer, the radius around the planned position
    inside which every start succeeded (the position accuracy the grid implies)."""

    metric = next(m for m in exp.metrics if m.name == plot.metric)
    points: dict[float, list[tuple[float, float, float, float]]] = {}
    for c in results["cells"]:
        for key in c["keys"]:
            e = cache.entry(key)
            if e is None:
                continue
            x, y, z = (1e3 * v for v in e["spec"]["offset_m"])
            v = trial_values(e)
            points.setdefault(z, []).append((x, y, v.get(metric.of, 0.0), v["clear_start"]))
    layers = sorted(points)
    fig = Figure(figsize=(2.6 * len(layers) + 1, 3.0))
    axes = fig.subplots(1, len(layers), squeeze=False)
    notes = []
    for ax, z in zip(axes[0], layers, strict=True):
        pts = np.array(points[z])
        ok, clear = pts[:, 2] == 1.0, pts[:, 3] == 1.0
        ax.scatter(pts[ok, 0], pts[ok, 1], s=22, c="#1a7f37", label="success")
        ax.scatter(
            pts[~ok & clear, 0],
            pts[~ok & clear, 1],
            s=22,
            facecolors="none",
            edgecolors="#cf222e",
            label="failed",
        )
        ax.scatter(
            pts[~clear, 0], pts[~clear, 1], s=22, marker="x", c="#555", label="touched at start"
        )
        ax.set_title(f"z = {z:+.0f} mm", fontsize=9)
        ax.set_xlabel("x offset (mm)", fontsize=8)
        ax.set_aspect("equal")
        r = np.hypot(pts[:, 0], pts[:, 1])
        bad = r[~ok]
        notes.append(f"z {z:+.0f} mm: {float(bad.min()) if bad.size else float(r.max()):.0f} mm")
    axes[0][0].set_ylabel("y offset (mm)", fontsize=8)
    axes[0][-1].legend(fontsize=7, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    fig.suptitle(plot.title or metric.title, fontsize=10)
    caption = "Every start within this radius of the planned position succeeded: " + "; ".join(
        notes
    )
    return f"{svg(fig)}<figcaption>{html.escape(caption)}</figcaption>"
