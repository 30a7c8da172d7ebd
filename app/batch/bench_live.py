"""`grasplab bench --live`: the live lab under load, measured from the outside.

A real `grasplab serve` on free loopback ports, two viewer clients speaking viser's websocket
protocol (they count the pose frames that reach them), and an API client at a steady request
rate. All traffic goes to 127.0.0.1 and is bounded by the duration.
"""

from __future__ import annotations

import multiprocessing
import os
import socket
import subprocess
import sys
import tempfile
import threading
import time
from typing import Any

import httpx
import msgspec
import numpy as np
import viser
import zstandard
from websockets.sync.client import connect

# A pose frame: one websocket frame carrying scene motion (body poses only go out for the
# bodies that moved; the contact arrows when what they show changed).
POSE_MESSAGES = ("SetPositionMessage", "SetOrientationMessage")
WARMUP_S = 3.0  # after the viewers are served: longer than the engine's 2 s lag window


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _decode(frame: bytes) -> list[dict[str, Any]]:
    """One viser websocket frame: [inner size][compressed size][zstd msgpack][buffers]."""
    inner = int.from_bytes(frame[:8], "little")
    size = int.from_bytes(frame[8:16], "little")
    payload = zstandard.ZstdDecompressor().decompress(frame[16 : 16 + size], max_output_size=inner)
    return list(msgspec.msgpack.decode(payload)["messages"])


_CAMERA = {
    "type": "ViewerCameraMessage",
    "wxyz": [1.0, 0.0, 0.0, 0.0],
    "position": [0.28, -0.28, 0.45],
    "fov": 1.0,
    "near": 0.01,
    "far": 100.0,
    "image_height": 900,
    "image_width": 1400,
    "look_at": [0.03, 0.05, 0.31],
    "up_direction": [0.0, 0.0, 1.0],
}


class _ViewerClient(threading.Thread):
    """Counts the pose frames that reach one viewer client."""

    def __init__(self, url: str, stop: threading.Event) -> None:
        super().__init__(daemon=True)
        self.url, self.stop = url, stop
        self.frames: list[float] = []
        self.bytes = 0
        self.error = ""

    def run(self) -> None:
        try:
            with connect(self.url, subprotocols=[f"viser-v{viser.__version__}"]) as ws:  # type: ignore[list-item]
                # Viser counts a client as connected (and builds its GUI panel, charts
                # included) once the client reports its camera, as the browser does.
                ws.send(msgspec.msgpack.encode(_CAMERA))
                while not self.stop.is_set():
                    try:
                        frame = ws.recv(timeout=0.5)
                    except TimeoutError:
                        continue
                    if not isinstance(frame, bytes):
                        continue
                    self.bytes += len(frame)
                    now = time.perf_counter()
                    for m in _decode(frame):
                        if m.get("type") in POSE_MESSAGES or str(m.get("name", "")).startswith(
                            "/contacts/"
                        ):
                            self.frames.append(now)
                            break
        except Exception as e:  # reported in the result, not raised from a thread
            self.error = f"{type(e).__name__}: {e}"


def _viewers(url: str, n: int, ready: Any, stop: Any, out: Any) -> None:
    """n viewer clients in a process of their own (decoding 50 frames a second each would
    otherwise hold the measuring process's GIL and count as API latency); their frame times
    (perf_counter: the system's monotonic clock, the same in every process), bytes and
    errors go to out once stop is set; ready is set once every client has its first pose
    frame."""
    done = threading.Event()
    clients = [_ViewerClient(url, done) for _ in range(n)]
    for v in clients:
        v.start()
    deadline = time.monotonic() + 60.0
    while not all(v.frames or v.error for v in clients) and time.monotonic() < deadline:
        time.sleep(0.05)
    ready.set()
    stop.wait()
    done.set()
    for v in clients:
        v.join(2.0)
    out.put([(v.frames, v.bytes, v.error) for v in clients])


def _api_load(
    url: str, rate_hz: float, duration_s: float, latencies: list[float], errors: list[str]
) -> None:
    """Requests at a fixed rate: mostly reads, some gain writes (same value), some telemetry."""
    with httpx.Client(base_url=url, timeout=5.0) as c:
        kd = c.get("/api/controller/params").json()["kd_ns_per_m"]
        n = int(rate_hz * duration_s)
        t0 = time.perf_counter()
        for i in range(n):
            due = t0 + i / rate_hz
            delay = due - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            start = time.perf_counter()
            k = i % 10
            if k < 6:
                r = c.get("/api/state")
            elif k < 8:
                r = c.get("/api/controller")
            elif k == 8:
                r = c.patch("/api/controller/params", json={"kd_ns_per_m": kd})
            else:
                r = c.get("/api/telemetry", params={"since": -1, "every": 100, "max_rows": 50})
            latencies.append(time.perf_counter() - start)
            if r.status_code >= 400:
                errors.append(f"{r.request.method} {r.request.url.path}: {r.status_code}")


