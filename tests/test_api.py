"""The HTTP API against a real `grasplab serve` on free loopback ports."""

from __future__ import annotations

import json
import time
from collections.abc import Iterator
from pathlib import Path

import httpx
import pytest
from websockets.sync.client import connect

from tests.conftest import Served, start_server, stop_server

DT = 0.0005


@pytest.fixture
def api(server: Served) -> Iterator[httpx.Client]:
    """A client on the shared server, with the lab back at its defaults before each test."""
    with server.client() as c:
        c.patch("/api/run", json={"paused": False, "speed": 1.0}).raise_for_status()
        c.put("/api/controller", json={"name": "parallel"}).raise_for_status()
        c.put("/api/controller/params", json={}).raise_for_status()
        c.put("/api/slip", json={"enabled": True}).raise_for_status()
        spec = c.get("/api/slip").json()["spec"]
        c.patch("/api/slip/params", json={i["name"]: i["default"] for i in spec}).raise_for_status()
        c.put("/api/grip", json={"default": True}).raise_for_status()
        scene = c.get("/api/scene").json()
        if (scene["object"], scene["grasp"]) != ("cup", "tri"):
            c.put("/api/scene", json={"object": "cup", "grasp": "tri"}).raise_for_status()
        yield c


def wait_for(c: httpx.Client, pred: object, timeout: float = 10.0) -> dict:
    deadline = time.monotonic() + timeout
    while True:
        s = c.get("/api/state").json()
        if pred(s):  # type: ignore[operator]
            return s
        if time.monotonic() > deadline:
            raise AssertionError(f"state never matched; last: {s}")
        time.sleep(0.05)


def test_state_reports_simulated_time_that_advances(api: httpx.Client) -> None:
    a = api.get("/api/state").json()
    time.sleep(0.3)
    b = api.get("/api/state").json()
    assert b["time_s"] > a["time_s"]
    assert {"rtf", "tick_lag_p99_ms", "dropped_ticks"} <= set(b["health"])
    assert [f["name"] for f in b["fingertips"]] == ["thumb", "index", "middle"]
    assert b["settings"]["object"] == "cup" and b["settings"]["controller"] == "parallel"


def test_grasp_quality_of_the_live_grasp_is_reported(api: httpx.Client) -> None:
    s = wait_for(
        api,
        lambda s: (
            s["grasp"]["released"]
            and s["grasp"]["quality"]["time_s"] is not None
            and s["grasp"]["quality"]["time_s"] > 1.2
        ),
    )
    q = s["grasp"]["quality"]
    assert q["force_closure"] is True and q["epsilon"] > 0 and q["n_contacts"] >= 3


def test_gain_patch_reaches_the_controller_within_one_tick(api: httpx.Client) -> None:
    wait_for(api, lambda s: s["grasp"]["released"] and s["time_s"] > 1.5)
    api.patch("/api/run", json={"paused": True}).raise_for_status()
    before = api.get("/api/controller").json()
    t0 = api.get("/api/state").json()["time_s"]
    assert any(abs(x) > 0 for x in before["state"]["x_fs_m"])  # the force loop is working
    r = api.patch("/api/controller/params", json={"xfs_max_m": 0.0})
    assert r.status_code == 200 and r.json()["xfs_max_m"] == 0.0
    after = api.post("/api/run/steps", json={"count": 1}).json()
    assert after["time_s"] == pytest.approx(t0 + DT)
    ctrl = api.get("/api/controller").json()
    assert ctrl["params"]["xfs_max_m"] == 0.0
    # One tick with the new limit: the force loop's correction x_fs is clamped to zero.
    assert ctrl["state"]["x_fs_m"] == [0.0, 0.0, 0.0]


def test_put_replaces_every_gain_and_patch_changes_only_the_named_ones(api: httpx.Client) -> None:
    defaults = api.get("/api/controller/params").json()
    api.patch("/api/controller/params", json={"kp_n_per_m": 1.5e5, "kd_ns_per_m": 800.0})
    p = api.get("/api/controller/params").json()
    assert p["kp_n_per_m"] == 1.5e5 and p["kd_ns_per_m"] == 800.0
    assert p["kfi_m_per_ns"] == defaults["kfi_m_per_ns"]
    p = api.put("/api/controller/params", json={"kd_ns_per_m": 900.0}).json()
    assert p["kd_ns_per_m"] == 900.0 and p["kp_n_per_m"] == defaults["kp_n_per_m"]
    spec = {s["name"]: s for s in api.get("/api/controller").json()["spec"]}
    assert spec["kp_n_per_m"]["unit"] == "N/m" and spec["kp_n_per_m"]["max"] == 1e6


