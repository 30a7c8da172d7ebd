"""Faults a long-running lab meets: a trial worker that dies mid-trial, and a telemetry client
that stops reading. Both against a real `grasplab serve` of their own."""

from __future__ import annotations

import base64
import json
import os
import signal
import socket
import time
from collections.abc import Iterator

import pytest

from grasplab.app.batch.bench_live import rss_mb
from grasplab.app.web.routes.telemetry import WS_SEND_TIMEOUT_S
from grasplab.client import Lab
from tests.conftest import Served, start_server, stop_server


@pytest.fixture
def own_server() -> Iterator[Served]:
    s = start_server()
    try:
        yield s
    finally:
        stop_server(s)


def _until(pred: object, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not pred():  # type: ignore[operator]
        assert time.monotonic() < deadline, what
        time.sleep(0.1)


@pytest.mark.slow
def test_a_killed_trial_worker_fails_its_trial_and_the_pool_serves_on(own_server: Served) -> None:
    with Lab(own_server.url) as lab:
        long = lab.submit_trial(controller="parallel", pushes=0, duration_s=60.0, seed=1)
        _until(
            lambda: lab.trial(long["id"])["status"] == "running",
            120.0,
            "the long trial never started",
        )
        pid = lab.trial(long["id"])["worker_pid"]
        assert isinstance(pid, int) and pid != own_server.proc.pid
        waiting = lab.submit_trial(controller="parallel", pushes=0, duration_s=1.3, seed=2)
        assert waiting["status"] == "queued"  # one worker, busy
        os.kill(pid, signal.SIGKILL)

        failed = lab.wait_trial(long["id"], timeout=60.0)
        assert failed["status"] == "failed" and failed["outcome"] == "failed"
        assert f"pid {pid}" in failed["error"] and "SIGKILL" in failed["error"]
        # The trial that had not started runs on the new worker, and so do new ones.
        assert lab.wait_trial(waiting["id"], timeout=120.0)["status"] == "done"
        after = lab.run_trial(controller="pd", pushes=0, duration_s=1.3, seed=3, timeout=120.0)
        assert after["status"] == "done" and after["worker_pid"] != pid
        # The live engine never noticed.
        t = lab.state()["time_s"]
        _until(lambda: lab.state()["time_s"] > t, 5.0, "the engine stopped")


def _stalled_websocket(port: int, path: str) -> socket.socket:
    """A telemetry client that completes the handshake and then never reads: a small
    receive buffer, so the server's writes back up at once."""
    s = socket.socket()
    s.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, 4096)
    s.connect(("127.0.0.1", port))
    key = base64.b64encode(os.urandom(16)).decode()
    s.sendall(
        (
            f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1:{port}\r\nUpgrade: websocket\r\n"
            f"Connection: Upgrade\r\nSec-WebSocket-Key: {key}\r\nSec-WebSocket-Version: 13\r\n\r\n"
        ).encode()
    )
    head = b""
    while b"\r\n\r\n" not in head:
        head += s.recv(1)
    assert head.startswith(b"HTTP/1.1 101"), head
    return s


@pytest.mark.slow
def test_a_telemetry_client_that_stops_reading_is_dropped_without_growing_memory(
    own_server: Served,
) -> None:
    port = int(own_server.url.rsplit(":", 1)[1])
    pid = own_server.proc.pid
    with Lab(own_server.url) as lab:
        _until(lambda: lab.state()["time_s"] > 2.0, 30.0, "the engine did not start")
        cols = len(lab.telemetry(max_rows=1).columns)
        hold_s = 3 * WS_SEND_TIMEOUT_S
        # The server's own growth over the same time, without the clients (its telemetry
        # rings fill their pages during the first minute), ...
        rss0 = rss_mb(pid)
        time.sleep(hold_s)
        rss1 = rss_mb(pid)
        # ... then with three clients that never read.
        stalled = [_stalled_websocket(port, "/api/telemetry/stream?every=1") for _ in range(3)]
        time.sleep(hold_s)
        rss2 = rss_mb(pid)
        extra = (rss2 - rss1) - (rss1 - rss0)
        # Every 2 kHz row as JSON is about 20 bytes a column: what the three streams would
        # have queued in the server had it buffered them for the whole wait.
        unbounded_mb = 3 * 2000 * cols * 20 * hold_s / 1e6
        assert extra < unbounded_mb / 4, (rss0, rss1, rss2, unbounded_mb)
        # The server gave up on them: reading now drains what the kernel held, then EOF.
        for s in stalled:
            s.settimeout(10.0)
            total = 0
            while chunk := s.recv(65536):
                total += len(chunk)
                assert total < 50e6, "the server kept streaming to a stalled client"
            s.close()
        # ... and a reading client still gets the stream.
        t = lab.state()["time_s"]
        _until(lambda: lab.state()["time_s"] > t, 5.0, "the engine stopped")
    from websockets.sync.client import connect

    with connect(f"ws://127.0.0.1:{port}/api/telemetry/stream?every=20", open_timeout=10) as ws:
        assert json.loads(ws.recv(timeout=10))["columns"][0] == "time_s"
        assert json.loads(ws.recv(timeout=10))["rows"]
