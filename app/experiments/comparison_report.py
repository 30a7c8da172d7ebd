"""An A/B comparison's report (app.batch.compare): one self-contained page with both runs'
slip metrics side by side, their traces over each other and the difference B - A (matplotlib's
object API, inline SVG, as the experiments' reports)."""

from __future__ import annotations

import html
from typing import Any

from matplotlib.figure import Figure

from grasplab.app.batch.compare import METRICS
from grasplab.app.experiments.figures import svg
from grasplab.app.experiments.report import STYLE

# The rows of the figure: what is drawn, its unit, and the traces in it.
_PANELS = (
    ("fingertip force", "N", ("force_thumb_n", "force_index_n", "force_middle_n")),
    ("slip signal", "", ("slip_signal",)),
    ("e_s (seed 000 eq. 10)", "m", ("slip_integral_m",)),
    ("object slip", "m", ("object_slip_m",)),
)


def _value(v: Any) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    return html.escape(str(v))


def figure(result: dict[str, Any]) -> str:
    """Both runs over each other (A solid, B dashed) and B - A, a row per panel."""
    fig = Figure(figsize=(10.0, 2.2 * len(_PANELS)))
    axes = fig.subplots(len(_PANELS), 2, sharex=True, squeeze=False)
    la, lb = result["labels"]
    for row, (title, unit, cols) in enumerate(_PANELS):
        ax, dax = axes[row]
        for c in cols:
            name = c.removeprefix("force_").removesuffix("_n")
            (line,) = ax.plot(result["a"]["trace"]["time_s"], result["a"]["trace"][c], lw=1)
            ax.plot(
                result["b"]["trace"]["time_s"],
                result["b"]["trace"][c],
                lw=1,
                ls="--",
                color=line.get_color(),
                label=f"{name}" if len(cols) > 1 else None,
            )
            dax.plot(result["difference"]["time_s"], result["difference"][c], lw=1)
        ax.set_ylabel(f"{title} ({unit})" if unit else title)
        dax.set_ylabel("B - A")
        if len(cols) > 1:
            ax.legend(fontsize=7, loc="upper right")
    axes[0][0].set_title(f"A: {la} (solid), B: {lb} (dashed)")
    axes[0][1].set_title("difference B - A")
    for ax in axes[-1]:
        ax.set_xlabel("time (s)")
    fig.tight_layout()
    return svg(fig)


def render(result: dict[str, Any], title: str = "A/B comparison") -> str:
    """The page: the two configurations, the metrics side by side, the figure."""
    la, lb = result["labels"]
    spec = result["spec"]["a"]
    rows = "".join(
        f"<tr><td class='label'>{html.escape(k)}</td>"
        f"<td>{_value(result['a']['metrics'][k])}</td><td>{_value(result['b']['metrics'][k])}</td></tr>"
        for k in METRICS
    )
    scene = (
        f"{spec['object']} ({spec['grasp']}), seed {spec['seed']}, {spec['pushes']} push(es) "
        f"{spec['direction']} at {spec['speed_mps'] * 100:g} cm/s "
        f"over {spec['distance_m'] * 100:g} cm"
    )
    return (
        "<!doctype html><html><head><meta charset='utf-8'>"
        f"<title>{html.escape(title)}</title><style>{STYLE}</style></head><body>"
        f"<h1>{html.escape(title)}</h1><p class='meta'>the same trial from the same seeded start: "
        f"{html.escape(scene)}</p>"
        f"<table><tr><th class='label'>metric</th><th>A: {html.escape(la)}</th>"
        f"<th>B: {html.escape(lb)}</th></tr>{rows}</table>"
        f"<figure>{figure(result)}</figure></body></html>"
    )