@pytest.mark.parametrize(
    ("body", "expected"),
    [
        ('{"kp_n_per_m": 2e6}', "kp_n_per_m: 2e+06 is out of range; allowed [0, 1000000] N/m"),
        ('{"kp_n_per_m": NaN}', "kp_n_per_m: nan is not a finite number; allowed [0, 1000000] N/m"),
        ('{"kp_n_per_m": "stiff"}', "kp_n_per_m: 'stiff' is not a finite number"),
        ('{"kq": 1}', "kq: unknown parameter; allowed: kp_n_per_m, kd_ns_per_m"),
        ("{nope", "body: not valid JSON"),
    ],
)
def test_bad_gains_get_422_naming_the_field_and_range(
    api: httpx.Client, body: str, expected: str
) -> None:
    before = api.get("/api/controller/params").json()
    r = api.patch(
        "/api/controller/params", content=body, headers={"content-type": "application/json"}
    )
    assert r.status_code == (400 if "JSON" in expected else 422)
    assert r.headers["content-type"] == "application/problem+json"
    assert r.json()["detail"].startswith(expected)
    assert api.get("/api/controller/params").json() == before  # nothing half-applied


@pytest.mark.parametrize(
    ("method", "path", "body", "expected"),
    [
        ("put", "/api/scene", {"object": "melon", "grasp": "tri"}, "object: unknown 'melon'"),
        ("put", "/api/scene", {"object": "cup", "grasp": "fist"}, "grasp: unknown 'fist'"),
        ("put", "/api/controller", {"name": "magic"}, "name: controller: unknown 'magic'"),
        ("patch", "/api/run", {"speed": 5}, "speed: 5 is out of range; allowed [0.1, 1]"),
        ("put", "/api/grip", {"grip_n": -1}, "grip_n: -1 is out of range; allowed [0, 20] N"),
        (
            "post",
            "/api/perturbations",
            {"kind": "kick"},
            "kind: unknown 'kick'; allowed: push, shake, impulse",
        ),
        (
            "post",
            "/api/perturbations",
            {"kind": "push", "speed_mps": 0.5},
            "speed_mps: 0.5 is out of range; allowed [0.001, 0.2] m/s",
        ),
        ("post", "/api/run/steps", {"count": 0}, "count: 0 is out of range; allowed [1, 20000]"),
        ("patch", "/api/slip/params", {"threshold_n": -1}, "threshold_n: -1 is out of range"),
        (
            "post",
            "/api/trials",
            {"controller": "pd", "speed_mps": 9},
            "speed_mps: 9 is out of range",
        ),
        ("post", "/api/trials", {"object": "cup"}, "controller: required"),
        (
            "post",
            "/api/trials",
            {"controller": "parallel", "controller_params": {"bogus": 1}},
            "controller_params: bogus: unknown parameter; allowed: kp_n_per_m",
        ),
        (
            "post",
            "/api/trials",
            {"controller": "pd", "preset": "seed000"},
            "preset: unknown 'seed000'; allowed: 'seed000-pd'",
        ),
        (
            "post",
            "/api/trials",
            {"controller": "parallel", "seed": -1},
            "seed: -1 is out of range; allowed [0, 4294967295]",
        ),
    ],
)
def test_bad_requests_get_422_and_the_engine_runs_on(
    api: httpx.Client, method: str, path: str, body: dict, expected: str
) -> None:
    r = api.request(method, path, json=body)
    assert r.status_code == 422, r.text
    assert r.json()["detail"].startswith(expected), r.json()["detail"]
    t = api.get("/api/state").json()["time_s"]
    wait_for(api, lambda s: s["time_s"] > t)


def test_allowed_names_are_listed_for_unknown_scene_names(api: httpx.Client) -> None:
    r = api.put("/api/scene", json={"object": "melon", "grasp": "tri"})
    assert "allowed: cup, highlighter, egg, cylinder80" in r.json()["detail"]


