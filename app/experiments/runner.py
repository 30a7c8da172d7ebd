"""Run a declared experiment (app.experiments.spec): its trials in worker processes or as Ray
tasks, each finished trial cached in the output folder by a hash of its spec, then the
aggregates, `results.json`, `trials.csv` and `report.html` (app.experiments.report).

The cache key is the trial's full spec and the lab's version: an interrupted run resumes
where it stopped (`resume`), a re-run with one changed setting runs only the trials it
changes, and a new version of the lab runs everything again. The same seeds give the same
results whatever the backend or the number of workers (a trial is a deterministic function
of its spec); only the wall-clock figures differ.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import math
import multiprocessing
import os
import tempfile
import time
from collections.abc import Callable, Iterator
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from grasplab.app.batch.learningspec import LearningSpec
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.experiments import BACKENDS, agreement
from grasplab.app.experiments.spec import (
    LEARNED,
    ORDER_STATS,
    CellJob,
    Experiment,
    Metric,
    PosesSpec,
    Scan,
    check_scan,
    scanned,
)
from grasplab.app.experiments.tasks import Task, execute, spec_dict, trial_key, version
from grasplab.app.experiments.values import FAILURES, WALL, trial_values
from grasplab.core.params import ParamError

FORMAT = "grasplab-experiment-1"
TRIALS_DIR = "trials"
TRACES_DIR = "traces"
LEARNED_DIR = "learned"


class Cache:
    """The output folder's finished runs: trials/<key>.json, traces/<key>.npz, and the
    learned CPGs of learning runs as `grasplab learn cpg` files, learned/<key>.json (a
    trial's cpg or a run's init reads them)."""

    def __init__(self, out: Path, learned: Path | None = None) -> None:
        self.trials = out / TRIALS_DIR
        self.traces = out / TRACES_DIR
        self.learned = learned or out / LEARNED_DIR

    def learned_file(self, key: str, ext: str = ".json") -> Path:
        return self.learned / f"{key}{ext}"

    def get(self, task: Task) -> dict[str, Any] | None:
        path = self.trials / f"{task.key}.json"
        if not path.is_file():
            return self._learned_entry(task)
        try:
            entry: dict[str, Any] = json.loads(path.read_text())
        except (OSError, ValueError):
            return None  # a torn file: run the trial again
        if any(n not in entry.get("series_values", {}) for n in task.series_values):
            return None
        if isinstance(task.spec, PosesSpec) and not self.learned_file(task.key, ".npz").is_file():
            return None  # the model file is what its users read
        traced = (self.traces / f"{task.key}.npz").is_file()
        if task.trace and not traced and entry["result"].get("outcome") != "error":
            return None
        return entry

    def put(self, entry: dict[str, Any]) -> None:
        self.trials.mkdir(parents=True, exist_ok=True)
        trace = entry.pop("trace", None)
        if trace is not None:
            self.traces.mkdir(parents=True, exist_ok=True)
            np.savez_compressed(self.traces / f"{entry['key']}.npz", **trace)
        _write_atomic(self.trials / f"{entry['key']}.json", json.dumps(entry))
        self.restore_learned(entry)

    def restore_learned(self, entry: dict[str, Any]) -> None:
        """A learning run's file, for the runs that read it (written when missing)."""
        if "costs" not in entry["result"] or self.learned_file(entry["key"]).is_file():
            return
        self.learned.mkdir(parents=True, exist_ok=True)
        run = {k: v for k, v in entry["result"].items() if k != "outcome"}
        _write_atomic(self.learned_file(entry["key"]), json.dumps(run, indent=1))

    def _learned_entry(self, task: Task) -> dict[str, Any] | None:
        """A learning run another experiment made into a shared learned folder."""
        path = self.learned_file(task.key)
        if not isinstance(task.spec, LearningSpec) or not path.is_file():
            return None
        try:
            run = json.loads(path.read_text())
        except (OSError, ValueError):
            return None
        result = {**run, "outcome": "done"}
        return {
            "key": task.key,
            "spec": spec_dict(task.spec),
            "result": result,
            "series_values": {},
            "wall_s": 0.0,
        }

    def entry(self, key: str) -> dict[str, Any] | None:
        path = self.trials / f"{key}.json"
        if not path.is_file():
            return None
        loaded: dict[str, Any] = json.loads(path.read_text())
        return loaded

    def trace(self, key: str) -> dict[str, np.ndarray] | None:
        path = self.traces / f"{key}.npz"
        if not path.is_file():
            return None
        with np.load(path) as z:
            return {k: z[k] for k in z.files}


