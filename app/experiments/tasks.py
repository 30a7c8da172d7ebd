"""What one run of an experiment is and how a worker runs it: the task, its cache key and
`execute` (in a worker process or a Ray task).

The key hashes the spec and the lab's *trial code* (`version`): the simulation, the laws,
the batch trial and learning code, the per-trial values and this module, with their data
(the shipped plans, the presets). The runner's aggregation, the statistics, the reports and
the catalogue's paper values are not in it: a new test or report re-reads the cached trials
instead of running them again (a change to a catalogue entry's trial settings changes the
specs, and so the keys, by itself).
"""

from __future__ import annotations

import dataclasses
import functools
import hashlib
import json
import math
import time
import traceback
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from grasplab.app.batch.learning_jobs import learn_spec
from grasplab.app.batch.learningspec import LearningSpec
from grasplab.app.batch.pose_learning import train
from grasplab.app.batch.trial import TrialSpec, run_trial
from grasplab.app.experiments.cells import PosesSpec
from grasplab.app.experiments.values import series_values

# What a trial's result depends on, relative to the package root.
TRIAL_CODE: tuple[str, ...] = ("core", "sim", "controllers", "app/batch", "app/rig")
TRIAL_CODE += ("app/experiments/values.py", "app/experiments/series.py", "app/experiments/tasks.py")
_CODE_SUFFIXES = (".py", ".toml", ".json")


@functools.cache
def version() -> str:
    """The lab's version and a hash of its trial code and data (TRIAL_CODE): the cache
    key's part that a change to the simulation or a law changes, version bump or not."""
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as pkg_version

    try:
        v = pkg_version("grasplab")
    except PackageNotFoundError:  # a checkout used in place without an install
        v = "0"
    root = Path(__file__).resolve().parents[2]  # the package root (app/, sim/, ...)
    h = hashlib.sha256()
    for part in TRIAL_CODE:
        top = root / part
        paths = [top] if top.is_file() else sorted(top.rglob("*"))
        for path in paths:
            if path.suffix in _CODE_SUFFIXES and "__pycache__" not in path.parts:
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
            seeds = tuple(range(spec.seeds))
            summary = train(task.out, seeds=seeds, start_grasp=spec.start_grasp, workers=1)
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
