"""The report's HTML tables: each metric's cells, sim beside paper with the verdict, the
claims, the scans; and the legend of the tests behind the verdicts."""

from __future__ import annotations

import html
from typing import Any

from grasplab.app.experiments.agreement import ALPHA
from grasplab.app.experiments.experiment import Experiment
from grasplab.app.experiments.labels import mean_sd, sig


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
