"""A run's results as text, as `grasplab experiment run` prints them: each metric's table, sim
beside paper with the verdicts, the claims and the scans."""

from __future__ import annotations

from typing import Any

from grasplab.app.experiments import agreement
from grasplab.app.experiments.experiment import Experiment
from grasplab.app.experiments.labels import mean_sd, sig


def format_results(exp: Experiment, results: dict[str, Any]) -> str:
    """Each metric's table as text, "sim mean +- SD / paper [verdict p]" per cell (a rate
    or a count with k/n), then the claims (per scanned value where the run has scans)."""

    def cell(s: dict[str, Any] | None) -> str:
        if s is None or s.get("mean") is None:
            return "-"
        if m.stat in ("percent", "count"):
            return sig(s["mean"])
        return mean_sd(s["mean"], s.get("sd"))

    def judged(s: dict[str, Any]) -> str:
        a = s.get("agreement")
        if a is None or a["verdict"] == "no paper value":
            return ""
        p = "" if a["p"] is None else f" p={a['p']:.2g}"
        return f" [{a['verdict']}{p}]"

    cells = {(c["row"], c["column"]): c["metrics"] for c in results["cells"]}
    lines = [f"{exp.name}: {exp.paper}, {exp.figure} ({results['trials']} trials)"]
    if exp.calibrates:
        lines.append(f"a calibration of {', '.join(exp.calibrates)}: not compared as validation")
    width = max(len(r.label) for r in exp.rows)
    for m in exp.metrics:
        lines += ["", f"{m.title} (sim / paper)"]
        lines.append(" " * width + " | " + " | ".join(c.label for c in exp.columns))
        for i, row in enumerate(exp.rows):
            parts = []
            for j in range(len(exp.columns)):
                s = cells[i, j][m.name]
                a = s.get("agreement") or {}
                if "sim" in a:  # a rate or a count: k of n on both sides
                    sim = f"{cell(s)} ({a['sim'][0]}/{a['sim'][1]})"
                    ref = f"{cell(s['paper'])} ({a['paper'][0]}/{a['paper'][1]})"
                else:
                    sim, ref = cell(s), cell(s["paper"])
                paper = f" / {ref}{judged(s)}" if s["paper"] else judged(s)
                parts.append(sim + paper)
            lines.append(f"{row.label:{width}s} | " + " | ".join(parts))
    lines += format_claims(results)
    t = results.get("agreement")
    if t:
        lines.append(
            f"\nagreement (p < {t['alpha']} differs): {t['agrees']} agree, {t['differs']} "
            f"differ, {t['inconclusive']} inconclusive, {t['untested']} untested"
        )
    return "\n".join(lines)


def format_claims(results: dict[str, Any]) -> list[str]:
    """The claims, each with its verdict and p, and its verdict per scanned value."""
    claims = results.get("claims") or []
    if not claims:
        return []
    lines = ["", claims_heading()]
    for c in claims:
        p = "" if c["p"] is None else f", p = {c['p']:.2g}"
        what = "calibration criterion" if c.get("calibration") else ""
        lines.append(f"  {c['name']}: {c['verdict']}{p} ({c['test']}{what and '; ' + what})")
        for v in c.get("per_value", []):
            vp = "" if v["p"] is None else f", p = {v['p']:.2g}"
            lines.append(f"    {v['path']} = {v['value']}: {v['verdict']}{vp}")
    return lines


def claims_heading() -> str:
    """What a claim's verdict means, with the threshold (agreement.ALPHA)."""
    a = agreement.ALPHA
    return (
        f"claims (one-sided: holds at p < {a}; contradicted where the opposite direction "
        f"is at p < {a}; else inconclusive)"
    )


def format_scans(exp: Experiment, results: dict[str, Any]) -> str:
    """Each scan: each metric cell with a paper value, the paper's value then the sim's per
    scanned value with its verdict."""

    lines: list[str] = []
    for sc in results.get("scans", []):
        lines += ["", f"scan of {sc['path']}: {', '.join(map(str, sc['values']))}"]
        for m in exp.metrics:
            if m.paper is None:
                continue
            lines.append(f"  {m.title}")
            for i, row in enumerate(exp.rows):
                for j, col in enumerate(exp.columns):
                    ref = m.paper[i][j]
                    if ref is None or (i, j) in exp.skip:
                        continue
                    parts = [f"paper {mean_sd(*ref)}"]
                    for v, cells in zip(sc["values"], sc["cells"], strict=True):
                        c = next(x for x in cells if (x["row"], x["column"]) == (i, j))
                        s = c["metrics"][m.name]
                        a = s.get("agreement") or {}
                        text = "-" if s["mean"] is None else mean_sd(s["mean"], s["sd"])
                        parts.append(f"{v}: {text} [{a.get('verdict', 'untested')}]")
                    lines.append(f"    {row.label}, {col.label}: " + "; ".join(parts))
    return "\n".join(lines)
