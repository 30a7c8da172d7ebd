"""The lab's worker pool (app.batch.pool) with real spawned processes: lanes take turns, a
worker that dies fails its task alone and is replaced, stopping ends a task mid-run."""

from __future__ import annotations

import os
import signal
import time
from collections.abc import Iterator
from concurrent.futures import CancelledError

import pytest

from grasplab.app.batch.pool import WorkerDied, WorkerPool
from grasplab.core.params import ParamError


def nap(s: float, tag: str) -> tuple[str, float, int]:
    """In a worker: sleep, then say which task this was, when it ended and where it ran."""
    time.sleep(s)
    return tag, time.monotonic(), os.getpid()


def die() -> None:
    os.kill(os.getpid(), signal.SIGKILL)


def refuse() -> None:
    raise ParamError("speed: 9 is out of range")


@pytest.fixture
def pool() -> Iterator[WorkerPool]:
    p = WorkerPool(1)
    try:
        yield p
    finally:
        p.shutdown()


def test_a_task_posted_behind_a_long_queue_runs_after_one_task_not_all(pool: WorkerPool) -> None:
    """One worker, an experiment's six tasks queued first: a trial posted next waits for the
    task under way only (the lanes take turns), not for the other five."""
    experiment, trial = pool.lane("experiment"), pool.lane("trial")
    queued = [experiment.submit(nap, 0.3, f"e{i}") for i in range(6)]
    posted = trial.submit(nap, 0.0, "t")
    order = sorted([f.result(timeout=60) for f in [*queued, posted]], key=lambda r: r[1])
    assert [tag for tag, _, _ in order].index("t") == 1
    assert len({pid for _, _, pid in order}) == 1  # one worker process ran them all


def test_a_worker_that_dies_fails_its_task_with_the_reason_and_the_next_task_runs(
    pool: WorkerPool,
) -> None:
    lane = pool.lane("trial")
    first = lane.submit(nap, 0.0, "before")
    pid = first.result(timeout=60)[2]
    dead, after = lane.submit(die), lane.submit(nap, 0.0, "after")
    with pytest.raises(WorkerDied) as e:
        dead.result(timeout=60)
    assert (e.value.pid, e.value.reason, e.value.stopped) == (pid, "killed by SIGKILL", False)
    assert dead.worker_pid == pid
    tag, _, new_pid = after.result(timeout=60)
    assert tag == "after" and new_pid != pid and pool.pids() == [new_pid]


def test_a_task_that_raises_fails_with_its_own_error_and_the_worker_stays(pool: WorkerPool) -> None:
    lane = pool.lane("trial")
    with pytest.raises(ParamError, match="speed: 9 is out of range"):
        lane.submit(refuse).result(timeout=60)
    pid = lane.submit(nap, 0.0, "x").result(timeout=60)[2]
    assert pool.pids() == [pid]


def test_map_runs_in_the_workers_in_order() -> None:
    pool = WorkerPool(2)
    try:
        tags = [tag for tag, _, _ in pool.lane("learning").map(nap, [0.2, 0.0, 0.1], "abc")]
        assert tags == ["a", "b", "c"]
        assert len(pool.pids()) == 2
    finally:
        pool.shutdown()


def test_stopping_ends_a_task_mid_run_and_cancels_the_queued() -> None:
    pool = WorkerPool(1)
    lane = pool.lane("trial")
    running, queued = lane.submit(nap, 60.0, "long"), lane.submit(nap, 0.0, "next")
    deadline = time.monotonic() + 60
    while not running.running():
        assert time.monotonic() < deadline, "the task never started"
        time.sleep(0.05)
    pid = running.worker_pid
    t0 = time.monotonic()
    pool.shutdown()
    assert time.monotonic() - t0 < 10.0
    with pytest.raises(WorkerDied) as e:
        running.result(timeout=10)
    assert e.value.stopped and e.value.pid == pid
    with pytest.raises(CancelledError):
        queued.result(timeout=1)
    assert pool.pids() == []
    with pytest.raises(RuntimeError, match="the pool is stopped"):
        lane.submit(nap, 0.0, "late")