def _write_atomic(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)


def _local(tasks: list[Task], workers: int, executor: Executor | None) -> Iterator[dict[str, Any]]:
    if executor is None and (workers <= 1 or len(tasks) <= 1):
        yield from map(execute, tasks)
        return
    if executor is not None:  # the lab's worker pool
        yield from _drain(executor, tasks)
        return
    ctx = multiprocessing.get_context("spawn")  # safe beside the live engine's threads
    with ProcessPoolExecutor(workers, mp_context=ctx) as pool:
        yield from _drain(pool, tasks)


def _drain(pool: Executor, tasks: list[Task]) -> Iterator[dict[str, Any]]:
    futures = [pool.submit(execute, t) for t in tasks]
    try:
        for f in as_completed(futures):
            yield f.result()
    finally:
        for f in futures:
            f.cancel()


def _ray(tasks: list[Task], workers: int, address: str | None) -> Iterator[dict[str, Any]]:
    try:
        import ray
    except ImportError:
        raise ParamError(
            "backend: ray is not installed; pip install 'grasplab[ray]' (or use --backend local)"
        ) from None
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    started = not ray.is_initialized()
    if started:
        if address:
            ray.init(address=address, log_to_driver=False)
        else:  # a local Ray on this machine's cores, on loopback
            ray.init(
                num_cpus=workers,
                include_dashboard=False,
                log_to_driver=False,
                _node_ip_address="127.0.0.1",
            )
    try:
        remote = ray.remote(num_cpus=1)(execute)
        pending = [remote.remote(t) for t in tasks]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            yield ray.get(done[0])
    finally:
        if started:
            ray.shutdown()


def run_tasks(
    tasks: list[Task],
    backend: str,
    workers: int,
    address: str | None,
    executor: Executor | None = None,
) -> Iterator[dict[str, Any]]:
    if backend == "local":
        return _local(tasks, workers, executor)
    if backend == "ray":
        return _ray(tasks, workers, address)
    raise ParamError(f"backend: unknown {backend!r}; allowed: {', '.join(BACKENDS)}")


@dataclass
class Progress:
    """What the runner reports after each trial (failed: trials whose outcome is a failure,
    values.FAILURES, those that could not run included)."""

    done: int
    total: int
    cached: int
    failed: int


