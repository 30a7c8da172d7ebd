"""An experiment's report: one self-contained HTML page (no network: styles inline, plots as
inline SVG drawn by matplotlib) with each metric's table, sim beside paper, its bar chart with
error bars, and the traces the experiment asks for. Also the index page of `run all`."""

from __future__ import annotations

import fnmatch
import html
import io
from pathlib import Path
from typing import TYPE_CHECKING, Any

import matplotlib

matplotlib.use("Agg")  # no display; before pyplot is imported
import matplotlib.pyplot as plt
import numpy as np
from scipy.stats import binomtest

from grasplab.app.experiments.agreement import ALPHA
from grasplab.app.experiments.labels import human, mean_sd, sig
from grasplab.app.experiments.spec import Experiment, Plot

if TYPE_CHECKING:
    from grasplab.app.experiments.runner import Cache

plt.rcParams["svg.fonttype"] = "path"  # glyphs as paths: the page needs no font
TRACE_POINTS = 2000  # points drawn per trace (the trial's 2 kHz series thinned)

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


def _svg(fig: Any) -> str:
    buf = io.StringIO()
    fig.savefig(buf, format="svg", bbox_inches="tight")
    plt.close(fig)
    text = buf.getvalue()
    return text[text.index("<svg") :]


def _fmt(stats: dict[str, Any] | None) -> str:
    if stats is None or stats.get("mean") is None:
        return "&ndash;"
    return html.escape(mean_sd(stats["mean"], stats.get("sd"))).replace("+-", "&plusmn;")


def _sim(s: dict[str, Any], stat: str) -> str:
    """A cell's sim value: a rate with its count, a mean with its SD."""
    a = s.get("agreement") or {}
    if stat in ("percent", "count") and "sim" in a:
        k, n = a["sim"]
        return f"{_rate(s['mean'], stat)} <small>({k} of {n})</small>"
    return f"{_fmt(s)} <small>(n={s['n']})</small>"


def _paper(s: dict[str, Any], stat: str) -> str:
    paper = s.get("paper")
    if paper is None:
        return "paper &ndash;"
    n = paper.get("n")
    a = s.get("agreement") or {}
    if stat in ("percent", "count") and "paper" in a:
        k, pn = a["paper"]
        return f"paper {_rate(paper['mean'], stat)} ({k} of {pn})"
    return f"paper {_fmt(paper)}" + (f" (n={n})" if n else "")


def _rate(x: float, stat: str) -> str:
    return f"{x:.0f} %" if stat == "percent" else sig(x)


def _verdict(s: dict[str, Any]) -> tuple[str, str]:
    """The cell's class and its verdict line."""
    a = s.get("agreement")
    if a is None or a["verdict"] == "no paper value":
        return "", ""
    p = "" if a["p"] is None else f", p = {a['p']:.2g}"
    title = html.escape(a.get("assumed", ""), quote=True)
    line = f"<br><span class='verdict' title='{title}'>{a['verdict']} ({a['test']}{p})</span>"
    return a["verdict"], line


def metric_table(exp: Experiment, results: dict[str, Any], name: str) -> str:
    """Rows x columns, each cell "sim (n) / paper (n)" and its verdict, coloured: green
    agrees, red differs (p < ALPHA), grey untested (hover: what the test assumed)."""
    cells = {(c["row"], c["column"]): c for c in results["cells"]}
    stat = exp.metric(name).stat
    head = "".join(f"<th>{html.escape(c.label)}</th>" for c in exp.columns)
    body = []
    for i, row in enumerate(exp.rows):
        tds = []
        for j in range(len(exp.columns)):
            s = cells[i, j]["metrics"][name]
            cls, verdict = _verdict(s)
            paper = f"<br><span class='paper'>{_paper(s, stat)}</span>" if s.get("paper") else ""
            tds.append(f"<td class='{cls}'>{_sim(s, stat)}{paper}{verdict}</td>")
        body.append(f"<tr><td class='label'>{html.escape(row.label)}</td>{''.join(tds)}</tr>")
    return f"<table><tr><th class='label'></th>{head}</tr>{''.join(body)}</table>"


def claims_table(results: dict[str, Any]) -> str:
    """The paper's conclusions: each claim, its test and p, and per scanned value."""
    claims = results.get("claims") or []
    if not claims:
        return ""
    values = [f"{v['path']} = {v['value']}" for v in claims[0].get("per_value", [])]
    head = "".join(f"<th>{html.escape(v)}</th>" for v in values)
    rows = []
    for c in claims:
        tds = [f"<td class='label'>{html.escape(c['name'])}<br><small>{html.escape(c['text'])}"]
        tds[0] += "</small></td>"
        tds.append(_claim_cell(c["verdict"], c["p"], c.get("test", "")))
        tds += [_claim_cell(v["verdict"], v["p"]) for v in c.get("per_value", [])]
        rows.append(f"<tr>{''.join(tds)}</tr>")
    return (
        "<h2>The paper's claims</h2><p class='meta'>Each tested one-sided on the pooled trials "
        f"of its cells, both ways: it holds at p &lt; {ALPHA}, is contradicted where the "
        f"opposite direction is at p &lt; {ALPHA}, and is inconclusive otherwise.</p>"
        f"<table><tr><th class='label'>claim</th><th>this run</th>{head}</tr>{''.join(rows)}"
        "</table>"
    )


