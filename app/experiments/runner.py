"""Run a declared experiment (app.experiments.spec): its trials in worker processes or as Ray
tasks, each finished trial cached in the output folder by a hash of its spec
(app.experiments.cache), then the aggregates, `results.json`, `trials.csv` and `report.html`
(app.experiments.report).

The cache key is the trial's full spec and the lab's version: an interrupted run resumes
where it stopped (`resume`), a re-run with one changed setting runs only the trials it
changes, and a new version of the lab runs everything again. The same seeds give the same
results whatever the backend or the number of workers (a trial is a deterministic function
of its spec); only the wall-clock figures differ.
"""

from __future__ import annotations

import dataclasses
import json
import time
from collections.abc import Callable
from concurrent.futures import Executor
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from grasplab.app.batch.learningspec import LearningSpec
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.experiments import BACKENDS
from grasplab.app.experiments.backends import run_tasks
from grasplab.app.experiments.cache import Cache, write_atomic
from grasplab.app.experiments.cells import LEARNED, CellJob, PosesSpec
from grasplab.app.experiments.claims import Scan
from grasplab.app.experiments.experiment import Experiment, check_scan, scanned
from grasplab.app.experiments.legacy import table3_rows
from grasplab.app.experiments.report import write_report
from grasplab.app.experiments.results import add_scans, aggregate
from grasplab.app.experiments.tasks import Task, trial_key
from grasplab.app.experiments.text import format_results, format_scans
from grasplab.app.experiments.trials import read_trials_csv, write_trials_csv
from grasplab.app.experiments.values import FAILURES
from grasplab.core.params import ParamError

# The CLI reads these as runner.NAME (app/cli/experiment.py, app/cli/identify.py): reachable here
# so that its code is unchanged; they live in text, legacy and trials.
__all__ = ["Progress", "format_results", "format_scans", "read_trials_csv", "run", "table3_rows"]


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
    write_atomic(out / "results.json", json.dumps(results, indent=1))
    write_trials_csv(out / "trials.csv", exp, jobs, tasks, entries)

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


def _count(progress: Progress, entries: dict[str, dict[str, Any]]) -> None:
    progress.done = len(entries)
    progress.failed = sum(e["result"]["outcome"] in FAILURES for e in entries.values())
