"""An A/B comparison's charts (A, B and B - A against time) and its slip metrics side by side,
from the result app.batch.compare makes."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

A_STROKE, B_STROKE, DIFF_STROKE = "#2868eb", "#f58214", "#555555"  # the ghost's tints
FORCES = ("force_thumb_n", "force_index_n", "force_middle_n")


@dataclass(frozen=True)
class AbChart:
    title: str
    unit: str
    values: Callable[[dict[str, list[float]]], np.ndarray]  # a side's trace -> the series


def _grip_n(trace: dict[str, list[float]]) -> np.ndarray:
    return np.sum([np.asarray(trace[c]) for c in FORCES], axis=0)


AB_CHARTS = (
    AbChart(
        "A/B: object slip (mm), A, B and B - A",
        "mm",
        lambda tr: 1e3 * np.asarray(tr["object_slip_m"]),
    ),
    AbChart("A/B: grip force (N), sum of the fingertips, A, B and B - A", "N", _grip_n),
)


def series(labels: tuple[str, str]) -> tuple[dict[str, Any], ...]:
    return (
        {"label": "t (s)"},
        {"label": f"A: {labels[0]}", "stroke": A_STROKE, "width": 1.5},
        {"label": f"B: {labels[1]}", "stroke": B_STROKE, "width": 1.5},
        {"label": "B - A", "stroke": DIFF_STROKE, "width": 1.0, "dash": [6, 4]},
    )


def chart_data(chart: AbChart, result: dict[str, Any]) -> tuple[np.ndarray, ...]:
    """Time and A's, B's and B - A's values over the ticks both trials ran (float32)."""
    a, b = result["a"]["trace"], result["b"]["trace"]
    n = min(len(a["time_s"]), len(b["time_s"]))
    va, vb = chart.values(a)[:n], chart.values(b)[:n]
    t = np.asarray(a["time_s"][:n])
    return tuple(x.astype(np.float32) for x in (t, va, vb, vb - va))


# (label, the event's or the trial's key, scale to the unit shown, digits)
ROWS = (
    ("true slip onset (s)", "true_onset_s", 1.0, 3),
    ("detected (s)", "detected_s", 1.0, 3),
    ("detection latency (ms)", "latency_s", 1e3, 1),
    ("time to recover (ms)", "time_to_recover_s", 1e3, 0),
    ("drift (mm)", "drift_m", 1e3, 2),
    ("max drift (mm)", "max_drift_m", 1e3, 2),
    ("peak force (N)", "peak_force_n", 1.0, 2),
)


def _cell(x: float | None, scale: float, digits: int) -> str:
    return "-" if x is None else f"{x * scale:.{digits}f}"


def metrics_table(result: dict[str, Any]) -> str:
    """Markdown: each perturbation's slip event (app.rig.events) of A and B side by side,
    with B - A, and the trials' outcomes and slip distances."""
    a, b = result["a"], result["b"]
    lines = ["| | A | B | B - A |", "|---|---|---|---|"]
    ma, mb = a["metrics"], b["metrics"]
    lines.append(f"| outcome | {ma['outcome']} | {mb['outcome']} | |")
    sa, sb = ma["slip_distance_m"], mb["slip_distance_m"]
    lines.append(
        f"| slip distance (mm) | {sa * 1e3:.2f} | {sb * 1e3:.2f} | {(sb - sa) * 1e3:+.2f} |"
    )
    events = list(zip(a.get("events", []), b.get("events", []), strict=False))
    for k, (ea, eb) in enumerate(events):
        lines.append(f"| **{ea['kind']} {k + 1}** at {ea['onset_s']:.2f} s | | | |")
        for label, key, scale, digits in ROWS:
            xa, xb = ea[key], eb[key]
            # + 0.0: a difference that rounds to zero shows as +0, not -0
            d = None if xa is None or xb is None else round((xb - xa) * scale, digits) + 0.0
            diff = "" if d is None else f"{d:+.{digits}f}"
            lines.append(
                f"| {label} | {_cell(xa, scale, digits)} | {_cell(xb, scale, digits)} | {diff} |"
            )
    if not events:
        lines.append("| (no perturbation events) | | | |")
    return "\n".join(lines)