def _claim_cell(word: str, p: float | None, test: str = "") -> str:
    cls = {"holds": "agrees", "contradicted": "differs"}.get(word, word)
    detail = ", ".join(x for x in (test, "" if p is None else f"p = {p:.2g}") if x)
    return f"<td class='{cls}'>{word}<br><small>{detail}</small></td>"


def scans_table(exp: Experiment, results: dict[str, Any]) -> str:
    """Each scan: per metric with a paper value, each cell per value beside the paper."""
    parts = []
    for sc in results.get("scans", []):
        parts.append(f"<h2>Scan of {html.escape(sc['path'])}</h2>")
        totals = ", ".join(
            f"{v}: {a['agrees']} agree, {a['differs']} differ, {a['inconclusive']} inconclusive"
            for v, a in zip(sc["values"], sc["agreement"], strict=True)
        )
        parts.append(f"<p class='meta'>{html.escape(totals)}</p>")
        for m in exp.metrics:
            if m.paper is None:
                continue
            head = "".join(f"<th>{html.escape(str(v))}</th>" for v in sc["values"])
            rows = []
            for i, row in enumerate(exp.rows):
                for j, col in enumerate(exp.columns):
                    if (i, j) in exp.skip:
                        continue
                    label = row.label if len(exp.columns) == 1 else f"{row.label}, {col.label}"
                    tds = []
                    paper = None
                    for cells in sc["cells"]:
                        c = next(x for x in cells if (x["row"], x["column"]) == (i, j))
                        s = c["metrics"][m.name]
                        paper = paper or s.get("paper")
                        cls, verdict = _verdict(s)
                        tds.append(f"<td class='{cls}'>{_sim(s, m.stat)}{verdict}</td>")
                    ref = (
                        _fmt(paper)
                        if m.stat == "mean" or not paper
                        else _rate(paper["mean"], m.stat)
                    )
                    ptd = f"<td class='paper'>{ref}</td>"
                    rows.append(
                        f"<tr><td class='label'>{html.escape(label)}</td>{''.join(tds)}{ptd}</tr>"
                    )
            parts.append(f"<h3>{html.escape(m.title)}</h3>")
            parts.append(
                f"<table><tr><th class='label'></th>{head}<th>paper</th></tr>{''.join(rows)}"
                "</table>"
            )
    return "\n".join(parts)


LEGEND = (
    "<ul class='legend'><li><b>fisher</b>: Fisher's exact test, two-sided, on the sim's "
    "count of its trials against the paper's count of its declared n; assumes independent "
    "trials with one success probability per cell.</li><li><b>welch</b>: Welch's t-test from "
    "the summary statistics (mean, SD, n on both sides); assumes roughly normal means; where "
    "the paper gives no SD its value is taken as exact (the one-sample t-test).</li>"
    "<li><b>direction</b>: the paper's qualitative claim about the cell, one-sided both "
    "ways: agrees where the sim shows the paper's direction, differs where it shows the "
    "opposite one, inconclusive where it shows neither.</li>"
    "<li><b>none</b>: not tested, with the reason (hover).</li>"
    f"<li>differs: p &lt; {ALPHA}; with n = 5-10 a cell agreeing is the absence of evidence "
    "of a difference, not proof of none.</li></ul>"
)


def bars(exp: Experiment, results: dict[str, Any], name: str, title: str = "") -> str:
    """Grouped bars: per row, a bar per column (sim, SD as error bar) and the paper's value
    beside it as a hatched bar."""
    metric = next(m for m in exp.metrics if m.name == name)
    cells = {(c["row"], c["column"]): c["metrics"][name] for c in results["cells"]}
    nr, nc = len(exp.rows), len(exp.columns)
    width = 0.8 / (2 * nc)
    fig, ax = plt.subplots(figsize=(max(6.0, 1.6 * nr * nc / 2 + 3), 3.6))
    x = np.arange(nr)
    colours = plt.get_cmap("tab10")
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
    return _svg(fig)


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
    fig, ax = plt.subplots(figsize=(9.0, 3.4))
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
    return _svg(fig)


def costs(exp: Experiment, plot: Plot, results: dict[str, Any], cache: Cache) -> str:
    """A learning experiment's cost per period, one curve per cell (its first seed), as
    seed 000 Fig. 9 draws them."""
    fig, ax = plt.subplots(figsize=(9.0, 3.4))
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
    return _svg(fig)


def grid(exp: Experiment, plot: Plot, results: dict[str, Any], cache: Cache) -> str:
    """Each trial's start offset (x, y) in a panel per layer (z), filled where the metric's
    value is 1 (seed 002 Fig. 3: force closure), crossed where the open hand touched the
    object at the start; the caption gives, per layer, the radius around the planned position
    inside which every start succeeded (the position accuracy the grid implies)."""
    from grasplab.app.experiments.values import trial_values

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
    fig, axes = plt.subplots(1, len(layers), figsize=(2.6 * len(layers) + 1, 3.0), squeeze=False)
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
    return f"{_svg(fig)}<figcaption>{html.escape(caption)}</figcaption>"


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
