"""An experiment's output folder as a cache of finished runs, by their keys
(app.experiments.tasks): the trials' entries, their traces and the learned files."""

from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

import numpy as np

from grasplab.app.batch.learningspec import LearningSpec
from grasplab.app.experiments.cells import PosesSpec
from grasplab.app.experiments.tasks import Task, spec_dict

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
        write_atomic(self.trials / f"{entry['key']}.json", json.dumps(entry))
        self.restore_learned(entry)

    def restore_learned(self, entry: dict[str, Any]) -> None:
        """A learning run's file, for the runs that read it (written when missing)."""
        if "costs" not in entry["result"] or self.learned_file(entry["key"]).is_file():
            return
        self.learned.mkdir(parents=True, exist_ok=True)
        run = {k: v for k, v in entry["result"].items() if k != "outcome"}
        write_atomic(self.learned_file(entry["key"]), json.dumps(run, indent=1))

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


def write_atomic(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name, suffix=".tmp")
    with os.fdopen(fd, "w") as fh:
        fh.write(text)
    os.replace(tmp, path)
