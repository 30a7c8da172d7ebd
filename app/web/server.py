"""`grasplab serve`: the engine thread, the viser viewer and FastAPI under uvicorn, in one
process; Ctrl-C stops all three and frees both ports."""

from __future__ import annotations

import ipaddress
import logging
import os
import signal
import sys
from dataclasses import dataclass
from pathlib import Path

import uvicorn

from grasplab.app.batch.compare import ComparisonJobs
from grasplab.app.batch.jobs import TrialJobs
from grasplab.app.batch.learning_jobs import LearningJobs
from grasplab.app.batch.pool import WorkerPool
from grasplab.app.experiments.jobs import ExperimentJobs
from grasplab.app.live.engine import Engine
from grasplab.app.viewer.scene import Viewer
from grasplab.app.web.api import create_app

TOKEN_ENV = "GRASPLAB_TOKEN"
log = logging.getLogger("grasplab")


def _sigterm_as_interrupt(signum: int, frame: object) -> None:
    raise KeyboardInterrupt


def is_loopback(host: str) -> bool:
    if host == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


@dataclass
class Lab:
    """Everything `grasplab serve` runs, started and stopped together."""

    engine: Engine
    viewer: Viewer
    jobs: TrialJobs
    server: uvicorn.Server
    learning: LearningJobs
    experiments: ExperimentJobs
    pool: WorkerPool  # the worker processes every kind of job shares
    comparisons: ComparisonJobs | None = None

    def stop(self) -> None:
        self.viewer.stop()
        self.engine.stop()
        self.jobs.shutdown()
        self.learning.shutdown()
        self.experiments.shutdown()
        if self.comparisons is not None:
            self.comparisons.shutdown()
        self.pool.shutdown()


def build_lab(
    host: str = "127.0.0.1",
    port: int = 8000,
    viser_port: int = 8080,
    token: str | None = None,
    workers: int = 1,
    object_name: str = "cup",
    grasp: str = "tri",
    pose_model: str | None = None,
    results: Path | None = None,
) -> Lab:
    """Start the engine and the viewer; the API server is configured, not yet running. The
    engine starts last: what is set up before it (worker processes, the viewer's scene)
    costs it no ticks; it prepares (kernels, "preparing" in /api/state) while the API
    starts, and its clock starts once prepared."""
    engine = Engine(object_name, grasp, pose_model=pose_model)
    pool = WorkerPool(workers)
    jobs = TrialJobs(pool)
    learning = LearningJobs(pool)
    experiments = ExperimentJobs(pool, results)
    comparisons = ComparisonJobs(pool)
    export = pool.lane("export")  # recordings made into MCAP (app.export)
    viewer = Viewer(
        engine,
        host=host,
        port=viser_port,
        token=token,
        learning=learning,
        export=export,
        comparisons=comparisons,
    )
    viewer.start()
    app = create_app(
        engine,
        jobs,
        learning,
        experiments,
        comparisons,
        token=token,
        viser_port=viewer.port,
        export=export,
    )
    config = uvicorn.Config(app, host=host, port=port, log_level="warning", ws="websockets-sansio")
    engine.start(wait=False)
    server = uvicorn.Server(config)
    return Lab(engine, viewer, jobs, server, learning, experiments, pool, comparisons)


def serve(
    host: str = "127.0.0.1",
    port: int = 8000,
    viser_port: int = 8080,
    token: str | None = None,
    workers: int = 1,
    pose_model: str | None = None,
    results: str | None = None,
) -> int:
    token = token or os.environ.get(TOKEN_ENV) or None
    if not is_loopback(host):
        print(
            f"grasplab: WARNING: serving on {host}, reachable from other machines"
            + ("" if token else f"; anyone can change the lab (set --token or {TOKEN_ENV})"),
            file=sys.stderr,
        )
    # Hand the GIL over every 1 ms instead of 5: the engine thread then waits less behind
    # the API and viewer threads (tick lag, grasplab bench --live).
    sys.setswitchinterval(0.001)
    lab = build_lab(
        host,
        port,
        viser_port,
        token,
        workers,
        pose_model=pose_model,
        results=Path(results) if results else None,
    )
    # The engine collects and freezes what was built so far before its clock starts
    # (Engine.start): a full pass here could fall after it and stall the ticks.
    shown = "127.0.0.1" if host in ("0.0.0.0", "::") else host
    print(f"grasplab: dashboard  http://{shown}:{port}/   (API docs http://{shown}:{port}/docs)")
    print(f"grasplab: viser      http://{shown}:{lab.viewer.port}/")
    print(f"grasplab: experiments run here go to {lab.experiments.folder}")
    if token:
        print("grasplab: state-changing requests need the token")
    sys.stdout.flush()
    # uvicorn shuts down on SIGINT or SIGTERM, then raises the signal again once it has
    # restored the handlers found here: make SIGTERM end like Ctrl-C, so that the engine,
    # the viewer and the trial workers are stopped too.
    signal.signal(signal.SIGTERM, _sigterm_as_interrupt)
    try:
        lab.server.run()
    except KeyboardInterrupt:
        pass
    finally:
        lab.stop()
    print("grasplab: stopped")
    return 0
