"""The HTTP API against a real `grasplab serve` on free loopback ports, driven through the
Python client (grasplab.client.Lab) a user scripts trials with."""

from __future__ import annotations

import json
import time
from importlib.metadata import version
from pathlib import Path

import httpx
import numpy as np
import pytest
from websockets.sync.client import connect

from grasplab.client import Lab, LabError
from tests.conftest import Served, start_server, stop_server, wait_for

DT = 0.0005


def test_state_reports_simulated_time_that_advances(lab: Lab) -> None:
    a = lab.state()
    time.sleep(0.3)
    b = lab.state()
    assert b["time_s"] > a["time_s"]
    assert {"rtf", "tick_lag_p99_ms", "dropped_ticks"} <= set(b["health"])
    assert [f["name"] for f in b["fingertips"]] == ["thumb", "index", "middle"]
    assert b["settings"]["object"] == "cup" and b["settings"]["controller"] == "parallel"


def test_grasp_quality_of_the_live_grasp_is_reported(lab: Lab) -> None:
    s = wait_for(
        lab,
        lambda s: (
            s["grasp"]["released"]
            and s["grasp"]["quality"]["time_s"] is not None
            and s["grasp"]["quality"]["time_s"] > 1.2
        ),
    )
    q = s["grasp"]["quality"]
    assert q["force_closure"] is True and q["epsilon"] > 0 and q["n_contacts"] >= 3


def test_gain_patch_reaches_the_controller_within_one_tick(lab: Lab) -> None:
    wait_for(lab, lambda s: s["grasp"]["released"] and s["time_s"] > 1.5)
    lab.set_run(paused=True)
    before = lab.controller()
    t0 = lab.state()["time_s"]
    assert any(abs(x) > 0 for x in before["state"]["x_fs_m"])  # the force loop is working
    assert lab.set_params(xfs_max_m=0.0)["xfs_max_m"] == 0.0
    after = lab.step(1)
    assert after["time_s"] == pytest.approx(t0 + DT)
    ctrl = lab.controller()
    assert ctrl["params"]["xfs_max_m"] == 0.0
    # One tick with the new limit: the force loop's correction x_fs is clamped to zero.
    assert ctrl["state"]["x_fs_m"] == [0.0, 0.0, 0.0]


def test_put_replaces_every_gain_and_patch_changes_only_the_named_ones(lab: Lab) -> None:
    defaults = lab.params()
    lab.set_params(kp_n_per_m=1.5e5, kd_ns_per_m=800.0)
    p = lab.params()
    assert p["kp_n_per_m"] == 1.5e5 and p["kd_ns_per_m"] == 800.0
    assert p["kfi_m_per_ns"] == defaults["kfi_m_per_ns"]
    p = lab.replace_params(kd_ns_per_m=900.0)
    assert p["kd_ns_per_m"] == 900.0 and p["kp_n_per_m"] == defaults["kp_n_per_m"]
    spec = {s["name"]: s for s in lab.controller()["spec"]}
    assert spec["kp_n_per_m"]["unit"] == "N/m" and spec["kp_n_per_m"]["max"] == 1e6
    assert spec["kp_n_per_m"]["kind"] == "number" and "k_p" in spec["kp_n_per_m"]["title"]


def test_grip_strength_sets_the_fingertip_references(lab: Lab) -> None:
    default = lab.grip()
    assert default["custom"] is False
    g = lab.set_grip(1.2)
    assert (g["thumb_n"], g["index_n"], g["middle_n"], g["custom"]) == (1.2, 0.6, 0.6, True)
    s = wait_for(lab, lambda s: s["fingertips"][0]["force_ref_n"] == 1.2)
    assert s["settings"]["force_ref_n"] == [1.2, 0.6, 0.6]
    g = lab.set_grip(index_n=0.9)
    assert (g["thumb_n"], g["index_n"]) == (1.2, 0.9)
    # null is "not given" (the schema allows it): nothing changes
    assert lab.request("PUT", "/api/grip", json={"default": None, "thumb_n": None}) == g
    assert lab.set_grip(default=True) == default


def test_slip_prevention_toggle_and_detector_params(lab: Lab) -> None:
    assert lab.set_slip(False)["enabled"] is False
    assert lab.state()["settings"]["slip_enabled"] is False
    assert lab.set_slip_params(threshold_n=0.08)["threshold_n"] == 0.08
    assert lab.slip()["params"]["threshold_n"] == 0.08