def test_grip_strength_sets_the_fingertip_references(api: httpx.Client) -> None:
    default = api.get("/api/grip").json()
    assert default["custom"] is False
    g = api.put("/api/grip", json={"grip_n": 1.2}).json()
    assert (g["thumb_n"], g["index_n"], g["middle_n"], g["custom"]) == (1.2, 0.6, 0.6, True)
    s = wait_for(api, lambda s: s["fingertips"][0]["force_ref_n"] == 1.2)
    assert s["settings"]["force_ref_n"] == [1.2, 0.6, 0.6]
    g = api.put("/api/grip", json={"index_n": 0.9}).json()
    assert (g["thumb_n"], g["index_n"]) == (1.2, 0.9)
    g = api.put("/api/grip", json={"default": True}).json()
    assert g == default


def test_slip_prevention_toggle_and_detector_params(api: httpx.Client) -> None:
    assert api.put("/api/slip", json={"enabled": False}).json()["enabled"] is False
    assert api.get("/api/state").json()["settings"]["slip_enabled"] is False
    p = api.patch("/api/slip/params", json={"threshold_n": 0.08}).json()
    assert p["threshold_n"] == 0.08
    assert api.get("/api/slip").json()["params"]["threshold_n"] == 0.08
    api.patch("/api/slip/params", json={"threshold_n": 0.04})


def test_a_preset_loads_its_law_gains_and_slip_settings_live(api: httpx.Client) -> None:
    presets = {p["name"]: p for p in api.get("/api/presets").json()}
    assert presets["seed000"]["law"] == "parallel"
    r = api.put("/api/controller/preset", json={"name": "seed001-baseline"})
    assert r.status_code == 200, r.text
    c = r.json()
    assert c["name"] == "threshold" and c["preset"] == "seed001-baseline"
    assert c["switch"] == "handed over" and c["slip_input"] == "position"
    c = api.put("/api/controller/preset", json={"name": "seed000"}).json()
    assert c["name"] == "parallel" and c["preset"] == "seed000"
    assert c["params"]["kfp_m_per_n"] == pytest.approx(5e-4)
    assert c["params"]["integral_on_slip"] == "run"
    slip = api.get("/api/slip").json()["params"]
    assert slip["watch"] == "index" and slip["drives"] == "index"
    # Slip prevention's e_s is in the law's state, whatever law runs.
    assert "e_s_m" in c["state"]
    # A hand-made change means the settings are no preset's any more.
    api.patch("/api/controller/params", json={"kd_ns_per_m": 900.0}).raise_for_status()
    assert api.get("/api/controller").json()["preset"] is None
    bad = api.put("/api/controller/preset", json={"name": "seed999"})
    assert bad.status_code == 422
    assert "preset: unknown 'seed999'; allowed: seed000" in bad.json()["detail"]
    choice = api.patch("/api/controller/params", json={"integral_on_slip": "sometimes"})
    assert choice.status_code == 422
    assert "allowed: hold, run" in choice.json()["detail"]


def test_the_slip_toggle_reaches_a_law_that_regulates_force(api: httpx.Client) -> None:
    c = api.put("/api/controller", json={"name": "hierarchical"}).json()
    assert c["slip_input"] == "force" and "e_s_m" in c["state"]
    t = wait_for(api, lambda s: s["grasp"]["released"], timeout=30.0)["time_s"]
    wait_for(api, lambda s: s["time_s"] > t + 1.0)  # the detector arms on a settled grasp
    api.post("/api/perturbations", json={"kind": "push", "distance_m": 0.01}).raise_for_status()
    deadline = time.monotonic() + 15.0
    while api.get("/api/controller").json()["state"]["e_s_m"] == 0.0:
        assert time.monotonic() < deadline, api.get("/api/state").json()["grasp"]
        time.sleep(0.1)
    assert api.get("/api/state").json()["grasp"]["slip_integral_m"] > 0.0
    api.put("/api/slip", json={"enabled": False}).raise_for_status()
    time.sleep(0.1)
    assert api.get("/api/controller").json()["state"]["e_s_m"] == 0.0


