"""Headless trials posted to the server: each runs in a worker process, never a server thread.

A worker that dies mid-trial (killed, out of memory, a crash in native code) breaks Python's
process pool for every trial in it. The pool here is replaced at once: the trial that was
running in the dead worker is reported failed with the reason (its pid and exit code), the
trials that had not started yet go to the new pool, and the server serves on.
"""

from __future__ import annotations

import multiprocessing
import os
import queue
import signal
import threading
import time
from concurrent.futures import Future, ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from typing import Any

from grasplab.app.batch.trial import run_trial
from grasplab.app.batch.trialspec import TrialSpec

_started: Any = None  # in a worker: where it says which trial it starts


def _init_worker(started: Any) -> None:
    global _started
    _started = started


def run_trial_dict(job_id: int, spec: TrialSpec) -> dict[str, Any]:
    """Worker-process entry: one trial, its result as plain data."""
    if _started is not None:
        _started.put((job_id, os.getpid()))
    return run_trial(spec).to_dict()


@dataclass
class Job:
    id: int
    spec: TrialSpec
    submitted: float
    future: Future[dict[str, Any]] = field(repr=False)
    finished: float | None = None
    worker_pid: int | None = None  # set once a worker has started it
    error: str = ""  # why it failed, where the future does not say (its worker died)

    @property
    def status(self) -> str:
        if self.error:
            return "failed"
        f = self.future
        if f.cancelled():
            return "cancelled"
        if not f.done():
            return "running" if self.worker_pid is not None else "queued"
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
            e = self.future.exception() if self.future.done() else None
            d["error"] = self.error or f"{type(e).__name__}: {e}"
        return d


def stop_pool(pool: ProcessPoolExecutor) -> None:
    """Cancel a pool's queued work and stop its workers, also one mid-task (the executor has
    no public way to interrupt a running task)."""
    procs = list(getattr(pool, "_processes", {}).values())
    pool.shutdown(wait=False, cancel_futures=True)
    for p in procs:
        if p.is_alive():
            p.terminate()
    for p in procs:
        p.join(2.0)


def _exit_reason(code: int | None) -> str:
    if code is None:
        return "exit code unknown"
    if code < 0:
        try:
            return f"killed by {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


class TrialJobs:
    """A small pool of worker processes (spawned: the server process has threads) and the
    trials of this session.

    Args:
        workers: processes; trials beyond that wait in a queue.
    """

    MAX_QUEUED = 64

    def __init__(self, workers: int = 1) -> None:
        self._ctx = multiprocessing.get_context("spawn")
        self._workers = workers
        self._started = self._ctx.Queue()
        self._lock = threading.RLock()
        self._pool = self._new_pool()
        self._procs: dict[int, Any] = {}  # every worker process seen, by pid
        self._jobs: dict[int, Job] = {}
        self._next = 1
        self.pools_replaced = 0
        self._closing = False

    def _new_pool(self) -> ProcessPoolExecutor:
        return ProcessPoolExecutor(
            self._workers,
            mp_context=self._ctx,
            initializer=_init_worker,
            initargs=(self._started,),
        )

    def _drain(self) -> None:
        """Note which trials the workers have started."""
        while True:
            try:
                job_id, pid = self._started.get_nowait()
            except (queue.Empty, OSError, ValueError):
                return
            job = self._jobs.get(job_id)
            if job is not None:
                job.worker_pid = pid

    def _run(self, job: Job) -> None:
        """Queue a job on the current pool (replacing a pool found broken)."""
        try:
            fut = self._pool.submit(run_trial_dict, job.id, job.spec)
        except BrokenProcessPool:
            self._replace_pool()
            fut = self._pool.submit(run_trial_dict, job.id, job.spec)
        self._procs.update(getattr(self._pool, "_processes", None) or {})
        job.future = fut
        fut.add_done_callback(lambda f: self._finished(job, f))

    def _replace_pool(self) -> None:
        old = self._pool
        self._pool = self._new_pool()
        self.pools_replaced += 1
        old.shutdown(wait=False)  # its trials fail with BrokenProcessPool and come back here

    def _finished(self, job: Job, fut: Future[dict[str, Any]]) -> None:
        if fut.cancelled() or not isinstance(fut.exception(), BrokenProcessPool):
            job.finished = time.time()
            return
        with self._lock:
            if fut is not job.future:
                return
            if self._closing:  # the workers were stopped with the server
                job.error = "worker: the server stopped before this trial finished"
                job.finished = time.time()
                return
            self._drain()
            if getattr(self._pool, "_broken", False):  # the first of its trials to hear
                self._replace_pool()
            if job.worker_pid is None:  # it never started: run it on the new pool
                self._run(job)
                return
            proc = self._procs.get(job.worker_pid)
            code = proc.exitcode if proc is not None else None
            if proc is not None and code is None:
                proc.join(1.0)
                code = proc.exitcode
            job.error = (
                f"worker: the process running this trial (pid {job.worker_pid}) died, "
                f"{_exit_reason(code)}; the pool was replaced, resubmit the trial to retry"
            )
            job.finished = time.time()

    def submit(self, spec: TrialSpec) -> Job:
        """Validate (raising ParamError) and queue a trial."""
        spec.validate()
        with self._lock:
            waiting = sum(j.status in ("queued", "running") for j in self._jobs.values())
            if waiting >= self.MAX_QUEUED:
                raise OverflowError(f"trials: {waiting} are waiting; at most {self.MAX_QUEUED}")
            job_id = self._next
            self._next += 1
            job = Job(job_id, spec, time.time(), Future())
            self._jobs[job_id] = job
            self._run(job)
        return job

    def get(self, job_id: int) -> Job:
        with self._lock:
            self._drain()
            if job_id not in self._jobs:
                known = ", ".join(str(i) for i in self._jobs) or "none yet"
                raise KeyError(f"trial {job_id}: not found; known ids: {known}")
            return self._jobs[job_id]

    def list(self) -> list[Job]:
        with self._lock:
            self._drain()
            return list(self._jobs.values())

    def shutdown(self) -> None:
        """Cancel queued trials and stop the workers, also one that is mid-trial."""
        with self._lock:
            self._closing = True
            pool = self._pool
        stop_pool(pool)
        self._started.close()
