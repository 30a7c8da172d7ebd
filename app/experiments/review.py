"""Finished runs judged again from their folders (`grasplab experiment agreement`): the cells
from trials.csv and the scans from the cached trials, against the catalogue's paper values as
they are now."""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from grasplab.app.experiments import agreement
from grasplab.app.experiments.cache import TRIALS_DIR
from grasplab.app.experiments.claims import Scan
from grasplab.app.experiments.experiment import Experiment, scanned
from grasplab.app.experiments.labels import mean_sd
from grasplab.app.experiments.results import brief, metric_values
from grasplab.app.experiments.spec import catalogue, load, parse
from grasplab.app.experiments.trials import read_trials_csv
from grasplab.app.experiments.values import trial_values
from grasplab.core.params import ParamError


def judge_folder(folder: Path) -> list[dict[str, Any]]:
    """Every cell with a paper value and every claim of the experiment folders under folder
    (a `run all` folder, or one experiment's), judged again from their trials.csv.

    The declarations used are the shipped experiment's as it is now where the folder holds
    one of the catalogue's (same name, same rows and columns): the paper values, their n and
    the claims are the lab's record of the paper, which a run made before they were declared
    does not carry. Otherwise the folder's own results.json declares them.

    Raises:
        ParamError: no results.json under folder.
    """

    if (folder / "results.json").is_file():
        dirs = [folder]
    else:
        dirs = sorted(d for d in folder.iterdir() if (d / "results.json").is_file())
    if not dirs:
        raise ParamError(f"folder: no results.json in {str(folder)!r} or its folders")
    out = []
    for d in dirs:
        results = json.loads((d / "results.json").read_text())
        exp = parse(results["experiment"], d.name)
        if results["name"] in catalogue():
            shipped = load(results["name"])
            same = [r.label for r in shipped.rows] == [r.label for r in exp.rows] and [
                c.label for c in shipped.columns
            ] == [c.label for c in exp.columns]
            exp = shipped if same else exp
        values = metric_values(exp, read_trials_csv(d / "trials.csv"))
        judged, claims = agreement.evaluate(exp, values)
        cells = []
        for (i, j), per in sorted(judged.items()):
            for m in exp.metrics:
                a = per[m.name]
                if a["verdict"] == "no paper value":
                    continue
                xs = values.get((i, j), {}).get(m.name, [])
                paper = m.paper[i][j] if m.paper is not None else None
                if a["test"] == "fisher":
                    sim, ref = f"{a['sim'][0]}/{a['sim'][1]}", f"{a['paper'][0]}/{a['paper'][1]}"
                else:
                    mean = sum(xs) / len(xs) if xs else None
                    sd = None
                    if len(xs) > 1 and mean is not None:
                        sd = math.sqrt(sum((x - mean) ** 2 for x in xs) / (len(xs) - 1))
                    sim = "-" if mean is None else mean_sd(mean, sd)
                    ref = "-" if paper is None else mean_sd(paper[0], paper[1])
                cells.append(
                    {
                        "experiment": exp.name,
                        "row": exp.rows[i].label,
                        "column": exp.columns[j].label,
                        "metric": m.name,
                        "label": m.title,
                        "sim": sim,
                        "paper": ref,
                        "n": len(xs),
                        "paper_n": exp.paper_trials(m, i, j),
                        "test": a["test"],
                        "p": a["p"],
                        "verdict": a["verdict"],
                        "why": a.get("assumed", ""),
                    }
                )
        scans = _judge_scans(d, exp, results, claims)
        out.append({"experiment": exp.name, "cells": cells, "claims": claims, "scans": scans})
    return out


def _judge_scans(
    folder: Path, exp: Experiment, results: dict[str, Any], claims: list[dict[str, Any]]
) -> list[dict[str, Any]]:
    """The folder's scans judged again from its cached trials (results.json names each
    value's trial keys): per scan and value the totals; each claim's per_value verdicts,
    holds_for_every_value and holds_for added to claims. A value whose trials are not all
    in the folder is left out, and said so."""

    out = []
    per_claim: list[list[dict[str, Any]]] = [[] for _ in claims]
    cache = folder / TRIALS_DIR
    for sc in results.get("scans", []):
        scan = Scan(sc["path"], tuple(sc["values"]))
        judged_values = []
        for value, cells in zip(sc["values"], sc["cells"], strict=True):
            by_cell: dict[tuple[int, int], list[dict[str, float]]] = {}
            missing = 0
            for c in cells:
                for key in c["keys"]:
                    path = cache / f"{key}.json"
                    if not path.is_file():
                        missing += 1
                        continue
                    entry = json.loads(path.read_text())
                    v = trial_values(entry, exp.kind)
                    by_cell.setdefault((c["row"], c["column"]), []).append(v)
            if missing:
                judged_values.append({"value": value, "missing_trials": missing})
                continue
            variant = scanned(exp, scan, value)
            judged, vclaims = agreement.evaluate(variant, metric_values(variant, by_cell))
            rows = [
                {"metrics": {k: {"agreement": a} for k, a in per.items()}}
                for per in judged.values()
            ]
            totals = {"alpha": agreement.ALPHA, **agreement.totals(rows)}
            judged_values.append({"value": value, "agreement": totals})
            for k, c in enumerate(vclaims):
                per_claim[k].append({"path": scan.path, "value": value, **brief(c)})
        out.append({"path": scan.path, "values": judged_values})
    for c, per in zip(claims, per_claim, strict=True):
        if per:
            c["per_value"] = per
            c["holds_for_every_value"] = all(x["holds"] is True for x in per)
            c["holds_for"] = [{"path": x["path"], "value": x["value"]} for x in per if x["holds"]]
    return out