def test_a_preset_loads_its_law_gains_and_slip_settings_live(lab: Lab) -> None:
    presets = {p["name"]: p for p in lab.presets()}
    assert presets["seed000"]["law"] == "parallel"
    c = lab.apply_preset("seed001-baseline")
    assert c["name"] == "threshold" and c["preset"] == "seed001-baseline"
    assert c["switch"] == "handed over" and c["slip_input"] == "position"
    c = lab.apply_preset("seed000")
    assert c["name"] == "parallel" and c["preset"] == "seed000"
    assert c["params"]["kfp_m_per_n"] == pytest.approx(5e-4)
    assert c["params"]["xfs_max_m"] == pytest.approx(0.025)  # eq. 8 bounded by the travel
    slip = lab.slip()["params"]
    assert slip["watch"] == "index" and slip["drives"] == "index"
    # Slip prevention's e_s is in the law's state, whatever law runs.
    assert "e_s_m" in c["state"]
    # A hand-made change means the settings are no preset's any more.
    lab.set_params(kd_ns_per_m=900.0)
    assert lab.controller()["preset"] is None
    with pytest.raises(LabError, match="name: unknown 'seed999'; allowed: seed000") as e:
        lab.apply_preset("seed999")
    assert e.value.status == 422
    with pytest.raises(LabError, match="allowed: hold, run"):
        lab.set_params(integral_on_slip="sometimes")


def test_the_slip_toggle_reaches_a_law_that_regulates_force(lab: Lab) -> None:
    c = lab.set_controller("hierarchical")
    assert c["slip_input"] == "force" and "e_s_m" in c["state"]
    # A fresh grasp under this law: the shared lab's episode may be any earlier test's,
    # its object already dropped (a drop ends slip prevention, and e_s with it).
    episode = lab.reset()["episode"]
    s = wait_for(lab, lambda s: s["episode"] == episode and s["grasp"]["released"], timeout=30.0)
    assert s["grasp"]["outcome"] == "held", s["grasp"]
    t = s["time_s"]
    wait_for(lab, lambda s: s["time_s"] > t + 1.0)  # the detector arms on a settled grasp
    lab.perturb("push", distance_m=0.01)
    deadline = time.monotonic() + 15.0
    while lab.controller()["state"]["e_s_m"] == 0.0:
        assert time.monotonic() < deadline, lab.state()["grasp"]
        time.sleep(0.1)
    assert lab.state()["grasp"]["slip_integral_m"] > 0.0
    lab.set_slip(False)
    time.sleep(0.1)
    assert lab.controller()["state"]["e_s_m"] == 0.0


def test_scene_change_starts_a_new_episode_with_the_new_object(lab: Lab) -> None:
    ep = lab.state()["episode"]
    assert lab.set_scene("egg", "tri")["object"] == "egg"
    s = lab.state()
    assert s["settings"]["object"] == "egg" and s["episode"] == ep + 1
    assert s["time_s"] < 1.0


def test_push_moves_the_probe_and_is_listed(lab: Lab) -> None:
    wait_for(lab, lambda s: s["grasp"]["released"])
    rec = lab.perturb("push", distance_m=0.01)
    assert rec["kind"] == "push" and rec["status"] in ("pending", "active")
    wait_for(lab, lambda s: s["probe_travel_m"] > 0.005)
    listed = {p["id"]: p for p in lab.perturbations()}
    assert rec["id"] in listed
    lab.perturb("shake")
    lab.perturb("impulse", force_n=[0, 0, -1])
    kinds = [p["kind"] for p in lab.perturbations()]
    assert {"push", "shake", "impulse"} <= set(kinds)


def test_run_state_pause_step_speed_reset(lab: Lab) -> None:
    with pytest.raises(LabError) as e:
        lab.step(1)  # running
    assert e.value.status == 409
    lab.set_run(paused=True, speed=0.5)
    run = lab.run()
    assert run["paused"] is True and run["speed"] == 0.5
    t0 = run["time_s"]
    time.sleep(0.2)
    assert lab.state()["time_s"] == t0  # paused means paused
    t1 = lab.step(40)["time_s"]
    assert t1 == pytest.approx(t0 + 40 * DT)
    ep = lab.state()["episode"]
    r = lab.reset()
    assert r["episode"] == ep + 1 and r["time_s"] == 0.0


