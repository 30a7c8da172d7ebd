"""Headless trials posted to the server: each runs in one of the lab's worker processes
(app.batch.pool), never a server thread.

A worker that dies mid-trial (killed, out of memory, a crash in native code) fails that trial
with the reason (its pid and exit code); a new worker takes its place, the trials that had
not started yet run on, and the server serves on.
"""

from __future__ import annotations

import threading
import time
from concurrent.futures import Future
from dataclasses import dataclass, field
from typing import Any

from grasplab.app.batch.pool import TaskFuture, WorkerDied, WorkerPool
from grasplab.app.batch.trial import run_trial
from grasplab.app.batch.trialspec import TrialSpec


def run_trial_dict(spec: TrialSpec) -> dict[str, Any]:
    """Worker-process entry: one trial, its result as plain data."""
    return run_trial(spec).to_dict()


@dataclass
class Job:
    """One posted trial: its spec and the future of its run in a worker."""

    id: int
    spec: TrialSpec
    submitted: float
    future: Future[dict[str, Any]] = field(repr=False)
    finished: float | None = None

    @property
    def worker_pid(self) -> int | None:
        """The worker process running (or that ran) it; None while queued."""
        return self.future.worker_pid if isinstance(self.future, TaskFuture) else None

    @property
    def status(self) -> str:
        f = self.future
        if f.cancelled():
            return "cancelled"
        if not f.done():
            return "running" if f.running() else "queued"
        return "failed" if f.exception() is not None else "done"

    def to_dict(self) -> dict[str, Any]:
        status = self.status
        d: dict[str, Any] = {"id": self.id, "status": status, "submitted": self.submitted}
        d["finished"] = self.finished
        d["worker_pid"] = self.worker_pid
        d["spec"] = {"object": self.spec.object, "grasp": self.spec.grasp}
        d["spec"].update(
            controller=self.spec.law,
            preset=self.spec.preset,
            slip=self.spec.slip,
            pushes=self.spec.pushes,
            speed_mps=self.spec.speed_mps,
            seed=self.spec.seed,
        )
        if status == "done":
            d["result"] = self.future.result()
            d["outcome"] = d["result"]["outcome"]
        elif status == "failed":
            d["outcome"] = "failed"
            d["error"] = _failure(self.future.exception())
        return d


def _failure(e: BaseException | None) -> str:
    if isinstance(e, WorkerDied) and e.stopped:
        return "worker: the server stopped before this trial finished"
    if isinstance(e, WorkerDied):
        return (
            f"worker: the process running this trial (pid {e.pid}) died, {e.reason}; "
            "a new worker took its place, resubmit the trial to retry"
        )
    return f"{type(e).__name__}: {e}"


class TrialJobs:
    """The trials of this session, run in the lab's worker pool (its "trial" lane).

    Args:
        pool: the lab's workers; trials beyond them wait in a queue.
    """

    MAX_QUEUED = 64

    def __init__(self, pool: WorkerPool) -> None:
        self._lane = pool.lane("trial")
        self._lock = threading.Lock()
        self._jobs: dict[int, Job] = {}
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
            job = Job(job_id, spec, time.time(), self._lane.submit(run_trial_dict, spec))
            self._jobs[job_id] = job
        job.future.add_done_callback(lambda _: setattr(job, "finished", time.time()))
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
        """Cancel the queued trials (the pool's owner stops the workers, also one that is
        mid-trial)."""
        with self._lock:
            jobs = list(self._jobs.values())
        for job in jobs:
            job.future.cancel()