def run(
    exp: Experiment,
    out: Path,
    *,
    workers: int = 2,
    backend: str = "local",
    address: str | None = None,
    resume: bool = False,
    on_trial: Callable[[Progress], None] | None = None,
    stop: Callable[[], bool] = lambda: False,
    executor: Executor | None = None,
    learned: Path | None = None,
    scans: tuple[Scan, ...] = (),
) -> dict[str, Any]:
    """Run the experiment into `out` and write its results, trials table and report.
    learned: where learning runs' files go (default out/learned; `run all` shares one).
    executor: where the local backend's trials run (the lab's workers); else a process pool
    of `workers` (none for one: in this process). stop: asked after each trial.
    scans: settings to run at several values besides the experiment's own [[scan]] tables
    (the base run's results carry them under "scans", each claim's verdict per value).

    Raises:
        ParamError: a bad backend, or an output folder holding another run's trials
            without `resume`.
    """
    if backend not in BACKENDS:
        raise ParamError(f"backend: unknown {backend!r}; allowed: {', '.join(BACKENDS)}")
    cache = Cache(out, learned)
    if not resume and cache.trials.is_dir() and any(cache.trials.iterdir()):
        raise ParamError(
            f"out: {str(out)!r} already holds an experiment's trials; pass --resume to reuse "
            "them, or choose another folder"
        )
    out.mkdir(parents=True, exist_ok=True)
    entries: dict[str, dict[str, Any]] = {}
    for sc in scans:  # the experiment's own were checked when it was parsed
        check_scan(exp, sc)
    total = len(exp.learn) + exp.trial_count + exp.scan_trial_count(tuple(scans))
    progress = Progress(0, total, 0, 0)
    t0 = time.perf_counter()
    ran = 0

    def stage(tasks: list[Task]) -> None:
        """Run the tasks not cached yet; raise once stopped."""
        nonlocal ran
        todo: list[Task] = []
        seen = set(entries)
        for t in tasks:
            if t.key in seen:  # the same run twice (a [[learn]] run that is also a cell)
                progress.total -= 1
                continue
            seen.add(t.key)
            hit = cache.get(t)
            if hit is None:
                todo.append(t)
            else:
                entries[t.key] = hit
                cache.restore_learned(hit)
                progress.cached += 1
        _count(progress, entries)
        if on_trial is not None:
            on_trial(progress)
        if not todo:
            return
        stream = run_tasks(todo, backend, workers, address, executor)
        stopped = False
        try:
            for entry in stream:
                cache.put(entry)
                entries[entry["key"]] = entry
                ran += 1
                _count(progress, entries)
                if on_trial is not None:
                    on_trial(progress)
                if stop():
                    stopped = True
                    break
        finally:
            close = getattr(stream, "close", None)
            if close is not None:
                close()
        if stopped or any(t.key not in entries for t in todo):
            raise ParamError(
                f"stopped: {progress.done} of {progress.total} runs done; resume to finish"
            )

    def variant(v: Experiment) -> tuple[dict[str, Any], list[CellJob], list[Task], dict[str, str]]:
        """Run one setting of the experiment (its [[learn]] runs, then its cells)."""
        # The [[learn]] runs first, in waves: a run starting from another's parameters waits.
        keys: dict[str, str] = {}
        pending = list(v.learn)
        while pending:
            wave = [p for p in pending if _ref(_init(p.spec)) in (None, *keys)]
            tasks = [_resolved(p.spec, keys, cache) for p in wave]
            stage(tasks)
            for p, t in zip(wave, tasks, strict=True):
                keys[p.name] = t.key
            pending = [p for p in pending if p.name not in keys]
        traced = v.traced()
        needs = tuple(v.series_values())
        v_jobs = v.jobs()
        tasks = [
            _resolved(j.spec, keys, cache, needs, (j.row, j.column, j.repetition) in traced)
            for j in v_jobs
        ]
        stage(tasks)
        return aggregate(v, v_jobs, tasks, entries), v_jobs, tasks, keys

    results, jobs, tasks, keys = variant(exp)
    scan_runs = []
    for sc in (*exp.scans, *scans):  # each value of each scanned setting, the cache shared
        per_value = [variant(scanned(exp, sc, value))[0] for value in sc.values]
        scan_runs.append((sc, per_value))
    wall = time.perf_counter() - t0
    if scan_runs:
        add_scans(results, scan_runs)
    results["learned"] = {name: key for name, key in keys.items()}
    results["run"] = {
        "backend": backend,
        "workers": workers,
        "wall_s": wall,
        "trials_run": ran,
        "trials_cached": progress.cached,
    }
    _write_atomic(out / "results.json", json.dumps(results, indent=1))
    write_trials_csv(out / "trials.csv", exp, jobs, tasks, entries)
    from grasplab.app.experiments.report import write_report

    write_report(out / "report.html", exp, results, cache)
    return results