def test_telemetry_since_a_time_as_arrays_and_csv(lab: Lab) -> None:
    wait_for(lab, lambda s: s["time_s"] > 0.5)
    tel = lab.telemetry(since=0.2, every=10)
    assert tel.columns[0] == "time_s" and "probe_travel_m" in tel.columns
    assert tel.rows.shape == (len(tel), len(tel.columns))
    t = tel.time_s
    assert t[0] > 0.2 and bool(np.all(np.diff(t) > 0))
    assert t[1] - t[0] == pytest.approx(10 * DT)
    assert tel["force_thumb_n"].dtype == np.float64
    with pytest.raises(KeyError, match="columns: time_s"):
        tel["no_such_column"]
    csv = lab.request("GET", "/api/telemetry", params={"since": 0.2, "format": "csv"})
    header, first = csv.splitlines()[:2]
    assert tuple(header.split(",")) == tel.columns and float(first.split(",")[0]) > 0.2


def test_recording_downloads_as_csv(lab: Lab) -> None:
    lab.set_recording(True)
    time.sleep(0.3)
    rec = lab.set_recording(False)
    assert rec["rows"] > 100 and rec["active"] is False
    text = lab.recording_csv().splitlines()
    assert text[0].startswith("time_s,") and len(text) == rec["rows"] + 1


def test_the_contact_ring_gives_each_fingertips_cone_use_and_slip_signal(lab: Lab) -> None:
    s = wait_for(lab, lambda s: s["grasp"]["released"] and s["time_s"] > 1.5)
    tel = lab.contact_telemetry(since=s["time_s"] - 0.5)
    assert tel.columns[0] == "time_s" and "cone_use_thumb" in tel.columns
    assert "slip_signal_middle" in tel.columns and len(tel.rows) > 5
    assert np.all(np.diff(tel["time_s"]) > 0)
    held = tel["cone_use_index"]
    assert np.all((held > 0.0) & (held <= 1.0 + 1e-9))  # a held pad sits inside its cone
    csv = lab.request("GET", "/api/telemetry/contacts", params={"format": "csv"})
    assert csv.splitlines()[0].split(",") == list(tel.columns)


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


def test_posted_trial_runs_in_a_worker_and_reports_its_result(lab: Lab) -> None:
    job = lab.submit_trial(
        controller="parallel", object="cup", grasp="tri", pushes=0, duration_s=1.5, seed=3
    )
    assert job["status"] in ("queued", "running")
    job = lab.wait_trial(job["id"], timeout=120.0)
    assert job["status"] == "done", job
    assert job["outcome"] == "held" and job["result"]["spec"]["seed"] == 3
    assert job["spec"]["controller"] == "parallel"  # the default law, named
    assert job["result"]["force_closure"] is True and job["result"]["epsilon"] > 0
    assert job["result"]["slip_distance_m"] < 0.002  # held, with nothing pushing it
    assert len(job["result"]["law_state"]["x_fs_m"]) == 3  # the law's state at the end
    assert any(t["id"] == job["id"] for t in lab.trials())
    with pytest.raises(LabError, match="known ids") as e:
        lab.trial(9999)
    assert e.value.status == 404


def test_openapi_lists_the_resources(lab: Lab) -> None:
    paths = lab.request("GET", "/openapi.json")["paths"]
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
        "/api/session",
    ):
        assert p in paths
    assert lab.request("GET", "/").count("/api/trials") >= 1
    assert lab.info()["version"] == version("grasplab")


def test_docs_page_needs_no_network(lab: Lab) -> None:
    page = lab.request("GET", "/docs")
    assert "swagger-ui" in page and "cdn.jsdelivr.net" not in page and "unpkg.com" not in page
    for src in (part.split('"')[0] for part in page.split('src="')[1:]):
        assert src.startswith("/"), src  # the assets come from the lab itself
        assert len(lab.request("GET", src)) > 1000


