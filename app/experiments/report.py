"""An experiment's report: one self-contained HTML page (no network: styles inline, plots as
inline SVG drawn by matplotlib) with each metric's table, sim beside paper, its bar chart with
error bars, and the traces the experiment asks for. Also the index page of `run all`."""

from __future__ import annotations

import html
from pathlib import Path
from typing import Any

from grasplab.app.experiments.cache import Cache
from grasplab.app.experiments.experiment import Experiment
from grasplab.app.experiments.figures import bars, costs, grid, traces
from grasplab.app.experiments.tables import LEGEND, claims_table, metric_table, scans_table

STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1100px; color: #222; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.92em; }
th, td { border: 1px solid #ccc; padding: 0.3em 0.6em; text-align: right; }
th { background: #f3f3f3; } td.label, th.label { text-align: left; }
.paper { color: #666; } .meta { color: #555; font-size: 0.9em; }
td.agrees, span.agrees { background: #dafbe1; } td.differs, span.differs { background: #ffd8d3; }
td.untested { background: #f6f8fa; }
td.inconclusive, span.inconclusive { background: #fff8c5; }
.verdict { font-size: 0.85em; color: #333; }
ul.legend { font-size: 0.88em; color: #444; }
figure { margin: 0 0 2em; } figcaption { color: #555; font-size: 0.9em; }
figure svg { max-width: 100%; height: auto; }
"""


def render(exp: Experiment, results: dict[str, Any], cache: Cache) -> str:
    parts = [
        f"<h1>{html.escape(exp.name)}</h1>",
        f"<p>{html.escape(exp.paper)}: {html.escape(exp.figure)}. {html.escape(exp.measures)}</p>",
        f"<p class='meta'>grasplab {html.escape(results['version'])}; {results['trials']} "
        f"trials, seeds {exp.seeds[0]}-{exp.seeds[-1]} per cell; backend "
        f"{html.escape(str(results.get('run', {}).get('backend', '')))}.</p>",
    ]
    if exp.calibrates:
        parts.append(
            "<p class='meta'>A calibration: it chooses "
            + ", ".join(f"<code>{html.escape(n)}</code>" for n in exp.calibrates)
            + " (grasplab assumptions), so its numbers are not compared as validation.</p>"
        )
    t = results.get("agreement")
    if t:
        parts.append(
            f"<p>Agreement with the paper (differs: p &lt; {t['alpha']}): "
            f"<span class='agrees'>{t['agrees']} agree</span>, "
            f"<span class='differs'>{t['differs']} differ</span>, "
            f"<span class='inconclusive'>{t['inconclusive']} inconclusive</span>, "
            f"{t['untested']} untested.</p>" + LEGEND
        )
    for m in exp.metrics:
        parts.append(f"<h2>{html.escape(m.title)}</h2>")
        if not m.compare:
            parts.append(f"<p class='meta'>Not compared: {html.escape(m.why)}</p>")
        parts.append(metric_table(exp, results, m.name))
        for p in exp.plots:
            if p.kind == "bars" and p.metric == m.name:
                parts.append(f"<figure>{bars(exp, results, m.name, p.title)}</figure>")
    parts.append(claims_table(results))
    parts.append(scans_table(exp, results))
    for p in exp.plots:
        if p.kind == "traces":
            parts.append(f"<figure>{traces(exp, p, results, cache)}</figure>")
        elif p.kind == "costs":
            parts.append(f"<figure>{costs(exp, p, results, cache)}</figure>")
        elif p.kind == "grid":
            parts.append(f"<figure>{grid(exp, p, results, cache)}</figure>")
    body = "\n".join(parts)
    return (
        "<!doctype html><html><head><meta charset='utf-8'>"
        f"<title>{html.escape(exp.name)}</title><style>{STYLE}</style></head>"
        f"<body>{body}</body></html>"
    )


def write_report(path: Path, exp: Experiment, results: dict[str, Any], cache: Cache) -> None:
    path.write_text(render(exp, results, cache))


def write_index(path: Path, runs: list[tuple[str, str, str, dict[str, Any]]]) -> None:
    """The `run all` page: (name, paper and figure, report path relative to the index, the
    agreement totals) per experiment."""
    rows = "".join(
        f"<tr><td class='label'><a href='{html.escape(href)}'>{html.escape(name)}</a></td>"
        f"<td class='label'>{html.escape(what)}</td>"
        f"<td class='agrees'>{t.get('agrees', 0)}</td><td class='differs'>{t.get('differs', 0)}"
        f"</td><td class='inconclusive'>{t.get('inconclusive', 0)}</td>"
        f"<td>{t.get('untested', 0)}</td></tr>"
        for name, what, href, t in runs
    )
    path.write_text(
        "<!doctype html><html><head><meta charset='utf-8'><title>grasplab experiments</title>"
        f"<style>{STYLE}</style></head><body><h1>grasplab experiments</h1>"
        "<table><tr><th class='label'>experiment</th><th class='label'>paper</th><th>agree</th>"
        f"<th>differ</th><th>inconclusive</th><th>untested</th></tr>{rows}"
        "</table></body></html>"
    )
