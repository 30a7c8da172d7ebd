"""Shared fixtures: a real `grasplab serve` process on free loopback ports."""

from __future__ import annotations

import os
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from dataclasses import dataclass

import httpx
import pytest

from grasplab.app.rig import Rig
from grasplab.client import Lab


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


@dataclass
class Served:
    url: str
    viser_url: str
    proc: subprocess.Popen[str]
    token: str | None
    log_path: str

    def client(self, token: str | None = None) -> httpx.Client:
        headers = {"Authorization": f"Bearer {token}"} if token else {}
        return httpx.Client(base_url=self.url, timeout=30.0, headers=headers)


def start_server(token: str | None = None) -> Served:
    port, viser_port = free_port(), free_port()
    cmd = [sys.executable, "-m", "grasplab.app.cli", "serve", "--port", str(port)]
    cmd += ["--viser-port", str(viser_port)]
    if token:
        cmd += ["--token", token]
    env = dict(os.environ, GRASPLAB_TOKEN="")
    # Output to a file, not a pipe: nobody reads a pipe while the tests run, and a full
    # one would block the server.
    log = tempfile.NamedTemporaryFile("w+", prefix="grasplab-", suffix=".log", delete=False)  # noqa: SIM115
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, text=True, env=env)
    url = f"http://127.0.0.1:{port}"
    # Served once the engine's clock runs: on a fresh cache it first compiles the kernels
    # (20-30 s on this 2-core machine, /api/state's run.state "preparing" meanwhile).
    deadline = time.monotonic() + 120.0
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise RuntimeError(f"grasplab serve exited with {proc.returncode}:\n{_read(log.name)}")
        try:
            r = httpx.get(f"{url}/api/state", timeout=1.0)
            state = r.json() if r.status_code == 200 else {}
            if state.get("run", {}).get("state") == "running" and state["time_s"] > 0.1:
                return Served(url, f"http://127.0.0.1:{viser_port}", proc, token, log.name)
        except httpx.HTTPError:
            pass
        time.sleep(0.2)
    proc.kill()
    raise RuntimeError(f"grasplab serve's engine did not run within 120 s:\n{_read(log.name)}")


def stop_server(s: Served) -> str:
    """Ctrl-C, as a user would; returns what the server printed."""
    import signal

    s.proc.send_signal(signal.SIGINT)
    try:
        s.proc.wait(timeout=20.0)
    except subprocess.TimeoutExpired:
        s.proc.kill()
        s.proc.wait()
        raise AssertionError(
            f"grasplab serve did not stop on Ctrl-C:\n{_read(s.log_path)}"
        ) from None
    return _read(s.log_path)


def _read(path: str) -> str:
    with open(path) as fh:
        return fh.read()


@pytest.fixture(scope="session")
def server() -> Iterator[Served]:
    s = start_server()
    try:
        yield s
    finally:
        if s.proc.poll() is None:
            stop_server(s)


@pytest.fixture
def lab(server: Served) -> Iterator[Lab]:
    """A client on the shared server, with the lab back at its defaults before each test."""
    with Lab(server.url) as c:
        c.set_run(paused=False, speed=1.0)
        c.set_controller("parallel")
        c.replace_params()
        c.set_slip(True)
        c.set_slip_params(**{i["name"]: i["default"] for i in c.slip()["spec"]})
        c.set_grip(default=True)
        if c.references()["source"] != "planner":
            c.set_references("planner")
        scene = c.scene()
        if (scene["object"], scene["grasp"]) != ("cup", "tri"):
            c.set_scene("cup", "tri")
        yield c


def wait_for(c: Lab, pred: object, timeout: float = 10.0) -> dict:
    deadline = time.monotonic() + timeout
    while True:
        s = c.state()
        if pred(s):  # type: ignore[operator]
            return s
        if time.monotonic() > deadline:
            raise AssertionError(f"state never matched; last: {s}")
        time.sleep(0.05)


def assert_not_crushed(rig: Rig) -> None:
    """The hold left the object whole: a giving wall (the cup) pressed in less than its
    crush deflection, a rigid object (the egg) under its crush force."""
    o, m = rig.world.cfg.obj, rig.recorder.m
    if o.wall is not None:
        assert 0.0 < m.peak_wall_deflection_m < o.wall.crush_deflection_m
    else:
        assert o.crush_force_n is not None and m.peak_force_n < o.crush_force_n
