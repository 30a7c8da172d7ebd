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
import functools
import hashlib
import json
import math
import multiprocessing
import os
import tempfile
import time
import traceback
from collections.abc import Callable, Iterator
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from grasplab.app.batch.learning_jobs import LearningSpec, learn_spec
from grasplab.app.batch.pose_learning import train
from grasplab.app.batch.trial import TrialSpec, run_trial
from grasplab.app.experiments import BACKENDS
from grasplab.app.experiments.spec import LEARNED, CellJob, Experiment, Metric, PosesSpec
from grasplab.app.experiments.values import FAILURES, WALL, series_values, trial_values
from grasplab.controllers.spec import ParamError

FORMAT = "grasplab-experiment-1"
TRIALS_DIR = "trials"
TRACES_DIR = "traces"
LEARNED_DIR = "learned"


@functools.cache
def version() -> str:
    """The lab's version and a hash of its code and data (every .py and .toml of the
    package): the cache key's part that a change to the simulation, a law or a catalogue
    entry changes, version bump or not."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as pkg_version

    try:
        v = pkg_version("grasplab")
    except PackageNotFoundError:  # a checkout used in place without an install
        v = "0"
    root = Path(__file__).resolve().parents[2]  # the package root (app/, sim/, ...)
    h = hashlib.sha256()
    for folder in ("app", "sim", "controllers"):
        for path in sorted((root / folder).rglob("*")):
            if path.suffix in (".py", ".toml") and "__pycache__" not in path.parts:
                h.update(str(path.relative_to(root)).encode())
                h.update(path.read_bytes())
    return f"{v}+{h.hexdigest()[:10]}"


def spec_dict(spec: TrialSpec | LearningSpec | PosesSpec) -> dict[str, Any]:
    """The spec as JSON-ready data (tuples as lists), the same for the same spec."""
    d = dataclasses.asdict(spec)
    if isinstance(spec, TrialSpec):
        d["controller_params"] = dict(spec.controller_params)
        d["slip_params"] = dict(spec.slip_params)
    out: dict[str, Any] = json.loads(json.dumps(d))
    return out


def _hash(d: dict[str, Any]) -> str:
    text = json.dumps({**d, "version": version()}, sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:20]


def trial_key(spec: TrialSpec | LearningSpec | PosesSpec) -> str:
    """The cache key: a hash of the spec (a learned reference by its run's key) and the
    lab's version."""
    kind = {LearningSpec: "learn", PosesSpec: "poses"}.get(type(spec), "spec")
    return _hash({kind: spec_dict(spec)})


@dataclass(frozen=True)
class Task:
    """What a worker needs for one run: a trial, or a learning run (its learned references
    resolved to files)."""

    key: str
    spec: TrialSpec | LearningSpec | PosesSpec
    series_values: tuple[str, ...] = ()
    trace: bool = False
    out: str | None = None  # where a pose model is saved


def _error_result(e: Exception) -> dict[str, Any]:
    last = traceback.format_exception_only(type(e), e)[-1].strip()
    return {"outcome": "error", "failure_reason": f"error: {last}"}


def execute(task: Task) -> dict[str, Any]:
    """Run one trial or learning run (in a worker process or a Ray task). A run that raises
    is an entry with outcome "error" and its reason, not an exception: one bad run does not
    stop the experiment."""
    t0 = time.perf_counter()
    trace = None
    values: dict[str, float] = {}
    spec = task.spec
    try:
        if isinstance(spec, PosesSpec):
            assert task.out is not None
            Path(task.out).parent.mkdir(parents=True, exist_ok=True)
            summary = train(task.out, seeds=tuple(range(spec.seeds)), workers=1)
            result = {**json.loads(json.dumps(summary, default=str)), "outcome": "done"}
        elif isinstance(spec, LearningSpec):
            result = {**learn_spec(spec).to_dict(), "outcome": "done"}
        else:
            r = run_trial(spec, record=bool(task.series_values) or task.trace)
            result = r.to_dict()
            values = series_values(list(task.series_values), r.series, result)
            if task.trace and r.series is not None:
                trace = {k: np.asarray(v, dtype=np.float32) for k, v in r.series.items()}
    except Exception as e:  # reported as a failed run with its reason
        result = _error_result(e)
        values = {n: math.nan for n in task.series_values}
    return {
        "key": task.key,
        "spec": spec_dict(spec),
        "result": result,
        "series_values": values,
        "wall_s": time.perf_counter() - t0,
        "trace": trace,
    }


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
) -> dict[str, Any]:
    """Run the experiment into `out` and write its results, trials table and report.
    learned: where learning runs' files go (default out/learned; `run all` shares one).
    executor: where the local backend's trials run (the lab's workers); else a process pool
    of `workers` (none for one: in this process). stop: asked after each trial.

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
    jobs = exp.jobs()
    entries: dict[str, dict[str, Any]] = {}
    progress = Progress(0, len(exp.learn) + len(jobs), 0, 0)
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

    # The [[learn]] runs first, in waves: a run starting from another's parameters waits.
    keys: dict[str, str] = {}
    pending = list(exp.learn)
    while pending:
        wave = [p for p in pending if _ref(_init(p.spec)) in (None, *keys)]
        tasks = [_resolved(p.spec, keys, cache) for p in wave]
        stage(tasks)
        for p, t in zip(wave, tasks, strict=True):
            keys[p.name] = t.key
        pending = [p for p in pending if p.name not in keys]
    traced = exp.traced()
    needs = tuple(exp.series_values())
    tasks = [
        _resolved(j.spec, keys, cache, needs, (j.row, j.column, j.repetition) in traced)
        for j in jobs
    ]
    stage(tasks)
    wall = time.perf_counter() - t0
    results = aggregate(exp, jobs, tasks, entries)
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
    """mean: mean, SD, n; percent: 100 x the mean of a 0/1 value; count: its sum."""
    finite = [x * metric.scale for x in xs if math.isfinite(x)]
    n = len(finite)
    factor = 100.0 if metric.stat == "percent" else 1.0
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
    cells = []
    for i, row in enumerate(exp.rows):
        for j, col in enumerate(exp.columns):
            vals = by_cell.get((i, j), [])
            metrics = {}
            for m in exp.metrics:
                kept = [v for v in vals if m.where is None or v.get(m.where) == 1.0]
                s = _stats(m, [v.get(m.of, math.nan) for v in kept])
                paper = m.paper[i][j] if m.paper is not None else None
                s["paper"] = None if paper is None else {"mean": paper[0], "sd": paper[1]}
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
    }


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
    """Each metric's table as text, "sim mean +- SD / paper" per cell."""

    def cell(s: dict[str, Any] | None) -> str:
        if s is None or s.get("mean") is None:
            return "-"
        text = f"{s['mean']:.3g}"
        return text + (f" +- {s['sd']:.2g}" if s.get("sd") is not None else "")

    cells = {(c["row"], c["column"]): c["metrics"] for c in results["cells"]}
    lines = [f"{exp.name}: {exp.paper}, {exp.figure} ({results['trials']} trials)"]
    width = max(len(r.label) for r in exp.rows)
    for m in exp.metrics:
        lines += ["", f"{m.title} (sim / paper)"]
        lines.append(" " * width + " | " + " | ".join(c.label for c in exp.columns))
        for i, row in enumerate(exp.rows):
            parts = []
            for j in range(len(exp.columns)):
                s = cells[i, j][m.name]
                parts.append(cell(s) + (f" / {cell(s['paper'])}" if s["paper"] else ""))
            lines.append(f"{row.label:{width}s} | " + " | ".join(parts))
    return "\n".join(lines)
