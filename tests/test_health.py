"""Honest health: the clock starts once the kernels are ready ("preparing" until then), and
tick lag and dropped ticks are reported over the last minute, with the totals beside them."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

import httpx
import pytest

from grasplab.app.live.engine import Engine
from grasplab.app.live.records import HEALTH_WINDOW_S, RECENT_LAG_S, Health
from grasplab.app.viewer.sections.status import _health_text
from grasplab.app.web.serialize import state_dict
from tests.conftest import Served, free_port


def test_dropped_ticks_count_over_the_last_minute_and_in_total() -> None:
    h = Health()
    h.drop(500)
    h.drop(3)
    assert (h.dropped(), h.dropped_total) == (503, 503)
    at, n = h.drops[0]
    h.drops[0] = (at - HEALTH_WINDOW_S - 1.0, n)  # the 500 dropped over a minute ago
    assert (h.dropped(), h.dropped_total) == (3, 503)


def test_tick_lag_counts_over_the_last_minute() -> None:
    h = Health()
    assert h.lag_ms() == (0.0, 0.0, 0.0)
    h.lag(0.150)
    h.lag_at[0] -= HEALTH_WINDOW_S + 1.0  # a 150 ms lag over a minute ago
    h.lag(0.040)
    h.lag_at[1] -= RECENT_LAG_S + 1.0  # a 40 ms lag within the minute, not the last 2 s
    for _ in range(200):
        h.lag(0.002)
    h._lag_cache = (0.0, 0.0, 0.0, -1.0)  # recompute now, not in 0.25 s
    p99, mx, recent = h.lag_ms()
    assert mx == pytest.approx(40.0) and p99 == pytest.approx(2.0, abs=0.5)
    assert recent == pytest.approx(2.0)


def test_the_engine_clock_starts_only_once_prepared() -> None:
    e = Engine()
    try:
        before = e.snapshot()
        assert before.preparing and before.time_s == 0.0
        assert "preparing" in _health_text(before)
        assert state_dict(before)["run"]["state"] == "preparing"
        e.start(wait=False)
        seen = []
        while not e.wait_until_running(timeout=0.01):
            seen.append(e.snapshot())
        assert all(s.ticks == 0 and s.time_s == 0.0 for s in seen if s.preparing)
        e.set_run(paused=True)
        s = e.snapshot()
        assert not s.preparing and state_dict(s)["run"]["state"] == "paused"
        assert "preparing" not in _health_text(s) and "last 60 s" in _health_text(s)
    finally:
        e.stop()


# In a process of its own: kernels another test already ran hold their signatures.
_LOADS_AFTER_THE_CLOCK = """
import json, time
from grasplab.app.live.engine import Engine
from grasplab.core import jit
e = Engine()
e.start()
before = jit.signatures()
e.set_run(paused=True)
e.step(4000)  # 2 s: the hand closes, the grasp holds on several contacts, published as it goes
e.set_run(paused=False)
time.sleep(1.2)  # the clock, with the grasp-quality thread's passes
after = jit.signatures()
e.stop()
print(json.dumps({k: [before.get(k, 0), n] for k, n in after.items() if n != before.get(k, 0)}))
"""


def test_no_kernel_loads_after_the_clock_starts() -> None:
    """A kernel meeting a new argument type once the clock runs stalls it for hundreds of ms
    (a compile, or a cache load, holds the GIL): the contacts' kernel did, twice, in the
    first 0.3 s of a served lab (a CI run's state read the same time 0.3 s apart)."""
    out = subprocess.run(
        [sys.executable, "-c", _LOADS_AFTER_THE_CLOCK],
        capture_output=True,
        text=True,
        timeout=180,
        check=True,
    )
    late = json.loads(out.stdout.strip().splitlines()[-1])
    assert late == {}, f"kernels typed anew after the clock started (before, after): {late}"


def test_the_api_reports_the_run_state_and_health_over_a_minute(server: Served) -> None:
    with server.client() as api:
        b = api.get("/api/state").json()
    assert b["run"]["state"] in ("running", "paused")
    h = b["health"]
    assert h["window_s"] == HEALTH_WINDOW_S
    assert 0 <= h["dropped_ticks"] <= h["dropped_ticks_total"]


@pytest.mark.slow
def test_a_fresh_serve_with_an_empty_kernel_cache_says_preparing_first() -> None:
    """The kernels compile (20-30 s here) while the API answers "preparing" at time 0; the
    clock then runs. The dropped ticks of its first minute are printed, not asserted."""
    port, viser_port = free_port(), free_port()
    cache = tempfile.mkdtemp(prefix="grasplab-kernels-")
    env = dict(os.environ, GRASPLAB_TOKEN="", NUMBA_CACHE_DIR=cache)
    cmd = [sys.executable, "-m", "grasplab.app.cli", "serve", "--port", str(port)]
    cmd += ["--viser-port", str(viser_port)]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    states: list[tuple[str, float, int]] = []
    try:
        deadline = time.monotonic() + 240.0
        while time.monotonic() < deadline and proc.poll() is None:
            try:
                b = httpx.get(f"http://127.0.0.1:{port}/api/state", timeout=5.0).json()
            except httpx.HTTPError:
                time.sleep(0.2)
                continue
            states.append((b["run"]["state"], b["time_s"], b["health"]["dropped_ticks_total"]))
            if b["run"]["state"] == "running" and b["time_s"] > 5.0:
                break
            time.sleep(0.2)
    finally:
        proc.terminate()
        proc.wait(30.0)
        shutil.rmtree(cache, ignore_errors=True)
    assert states and states[0][0] == "preparing"
    assert all(t == 0.0 for state, t, _ in states if state == "preparing")
    assert states[-1][0] == "running" and states[-1][1] > 5.0
    print(f"dropped ticks in the first {states[-1][1]:.1f} s of the clock: {states[-1][2]}")