def rss_mb(pid: int) -> float:
    """A process's resident memory (VmRSS), MB; nan where /proc is not there."""
    try:
        with open(f"/proc/{pid}/status") as fh:
            for line in fh:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) / 1024.0
    except OSError:
        pass
    return float("nan")


def bench_live(duration_s: float = 10.0, rate_hz: float = 50.0, viewers: int = 2) -> dict[str, Any]:
    port, viser_port = _free_port(), _free_port()
    cmd = [sys.executable, "-m", "grasplab.app.cli", "serve", "--port", str(port)]
    cmd += ["--viser-port", str(viser_port)]
    log = tempfile.TemporaryFile("w+")  # noqa: SIM115 (closed with the process below)
    env = dict(os.environ, GRASPLAB_TOKEN="")
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, text=True, env=env)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60.0
        while True:
            try:
                r = httpx.get(f"{url}/api/state", timeout=1.0)
                if r.status_code == 200 and r.json()["run"]["state"] != "preparing":
                    break  # the clock runs (it waits for the kernels)
            except httpx.HTTPError:
                pass
            if proc.poll() is not None or time.monotonic() > deadline:
                log.seek(0)
                raise RuntimeError(f"grasplab serve did not start:\n{log.read()}")
            time.sleep(0.2)
        mp = multiprocessing.get_context("spawn")
        ready, stop, out = mp.Event(), mp.Event(), mp.Queue()
        viewer_proc = mp.Process(
            target=_viewers, args=(f"ws://127.0.0.1:{viser_port}", viewers, ready, stop, out)
        )
        viewer_proc.start()
        ready.wait(60.0)
        # The viewers are connected and served: the engine's 2 s lag window then leaves
        # their connection behind (a browser's connect costs the engine tens of ms once:
        # connect_stall_ms below, the worst lag of the last minute, the clock's start too).
        connect_lag = httpx.get(f"{url}/api/state").json()["health"]["tick_lag_max_ms"]
        time.sleep(WARMUP_S)  # the grasp forms, the viewers get the scene and their panels
        s0 = httpx.get(f"{url}/api/state").json()
        rss0 = rss_mb(proc.pid)
        rss_per_min: list[float] = []
        w0 = time.perf_counter()
        latencies: list[float] = []
        errors: list[str] = []
        lags: list[float] = []
        load = threading.Thread(
            target=_api_load, args=(url, rate_hz, duration_s, latencies, errors), daemon=True
        )
        load.start()
        while load.is_alive():
            load.join(1.0)
            lags.append(httpx.get(f"{url}/api/state").json()["health"]["tick_lag_p99_2s_ms"])
            if time.perf_counter() - w0 >= 60.0 * (len(rss_per_min) + 1):
                rss_per_min.append(round(rss_mb(proc.pid), 1))
        w1 = time.perf_counter()
        s1 = httpx.get(f"{url}/api/state").json()
        rss1 = rss_mb(proc.pid)
        stop.set()
        seen: list[tuple[list[float], int, str]] = out.get(timeout=30.0)
        viewer_proc.join(10.0)
    finally:
        proc.terminate()
        proc.wait(10.0)
        log.close()
    lat = np.array(latencies) * 1e3
    fps = [sum(w0 <= t <= w1 for t in frames) / (w1 - w0) for frames, _, _ in seen]
    return {
        "duration_s": round(w1 - w0, 2),
        "engine_rtf": (s1["time_s"] - s0["time_s"]) / (w1 - w0),
        "tick_lag_p99_ms": max(lags) if lags else float("nan"),
        # Per second for a short run; the worst of each minute for a soak.
        "tick_lag_p99_ms_per_s" if len(lags) <= 120 else "tick_lag_p99_ms_per_min": (
            [round(x, 1) for x in lags]
            if len(lags) <= 120
            else [round(max(lags[i : i + 60]), 1) for i in range(0, len(lags), 60)]
        ),
        "dropped_ticks": s1["health"]["dropped_ticks_total"] - s0["health"]["dropped_ticks_total"],
        "connect_stall_ms": connect_lag,
        "api_requests": len(latencies),
        "api_rate_hz": len(latencies) / (w1 - w0),
        "api_p50_ms": float(np.percentile(lat, 50)),
        "api_p95_ms": float(np.percentile(lat, 95)),
        "api_errors": len(errors),
        "pose_fps": min(fps, default=0.0),
        "pose_fps_per_viewer": fps,
        "viewer_kbps": [b / 1024 / (w1 - w0 + WARMUP_S) for _, b, _ in seen],
        "viewer_errors": [e for _, _, e in seen if e],
        "server_rss_start_mb": round(rss0, 1),
        "server_rss_end_mb": round(rss1, 1),
        "server_rss_growth_pct": round(100.0 * (rss1 - rss0) / rss0, 2),
        "server_rss_per_min_mb": rss_per_min,
    }