def _init(spec: LearningSpec | PosesSpec) -> str | None:
    return spec.init if isinstance(spec, LearningSpec) else None


def _ref(value: str | None) -> str | None:
    if isinstance(value, str) and value.startswith(LEARNED):
        return value[len(LEARNED) :]
    return None


def _resolved(
    spec: TrialSpec | LearningSpec | PosesSpec,
    keys: dict[str, str],
    cache: Cache,
    needs: tuple[str, ...] = (),
    trace: bool = False,
) -> Task:
    """The task of a spec: its key names each learned reference by that run's key (so a new
    learning run re-runs what uses it), and the spec it runs reads the run's file."""
    if isinstance(spec, PosesSpec):
        key = trial_key(spec)
        return Task(key, spec, out=str(cache.learned_file(key, ".npz").resolve()))
    fields = ("init",) if isinstance(spec, LearningSpec) else ("cpg", "pose_model")
    ext = {"init": ".json", "cpg": ".json", "pose_model": ".npz"}
    by_key: dict[str, Any] = {}
    by_path: dict[str, Any] = {}
    for f in fields:
        name = _ref(getattr(spec, f))
        if name is not None:
            by_key[f] = LEARNED + keys[name]
            by_path[f] = str(cache.learned_file(keys[name], ext[f]).resolve())
    if not by_key:
        return Task(trial_key(spec), spec, needs, trace)
    key = trial_key(dataclasses.replace(spec, **by_key))
    return Task(key, dataclasses.replace(spec, **by_path), needs, trace)


def _merged_settings(exp: Experiment, i: int, j: int) -> dict[str, Any]:
    """A cell's declared settings: [trial], then the row's, then the column's."""
    d = {**exp.trial, **exp.rows[i].trial, **exp.columns[j].trial}
    return json.loads(json.dumps(d))


def table3_rows(results: dict[str, Any]) -> list[dict[str, Any]]:
    """Seed000-table3's cells as `experiment table3 --json` printed them (issue 11): the
    object, the method (pd or cpg), the success rate in [0, 1] and the slider positions."""
    rows = []
    for c in results["cells"]:
        m, st = c["metrics"], c["settings"]
        paper = m["success_pct"]["paper"] or {}
        rows.append(
            {
                "object": st["object"],
                "method": "cpg" if "cpg" in st else "pd",
                "success_rate": (m["success_pct"]["mean"] or 0.0) / 100.0,
                "paper_success_rate": (paper.get("mean") or 0.0) / 100.0,
                "trials": c["trials"],
                "positions_mm": {
                    k: {"mean": m[f"{k}_mm"]["mean"], "sd": m[f"{k}_mm"]["sd"]}
                    for k in ("index", "middle", "thumb")
                },
                "outcomes": c["outcomes"],
            }
        )
    return rows


def _count(progress: Progress, entries: dict[str, dict[str, Any]]) -> None:
    progress.done = len(entries)
    progress.failed = sum(e["result"]["outcome"] in FAILURES for e in entries.values())


def _stats(metric: Metric, xs: list[float]) -> dict[str, Any]:
    """mean: mean, SD, n; percent: 100 x the mean of a 0/1 value; count: its sum; an order
    statistic: that trial's value."""
    finite = [x * metric.scale for x in xs if math.isfinite(x)]
    n = len(finite)
    factor = 100.0 if metric.stat == "percent" else 1.0
    if metric.stat in ORDER_STATS:  # one trial's value: no SD
        at = ORDER_STATS[metric.stat]
        ranked = sorted(finite)
        x = ranked[at] if len(ranked) > (at if at >= 0 else -at - 1) else math.nan
        return {"mean": _finite_or_none(x), "sd": None, "n": n, "missing": len(xs) - n}
    if metric.stat == "count":
        mean = float(np.sum(finite))
    else:
        mean = float(np.mean(finite)) * factor if n else math.nan
    sd = None
    if n > 1 and metric.stat != "count":
        sd = float(np.std(finite, ddof=1)) * factor
    return {"mean": _finite_or_none(mean), "sd": sd, "n": n, "missing": len(xs) - n}


