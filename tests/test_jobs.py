"""The lab's jobs share one pool of --workers processes (app.batch.pool): against a real
`grasplab serve`, its worker processes counted from /proc while a trial and a learning run
are in flight, and a trial posted while an experiment runs finishes before the experiment."""

from __future__ import annotations

import time
from pathlib import Path

from grasplab.client import Lab
from tests.conftest import Served
from tests.test_experiments import SMALL


def worker_pids(pid: int) -> set[int]:
    """The spawned worker processes among a process's children (not multiprocessing's
    resource tracker)."""
    children: set[int] = set()
    for task in Path(f"/proc/{pid}/task").iterdir():
        children |= {int(c) for c in (task / "children").read_text().split()}
    workers = set()
    for c in children:
        try:
            cmdline = Path(f"/proc/{c}/cmdline").read_bytes()
        except FileNotFoundError:  # ended meanwhile
            continue
        if b"spawn_main" in cmdline:
            workers.add(c)
    return workers


def _until(pred: object, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not pred():  # type: ignore[operator]
        assert time.monotonic() < deadline, what
        time.sleep(0.1)


def test_trials_and_learning_run_in_the_one_pool_of_workers(server: Served) -> None:
    """The shared server runs --workers 1: one worker process, however many kinds of job
    are in flight (three pools had one each)."""
    with Lab(server.url) as lab:
        learning = lab.start_learning(object="cup", grasp="tri", periods=1, rollouts=2)
        trial = lab.submit_trial(controller="parallel", pushes=0, duration_s=1.3, seed=4)
        _until(
            lambda: lab.learning(learning["id"])["status"] == "running",
            120.0,
            "the learning run never started",
        )
        in_flight = {lab.trial(trial["id"])["status"], lab.learning(learning["id"])["status"]}
        pids = worker_pids(server.proc.pid)
        assert in_flight <= {"queued", "running"}, in_flight
        assert len(pids) == 1, pids
        done = lab.wait_trial(trial["id"], timeout=120.0)
        assert done["status"] == "done" and done["worker_pid"] in pids
        assert lab.wait_learning(learning["id"], timeout=300.0)["status"] == "done"
        assert worker_pids(server.proc.pid) == pids  # the same process served both


def test_a_trial_posted_while_an_experiment_runs_is_not_kept_waiting_for_it(
    server: Served,
) -> None:
    """One worker, an experiment of 20 trials under way: the posted trial waits for the
    experiment's trial under way, not for the other 19."""
    with Lab(server.url) as lab:
        exp = lab.start_experiment(spec={**SMALL, "seeds": 10})
        try:
            _until(
                lambda: lab.experiment(exp["id"])["done"] >= 1,
                180.0,
                "the experiment never ran a trial",
            )
            trial = lab.run_trial(controller="pd", pushes=0, duration_s=1.3, seed=5, timeout=120.0)
            assert trial["status"] == "done"
            progress = lab.experiment(exp["id"])
            assert progress["status"] == "running" and progress["done"] < 20, progress
        finally:
            lab.cancel_experiment(exp["id"])
        _until(
            lambda: lab.experiment(exp["id"])["status"] == "cancelled",
            120.0,
            "the experiment did not stop",
        )