def test_scene_change_starts_a_new_episode_with_the_new_object(api: httpx.Client) -> None:
    ep = api.get("/api/state").json()["episode"]
    r = api.put("/api/scene", json={"object": "egg", "grasp": "tri"})
    assert r.json()["object"] == "egg"
    s = api.get("/api/state").json()
    assert s["settings"]["object"] == "egg" and s["episode"] == ep + 1
    assert s["time_s"] < 1.0


def test_push_moves_the_probe_and_is_listed(api: httpx.Client) -> None:
    wait_for(api, lambda s: s["grasp"]["released"])
    r = api.post("/api/perturbations", json={"kind": "push", "distance_m": 0.01})
    assert r.status_code == 201
    rec = r.json()
    assert rec["kind"] == "push" and rec["status"] in ("pending", "active")
    wait_for(api, lambda s: s["probe_travel_m"] > 0.005)
    listed = {p["id"]: p for p in api.get("/api/perturbations").json()}
    assert rec["id"] in listed
    api.post("/api/perturbations", json={"kind": "shake"}).raise_for_status()
    api.post(
        "/api/perturbations", json={"kind": "impulse", "force_n": [0, 0, -1]}
    ).raise_for_status()
    kinds = [p["kind"] for p in api.get("/api/perturbations").json()]
    assert {"push", "shake", "impulse"} <= set(kinds)


def test_run_state_pause_step_speed_reset(api: httpx.Client) -> None:
    assert api.post("/api/run/steps", json={"count": 1}).status_code == 409  # running
    api.patch("/api/run", json={"paused": True, "speed": 0.5})
    run = api.get("/api/run").json()
    assert run["paused"] is True and run["speed"] == 0.5
    t0 = run["time_s"]
    time.sleep(0.2)
    assert api.get("/api/state").json()["time_s"] == t0  # paused means paused
    t1 = api.post("/api/run/steps", json={"count": 40}).json()["time_s"]
    assert t1 == pytest.approx(t0 + 40 * DT)
    ep = api.get("/api/state").json()["episode"]
    r = api.post("/api/run/resets")
    assert r.status_code == 201 and r.json()["episode"] == ep + 1
    assert r.json()["time_s"] == 0.0


def test_telemetry_since_a_time_as_json_and_csv(api: httpx.Client) -> None:
    wait_for(api, lambda s: s["time_s"] > 0.5)
    tel = api.get("/api/telemetry", params={"since": 0.2, "every": 10}).json()
    cols = tel["columns"]
    assert cols[0] == "time_s" and "force_thumb_n" in cols and "probe_travel_m" in cols
    times = [r[0] for r in tel["rows"]]
    assert times[0] > 0.2 and times == sorted(times)
    assert times[1] - times[0] == pytest.approx(10 * DT)
    csv = api.get("/api/telemetry", params={"since": 0.2, "format": "csv"})
    assert csv.headers["content-type"].startswith("text/csv")
    header, first = csv.text.splitlines()[:2]
    assert header.split(",") == cols and float(first.split(",")[0]) > 0.2


def test_recording_downloads_as_csv(api: httpx.Client) -> None:
    api.put("/api/recording", json={"active": True})
    time.sleep(0.3)
    rec = api.put("/api/recording", json={"active": False}).json()
    assert rec["rows"] > 100 and rec["active"] is False
    text = api.get("/api/recording.csv").text.splitlines()
    assert text[0].startswith("time_s,") and len(text) == rec["rows"] + 1


def test_websocket_streams_telemetry(server: Served) -> None:
    url = server.url.replace("http", "ws") + "/api/telemetry/stream?every=20"
    with connect(url, open_timeout=10) as ws:
        header = json.loads(ws.recv(timeout=10))
        assert header["columns"][0] == "time_s"
        times: list[float] = []
        while len(times) < 20:
            batch = json.loads(ws.recv(timeout=10))
            times += [r[0] for r in batch["rows"]]
    assert times == sorted(times) and times[-1] > times[0]


