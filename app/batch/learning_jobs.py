"""Learning runs started from the live lab: each in a thread of its own that hands its
rollouts to worker processes, so the engine thread never waits on them."""

from __future__ import annotations

import multiprocessing
import threading
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from typing import Any

from grasplab.app.batch.jobs import stop_pool
from grasplab.app.batch.learning import LearningRun, learn
from grasplab.controllers.cpg import CPG_PRESETS, NAMES
from grasplab.controllers.spec import choice, integer, params_dict, replace_params
from grasplab.sim.objects import GRASPS, OBJECTS


@dataclass(frozen=True)
class LearningSpec:
    """A learning run started from the lab (seed 000: M = 50 periods of K = 8 rollouts)."""

    object: str = choice("cylinder80", tuple(OBJECTS), doc="the object to learn a grasp of")
    grasp: str = choice("tri", GRASPS, doc="the grasp")
    init: str = choice(
        "zero",
        ("zero", *CPG_PRESETS),
        doc="the initial mean: zero (learning from zero) or a Table 5 preset",
    )
    periods: int = integer(50, lo=1, hi=200, unit="periods", doc="M, periods of learning")
    rollouts: int = integer(8, lo=2, hi=64, unit="rollouts", doc="K, rollouts per period")
    seed: int = integer(0, lo=0, hi=2**31 - 1, unit="", doc="seeds the exploration")

    def validate(self) -> None:
        replace_params(LearningSpec(), params_dict(self))


@dataclass
class LearningJob:
    id: int
    spec: LearningSpec
    submitted: float
    status: str = "queued"  # queued, running, done, failed, cancelled
    costs: list[float] = field(default_factory=list)
    run: LearningRun | None = None
    error: str = ""
    finished: float | None = None
    cancel: threading.Event = field(default_factory=threading.Event, repr=False)

    def to_dict(self) -> dict[str, Any]:
        d: dict[str, Any] = {
            "id": self.id,
            "status": self.status,
            "spec": dict(self.spec.__dict__),
            "submitted": self.submitted,
            "finished": self.finished,
            "periods_done": len(self.costs),
            "progress": len(self.costs) / self.spec.periods,
            "costs": list(self.costs),
        }
        if self.run is not None:
            d["best_cost"] = self.run.best_cost
            d["mean_cost"] = self.run.mean_cost
            d["params"] = dict(zip(NAMES, self.run.mu, strict=True))
        if self.error:
            d["error"] = self.error
        return d


class LearningJobs:
    """The lab's learning runs, one at a time, rollouts in `workers` processes."""

    def __init__(self, workers: int = 1) -> None:
        self._workers = workers
        self._jobs: dict[int, LearningJob] = {}
        self._lock = threading.Lock()
        self._next = 1
        self._pool: ProcessPoolExecutor | None = None
        self._queue: list[LearningJob] = []
        self._thread: threading.Thread | None = None
        self._closing = False

    def submit(self, spec: LearningSpec) -> LearningJob:
        spec.validate()
        with self._lock:
            job = LearningJob(self._next, spec, time.time())
            self._next += 1
            self._jobs[job.id] = job
            self._queue.append(job)
            if self._thread is None or not self._thread.is_alive():
                self._thread = threading.Thread(target=self._work, daemon=True)
                self._thread.start()
        return job

    def _work(self) -> None:
        while True:
            with self._lock:
                if not self._queue or self._closing:
                    return
                job = self._queue.pop(0)
                if self._pool is None:
                    ctx = multiprocessing.get_context("spawn")
                    self._pool = ProcessPoolExecutor(self._workers, mp_context=ctx)
                pool = self._pool
            job.status = "running"

            def on_period(_: int, cost: float, job: LearningJob = job) -> None:
                job.costs.append(cost)

            try:
                s = job.spec
                job.run = learn(
                    s.object,
                    s.grasp,
                    init=s.init,
                    periods=s.periods,
                    rollouts=s.rollouts,
                    seed=s.seed,
                    executor=pool,
                    on_period=on_period,
                    stop=job.cancel.is_set,
                )
                job.status = "cancelled" if job.cancel.is_set() else "done"
            except Exception as e:  # reported with the job; the lab goes on
                job.status, job.error = "failed", f"{type(e).__name__}: {e}"
            job.finished = time.time()

    def get(self, job_id: int) -> LearningJob:
        with self._lock:
            if job_id not in self._jobs:
                known = ", ".join(str(i) for i in self._jobs) or "none yet"
                raise KeyError(f"learning job {job_id}: not found; known ids: {known}")
            return self._jobs[job_id]

    def list(self) -> list[LearningJob]:
        with self._lock:
            return list(self._jobs.values())

    def shutdown(self) -> None:
        with self._lock:
            self._closing = True
            for job in self._jobs.values():
                job.cancel.set()
            pool = self._pool
        if pool is not None:
            stop_pool(pool)
