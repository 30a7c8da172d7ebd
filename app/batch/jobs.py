"""Headless trials posted to the server: each runs in a worker process, never a server thread."""

from __future__ import annotations

import multiprocessing
import threading
import time
from concurrent.futures import Future, ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

from grasplab.app.batch.trial import TrialSpec, run_trial


def run_trial_dict(spec: TrialSpec) -> dict[str, Any]:
    """Worker-process entry: one trial, its result as plain data."""
    return run_trial(spec).to_dict()


@dataclass
class Job:
    id: int
    spec: TrialSpec
    submitted: float
    future: Future[dict[str, Any]] = field(repr=False)
    finished: float | None = None

    @property
    def status(self) -> str:
        f = self.future
        if f.cancelled():
            return "cancelled"
        if not f.done():
            return "running" if f.running() else "queued"
        return "failed" if f.exception() is not None else "done"

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {"id": self.id, "status": self.status, "submitted": self.submitted}
        d["finished"] = self.finished
        d["spec"] = {"object": self.spec.object, "grasp": self.spec.grasp}
        d["spec"].update(
            controller=self.spec.law,
            preset=self.spec.preset,
            slip=self.spec.slip,
            pushes=self.spec.pushes,
            speed_mps=self.spec.speed_mps,
            seed=self.spec.seed,
        )
        if self.status == "done":
            d["result"] = self.future.result()
            d["outcome"] = d["result"]["outcome"]
        elif self.status == "failed":
            d["outcome"] = "failed"
            d["error"] = f"{type(self.future.exception()).__name__}: {self.future.exception()}"
        return d


class TrialJobs:
    """A small pool of worker processes (spawned: the server process has threads) and the
    trials of this session.

    Args:
        workers: processes; trials beyond that wait in a queue.
    """

    MAX_QUEUED = 64

    def __init__(self, workers: int = 1) -> None:
        self._pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("spawn"))
        self._jobs: dict[int, Job] = {}
        self._lock = threading.Lock()
        self._next = 1

    def submit(self, spec: TrialSpec) -> Job:
        """Validate (raising ParamError) and queue a trial."""
        spec.validate()
        with self._lock:
            waiting = sum(j.status in ("queued", "running") for j in self._jobs.values())
            if waiting >= self.MAX_QUEUED:
                raise OverflowError(f"trials: {waiting} are waiting; at most {self.MAX_QUEUED}")
            job_id = self._next
            self._next += 1
            fut = self._pool.submit(run_trial_dict, spec)
            job = Job(job_id, spec, time.time(), fut)
            self._jobs[job_id] = job

        def finished(_: Future[dict[str, Any]]) -> None:
            job.finished = time.time()

        fut.add_done_callback(finished)
        return job

    def get(self, job_id: int) -> Job:
        with self._lock:
            if job_id not in self._jobs:
                known = ", ".join(str(i) for i in self._jobs) or "none yet"
                raise KeyError(f"trial {job_id}: not found; known ids: {known}")
            return self._jobs[job_id]

    def list(self) -> list[Job]:
        with self._lock:
            return list(self._jobs.values())

    def shutdown(self) -> None:
        """Cancel queued trials and stop the workers, also one that is mid-trial (the
        executor has no public way to interrupt a running task)."""
        procs = list(getattr(self._pool, "_processes", {}).values())
        self._pool.shutdown(wait=False, cancel_futures=True)
        for p in procs:
            if p.is_alive():
                p.terminate()
        for p in procs:
            p.join(2.0)