def test_token_guards_every_state_change_and_ctrl_c_frees_the_ports() -> None:
    s = start_server(token="s3cret")
    try:
        with Lab(s.url) as anon, Lab(s.url, token="s3cret") as owner:
            assert anon.state()["time_s"] >= 0
            with pytest.raises(LabError, match="token") as e:
                anon.set_run(speed=0.5)
            assert e.value.status == 401
            with pytest.raises(LabError) as e:
                anon.perturb("push")
            assert e.value.status == 401
            assert owner.set_run(speed=0.5)["speed"] == 0.5
            assert anon.run()["speed"] == 0.5
            # The other header a client may send it in (a browser's fetch without auth).
            for token, status in (("wrong", 401), ("s3cret", 200)):
                r = httpx.patch(
                    f"{s.url}/api/run",
                    json={"speed": 0.75},
                    headers={"X-Grasplab-Token": token},
                    timeout=10.0,
                )
                assert r.status_code == status, r.text
            assert anon.run()["speed"] == 0.75
    finally:
        out = stop_server(s)
    assert s.proc.returncode == 0 and "grasplab: stopped" in out
    for url in (s.url, s.viser_url):
        with pytest.raises(httpx.ConnectError):
            httpx.get(url, timeout=2.0)


@pytest.mark.slow
def test_a_recorded_session_replays_headless_bit_for_bit(lab: Lab, tmp_path: Path) -> None:
    import subprocess
    import sys

    from grasplab.app.live.session import Session, replay

    lab.reset()
    lab.set_recording(True)
    wait_for(lab, lambda s: s["grasp"]["released"], timeout=30.0)
    lab.set_grip(2.0)  # grip change
    lab.set_params(kd_ns_per_m=1200.0)
    lab.perturb("push", distance_m=0.008)
    time.sleep(0.6)
    assert lab.set_controller("hierarchical")["switch"] == "handed over"
    time.sleep(0.5)
    lab.set_recording(False)
    live = lab.telemetry(every=1, max_rows=120_000).rows  # this episode, from its first tick
    session = Session.from_dict(lab.session())
    kinds = [c.kind for _, c in session.commands]
    for k in ("reset", "set_grip", "set_params", "perturb", "set_controller"):
        assert k in kinds
    result = replay(session)
    assert result.errors == []
    # The episode began at the reset's tick: the same rows from there, to the last bit.
    start = max(t for t, c in session.commands if c.kind == "reset")
    replayed = result.rows[start : start + len(live)]
    assert len(live) > 4000 and np.array_equal(replayed, live)
    assert result.lab.controller_name == "hierarchical"
    # The command line replays the file as well.
    path = lab.save_session(tmp_path / "session.json")
    p = subprocess.run(
        [sys.executable, "-m", "grasplab.app.cli", "replay", str(path), "--json"],
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    assert json.loads(p.stdout)["controller"] == "hierarchical"


def test_non_finite_numbers_go_out_as_null_in_valid_json() -> None:
    """JSON has no NaN: a state entry not yet defined must not make the body unreadable to
    a strict parser (JavaScript's JSON.parse, jq)."""
    from grasplab.app.web.routes.common import json_response

    body = json_response({"a": float("nan"), "b": [1.5, float("inf")], "c": {"d": -float("inf")}})
    assert json.loads(bytes(body.body), parse_constant=_refuse) == {
        "a": None,
        "b": [1.5, None],
        "c": {"d": None},
    }


def _refuse(name: str) -> None:
    raise AssertionError(f"{name} in a JSON body")


def test_a_full_trial_queue_answers_429_naming_the_limit() -> None:
    """Past the queue's bound a trial is refused with 429 (and says the bound), not queued
    without end; the lab answers meanwhile."""
    from grasplab.app.batch.jobs import TrialJobs

    s = start_server()
    try:
        body = {"controller": "parallel", "pushes": 0, "duration_s": 120.0}
        codes = []
        for _ in range(TrialJobs.MAX_QUEUED + 2):
            r = httpx.post(f"{s.url}/api/trials", json=body, timeout=30.0)
            codes.append(r.status_code)
        assert codes[: TrialJobs.MAX_QUEUED] == [202] * TrialJobs.MAX_QUEUED
        assert codes[TrialJobs.MAX_QUEUED :] == [429, 429]
        assert f"at most {TrialJobs.MAX_QUEUED}" in r.json()["detail"]
        assert httpx.get(f"{s.url}/api/state", timeout=10.0).json()["health"]["ticks"] > 0
    finally:
        stop_server(s)
