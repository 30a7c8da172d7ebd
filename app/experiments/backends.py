"""Where an experiment's runs execute (app.experiments.BACKENDS): in this process, a process
pool or the lab's worker pool (local), or as Ray tasks (ray). Each yields the runs' entries as
they finish, in any order."""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Iterator
from concurrent.futures import Executor, ProcessPoolExecutor, as_completed
from typing import Any

from grasplab.app.experiments import BACKENDS
from grasplab.app.experiments.tasks import Task, execute
from grasplab.core.params import ParamError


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