def _finite_or_none(x: float) -> float | None:
    return x if math.isfinite(x) else None


def aggregate(
    exp: Experiment,
    jobs: list[CellJob],
    tasks: list[Task],
    entries: dict[str, dict[str, Any]],
) -> dict[str, Any]:
    """results.json's content (without the run's wall-clock figures)."""
    by_cell: dict[tuple[int, int], list[dict[str, float]]] = {}
    outcomes: dict[tuple[int, int], list[str]] = {}
    keys: dict[tuple[int, int], list[str]] = {}
    for job, task in zip(jobs, tasks, strict=True):
        e = entries[task.key]
        values = trial_values(e, exp.kind)
        by_cell.setdefault((job.row, job.column), []).append(values)
        outcomes.setdefault((job.row, job.column), []).append(e["result"]["outcome"])
        keys.setdefault((job.row, job.column), []).append(task.key)
    judged, claims = agreement.evaluate(exp, metric_values(exp, by_cell))
    cells = []
    for i, row in enumerate(exp.rows):
        for j, col in enumerate(exp.columns):
            vals = by_cell.get((i, j), [])
            metrics = {}
            for m in exp.metrics:
                s = _stats(m, _raw(m, vals))
                paper = m.paper[i][j] if m.paper is not None else None
                s["paper"] = None if paper is None else {"mean": paper[0], "sd": paper[1]}
                s["paper"] = s["paper"] and {**s["paper"], "n": exp.paper_trials(m, i, j)}
                if (i, j) in judged:
                    s["agreement"] = judged[i, j][m.name]
                metrics[m.name] = s
            cells.append(
                {
                    "row": i,
                    "column": j,
                    "row_label": row.label,
                    "column_label": col.label,
                    "trials": len(vals),
                    "skipped": (i, j) in exp.skip,
                    "outcomes": outcomes.get((i, j), []),
                    "keys": keys.get((i, j), []),
                    "settings": _merged_settings(exp, i, j),
                    "metrics": metrics,
                }
            )
    return {
        "format": FORMAT,
        "name": exp.name,
        "kind": exp.kind,
        "paper": exp.paper,
        "figure": exp.figure,
        "measures": exp.measures,
        "calibrates": list(exp.calibrates),
        "version": version(),
        "experiment": exp.declared,
        "trials": len(jobs),
        "metrics": [
            {
                "name": m.name,
                "of": m.of,
                "stat": m.stat,
                "label": m.title,
                "scale": m.scale,
                "where": m.where,
            }
            for m in exp.metrics
        ],
        "cells": cells,
        "claims": claims,
        "agreement": {"alpha": agreement.ALPHA, **agreement.totals(cells)},
    }


def metric_values(
    exp: Experiment, by_cell: dict[tuple[int, int], list[dict[str, float]]]
) -> agreement.CellValues:
    """Each cell's trial values per metric: `where` applied, scaled, the missing dropped."""
    out: agreement.CellValues = {}
    for cell, vals in by_cell.items():
        out[cell] = {}
        for m in exp.metrics:
            out[cell][m.name] = [x * m.scale for x in _raw(m, vals) if math.isfinite(x)]
    return out


def _raw(m: Metric, vals: list[dict[str, float]]) -> list[float]:
    """A metric's value of each trial that its `where` keeps, unscaled (NaN where missing)."""
    return [v.get(m.of, math.nan) for v in vals if m.where is None or v.get(m.where) == 1.0]


