"""Long jobs started from the live lab (learning runs, experiments): queued, run one at a
time in a thread of their own that hands the heavy work to the lab's worker processes
(app.batch.pool, a lane per kind of job), so the engine thread never waits on them. A job
that raises is `failed` with its reason; the lab goes on."""

from __future__ import annotations

import threading
import time
from concurrent.futures import Executor
from dataclasses import dataclass, field
from typing import Generic, TypeVar

from grasplab.app.batch.pool import Lane, WorkerPool

STATUSES = ("queued", "running", "done", "failed", "cancelled")


@dataclass
class Job:
    """What every background job has: its id, status, times, error and a cancel flag."""

    id: int
    submitted: float
    status: str = "queued"  # one of STATUSES
    error: str = ""
    finished: float | None = None
    cancel: threading.Event = field(default_factory=threading.Event, repr=False)


J = TypeVar("J", bound=Job)


class BackgroundJobs(Generic[J]):
    """A queue of jobs of one kind, their tasks in the pool's lane named `kind`; subclasses
    say how one runs (`run_job`)."""

    kind = "job"  # for messages: "learning job 3: not found"

    def __init__(self, pool: WorkerPool) -> None:
        self.workers = pool.workers
        self.lane: Lane = pool.lane(self.kind)  # where its tasks run
        self._jobs: dict[int, J] = {}
        self._lock = threading.Lock()
        self._next = 1
        self._queue: list[J] = []
        self._thread: threading.Thread | None = None
        self._closing = False

    def next_id(self) -> int:
        with self._lock:
            n = self._next
            self._next += 1
            return n

    def enqueue(self, job: J) -> J:
        with self._lock:
            self._jobs[job.id] = job
            self._queue.append(job)
            if self._thread is None or not self._thread.is_alive():
                self._thread = threading.Thread(target=self._work, daemon=True)
                self._thread.start()
        return job

    def run_job(self, job: J, pool: Executor) -> None:
        raise NotImplementedError

    def _work(self) -> None:
        while True:
            with self._lock:
                if not self._queue or self._closing:
                    return
                job = self._queue.pop(0)
            if job.cancel.is_set():  # cancelled while queued
                job.status, job.finished = "cancelled", time.time()
                continue
            job.status = "running"
            try:
                self.run_job(job, self.lane)
                job.status = "cancelled" if job.cancel.is_set() else "done"
            except Exception as e:  # reported with the job; the lab goes on
                job.status = "cancelled" if job.cancel.is_set() else "failed"
                job.error = f"{type(e).__name__}: {e}"
            job.finished = time.time()

    def get(self, job_id: int) -> J:
        with self._lock:
            if job_id not in self._jobs:
                known = ", ".join(str(i) for i in self._jobs) or "none yet"
                raise KeyError(f"{self.kind} {job_id}: not found; known ids: {known}")
            return self._jobs[job_id]

    def list(self) -> list[J]:
        with self._lock:
            return list(self._jobs.values())

    def shutdown(self) -> None:
        """Cancel every job (the pool's owner stops the workers, also those mid-task)."""
        with self._lock:
            self._closing = True
            for job in self._jobs.values():
                job.cancel.set()