def test_posted_trial_runs_in_a_worker_and_reports_its_result(api: httpx.Client) -> None:
    r = api.post(
        "/api/trials",
        json={
            "controller": "parallel",
            "object": "cup",
            "grasp": "tri",
            "pushes": 0,
            "duration_s": 1.5,
            "seed": 3,
        },
    )
    assert r.status_code == 202
    job = r.json()
    assert job["status"] in ("queued", "running")
    deadline = time.monotonic() + 120.0
    while job["status"] in ("queued", "running"):
        assert time.monotonic() < deadline, job
        time.sleep(0.5)
        job = api.get(f"/api/trials/{job['id']}").json()
    assert job["status"] == "done", job
    assert job["outcome"] == "held" and job["result"]["spec"]["seed"] == 3
    assert job["spec"]["controller"] == "parallel"  # the default law, named
    assert job["result"]["force_closure"] is True and job["result"]["epsilon"] > 0
    assert len(job["result"]["law_state"]["x_fs_m"]) == 3  # the law's state at the end
    assert any(t["id"] == job["id"] for t in api.get("/api/trials").json())
    missing = api.get("/api/trials/9999")
    assert missing.status_code == 404 and "known ids" in missing.json()["detail"]


def test_openapi_lists_the_resources(api: httpx.Client) -> None:
    paths = api.get("/openapi.json").json()["paths"]
    for p in (
        "/api/state",
        "/api/controller",
        "/api/controller/params",
        "/api/grip",
        "/api/slip",
        "/api/scene",
        "/api/perturbations",
        "/api/run",
        "/api/telemetry",
        "/api/trials",
        "/api/trials/{trial_id}",
    ):
        assert p in paths
    assert api.get("/").text.count("/api/trials") >= 1


def test_token_guards_every_state_change_and_ctrl_c_frees_the_ports() -> None:
    s = start_server(token="s3cret")
    try:
        with s.client() as anon, s.client("s3cret") as owner:
            assert anon.get("/api/state").status_code == 200
            r = anon.patch("/api/run", json={"speed": 0.5})
            assert r.status_code == 401 and "token" in r.json()["detail"]
            assert anon.post("/api/perturbations", json={"kind": "push"}).status_code == 401
            assert owner.patch("/api/run", json={"speed": 0.5}).status_code == 200
            assert anon.get("/api/run").json()["speed"] == 0.5
    finally:
        out = stop_server(s)
    assert s.proc.returncode == 0 and "grasplab: stopped" in out
    for url in (s.url, s.viser_url):
        with pytest.raises(httpx.ConnectError):
            httpx.get(url, timeout=2.0)


@pytest.mark.slow
def test_a_recorded_session_replays_headless_bit_for_bit(api: httpx.Client, tmp_path: Path) -> None:
    import subprocess
    import sys

    import numpy as np

    from grasplab.app.live.session import Session, replay

    api.post("/api/run/resets").raise_for_status()
    api.put("/api/recording", json={"active": True}).raise_for_status()
    wait_for(api, lambda s: s["grasp"]["released"], timeout=30.0)
    api.put("/api/grip", json={"grip_n": 2.0}).raise_for_status()  # grip change
    api.patch("/api/controller/params", json={"kd_ns_per_m": 1200.0}).raise_for_status()
    api.post("/api/perturbations", json={"kind": "push", "distance_m": 0.008}).raise_for_status()
    time.sleep(0.6)
    assert api.put("/api/controller", json={"name": "hierarchical"}).json()["switch"] == (
        "handed over"
    )
    time.sleep(0.5)
    api.put("/api/recording", json={"active": False}).raise_for_status()
    tel = api.get("/api/telemetry", params={"every": 1, "max_rows": 120_000}).json()
    live = np.array(tel["rows"])  # full precision: this episode, from its first tick
    r = api.get("/api/session")
    assert r.status_code == 200 and r.headers["content-type"].startswith("application/json")
    session = Session.from_dict(r.json())
    kinds = [c.kind for _, c in session.commands]
    for k in ("reset", "set_force_refs", "set_params", "perturb", "set_controller"):
        assert k in kinds
    result = replay(session)
    assert result.errors == []
    # The episode began at the reset's tick: the same rows from there, to the last bit.
    start = max(t for t, c in session.commands if c.kind == "reset")
    replayed = result.rows[start : start + len(live)]
    assert len(live) > 4000 and np.array_equal(replayed, live)
    assert result.lab.controller_name == "hierarchical"
    # The command line replays the file as well.
    path = tmp_path / "session.json"
    path.write_text(r.text)
    p = subprocess.run(
        [sys.executable, "-m", "grasplab.app.cli", "replay", str(path), "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["controller"] == "hierarchical"