def add_scans(results: dict[str, Any], runs: list[tuple[Scan, list[dict[str, Any]]]]) -> None:
    """The scans into the base run's results: per scan its values' cells, claims and
    totals; per claim whether it holds for every value, and for which."""
    results["scans"] = [
        {
            "path": sc.path,
            "values": list(sc.values),
            "cells": [r["cells"] for r in per],
            "claims": [r["claims"] for r in per],
            "agreement": [r["agreement"] for r in per],
        }
        for sc, per in runs
    ]
    for k, c in enumerate(results["claims"]):
        c["per_value"] = [
            {
                "path": sc.path,
                "value": v,
                **_brief(r["claims"][k]),
            }
            for sc, per in runs
            for v, r in zip(sc.values, per, strict=True)
        ]
        c["holds_for_every_value"] = all(x["holds"] is True for x in c["per_value"])
        c["holds_for"] = [
            {"path": x["path"], "value": x["value"]} for x in c["per_value"] if x["holds"] is True
        ]


def write_trials_csv(
    path: Path,
    exp: Experiment,
    jobs: list[CellJob],
    tasks: list[Task],
    entries: dict[str, dict[str, Any]],
) -> None:
    """One row per trial: its cell, seed, key, outcome and every value; wall time last."""
    rows = []
    for job, task in zip(jobs, tasks, strict=True):
        e = entries[task.key]
        values = trial_values(e, exp.kind)
        rows.append((job, task, e, values))
    names = sorted({n for *_, v in rows for n in v} - {WALL})
    with path.open("w", newline="") as fh:
        w = csv.writer(fh)
        head = ["row", "column", "row_label", "column_label", "repetition", "seed", "key"]
        w.writerow([*head, "outcome", "failure_reason", *names, "wall_s"])
        for job, task, e, values in rows:
            w.writerow(
                [job.row, job.column, exp.rows[job.row].label, exp.columns[job.column].label]
                + [job.repetition, job.spec.seed, task.key, e["result"]["outcome"]]
                + [e["result"].get("failure_reason", "")]
                + [_csv_num(values.get(n, math.nan)) for n in names]
                + [f"{e['wall_s']:.3f}"]
            )


def _csv_num(x: float) -> str:
    return "" if not math.isfinite(x) else repr(float(x))


def format_results(exp: Experiment, results: dict[str, Any]) -> str:
    """Each metric's table as text, "sim mean +- SD / paper [verdict p]" per cell (a rate
    or a count with k/n), then the claims (per scanned value where the run has scans)."""
    from grasplab.app.experiments.labels import mean_sd, sig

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
    from grasplab.app.experiments.labels import mean_sd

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


def read_trials_csv(path: Path) -> dict[tuple[int, int], list[dict[str, float]]]:
    """trials.csv's values per cell (empty fields as NaN): what the cells were judged on."""
    out: dict[tuple[int, int], list[dict[str, float]]] = {}
    fixed = {"row", "column", "row_label", "column_label", "repetition", "seed", "key"}
    fixed |= {"outcome", "failure_reason"}
    with path.open(newline="") as fh:
        for r in csv.DictReader(fh):
            values = {k: float(v) if v != "" else math.nan for k, v in r.items() if k not in fixed}
            out.setdefault((int(r["row"]), int(r["column"])), []).append(values)
    return out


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
    from grasplab.app.experiments.labels import mean_sd
    from grasplab.app.experiments.spec import catalogue, load, parse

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
    from grasplab.app.experiments.spec import scanned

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
                per_claim[k].append({"path": scan.path, "value": value, **_brief(c)})
        out.append({"path": scan.path, "values": judged_values})
    for c, per in zip(claims, per_claim, strict=True):
        if per:
            c["per_value"] = per
            c["holds_for_every_value"] = all(x["holds"] is True for x in per)
            c["holds_for"] = [{"path": x["path"], "value": x["value"]} for x in per if x["holds"]]
    return out


def _brief(c: dict[str, Any]) -> dict[str, Any]:
    return {
        "holds": c["holds"],
        "verdict": c["verdict"],
        "p": c["p"],
        "p_opposite": c.get("p_opposite"),
    }
