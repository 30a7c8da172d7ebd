"""Recordings as MCAP (issue 25): read back with the format's own reader (topics, schemas,
message counts, log times, metadata, attachments), re-simulated from the file to the same
trajectory hash, and a live recording with a push downloaded and replayed to its hash."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import httpx
import numpy as np
import pytest
from mcap.reader import make_reader

from grasplab.app.cli import main
from grasplab.app.export import mcap, recordings
from grasplab.app.live.commands import Perturb
from grasplab.app.live.history import FRAME_TICKS
from grasplab.app.live.lab import LiveLab
from grasplab.app.live.session import Session, replay
from grasplab.sim.scene import SceneConfig
from grasplab.sim.world import World
from tests.conftest import start_server, stop_server, wait_for

TICKS = 3000  # 1.5 s: the hand closes, the cup is released and pushed


@pytest.fixture(scope="module")
def session_file(tmp_path_factory: pytest.TempPathFactory) -> Path:
    lab = LiveLab()
    for n in range(TICKS):
        if n == 2200:
            lab.apply(Perturb(type="push", spec={}))
        lab.tick()
    path = tmp_path_factory.mktemp("export") / "session.json"
    path.write_text(Session.of(lab).to_json())
    return path


def _read(path: Path) -> tuple[dict[str, list[int]], dict[str, str], dict[str, str], set[str]]:
    """Per topic its log times; the schema of each topic; the metadata; the attachments."""
    times: dict[str, list[int]] = {}
    schemas: dict[str, str] = {}
    with open(path, "rb") as fh:
        reader = make_reader(fh)
        for schema, channel, message in reader.iter_messages():
            times.setdefault(channel.topic, []).append(message.log_time)
            schemas[channel.topic] = schema.name if schema else ""
        meta = next(dict(m.metadata) for m in reader.iter_metadata() if m.name == "grasplab")
        attached = {a.name for a in reader.iter_attachments()}
    return times, schemas, meta, attached


def test_a_replayed_session_exports_as_mcap_that_its_reader_reads(
    session_file: Path, tmp_path: Path
) -> None:
    out = tmp_path / "run.mcap"
    assert main(["replay", str(session_file), "--record", str(out)]) == 0
    times, schemas, meta, attached = _read(out)
    for topic in mcap.TOPICS:
        assert len(times[topic]) == TICKS  # one message a tick, at 2 kHz
        assert np.all(np.diff(times[topic]) > 0)  # simulated time, rising
    assert schemas["/tf"] == "foxglove.FrameTransforms"
    assert len(times["/tf"]) == TICKS // FRAME_TICKS  # every body's pose every 20 ms
    assert schemas["/events"] == "foxglove.Log" and len(times["/events"]) == 2  # release, push
    assert len(times["/hand/contacts"]) == len(times["/hand/tactile"]) == len(times["/tf"])
    with open(out, "rb") as fh:  # the pads' 12 taxels each, the held cup's load in them
        *_, last = make_reader(fh).iter_messages(topics=["/hand/tactile"])
    pads = json.loads(last[2].data)
    assert set(pads) == {"thumb", "index", "middle"} and all(len(v) == 12 for v in pads.values())
    assert all(max(v) > 0.0 for v in pads.values())
    assert meta["format"] == mcap.FORMAT and meta["ticks"] == str(TICKS) and meta["seed"] == "0"
    assert meta["columns"].split(",")[0] == "time_s"
    assert attached == {mcap.SESSION_ATTACHMENT, mcap.SCENE_ATTACHMENT}
    rows = replay(Session.from_dict(json.loads(session_file.read_text()))).rows
    assert meta["trajectory_sha256"] == mcap.trajectory_hash(rows)
    with open(out, "rb") as fh:  # a force message holds the tick's numbers
        _, _, first = next(make_reader(fh).iter_messages(topics=["/hand/fingertip_force"]))
    assert set(json.loads(first.data)) == set(mcap.TOPICS["/hand/fingertip_force"])


def test_replaying_an_mcap_resimulates_it_and_checks_the_hash(
    session_file: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "run.mcap"
    session = Session.from_dict(json.loads(session_file.read_text()))
    rec = recordings.from_replay(replay(session), session)
    mcap.write(out, rec)
    assert main(["replay", str(out), "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["hash_matches"] is True and summary["ticks"] == TICKS
    # The control: a file whose rows are not what the session gives fails the check.
    rows = rec.rows.copy()
    rows[-1, 4] += 1e-9
    bad = tmp_path / "bad.mcap"
    mcap.write(bad, dataclasses.replace(rec, rows=rows))
    assert main(["replay", str(bad), "--json"]) == 1
    assert json.loads(capsys.readouterr().out)["hash_matches"] is False
    assert main(["replay", str(session_file.with_suffix(".mcap"))]) != 0  # no such file


def test_a_recorded_trial_reruns_from_its_file_to_the_same_hash(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "trial.mcap"
    args = ["--object", "cup", "--preset", "seed000", "--pushes", "1", "--duration", "2.0"]
    assert main(["trial", *args, "--seed", "3", "--record", str(out)]) == 0
    capsys.readouterr()
    times, _, meta, attached = _read(out)
    assert attached == {mcap.TRIAL_ATTACHMENT, mcap.SCENE_ATTACHMENT} and meta["seed"] == "3"
    assert len(times["/hand/fingertip_force"]) == int(meta["ticks"]) == 4000
    assert len(times["/tf"]) == 4000 // FRAME_TICKS
    assert main(["replay", str(out), "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    assert again["trial"] is True and again["hash_matches"] is True


@pytest.mark.slow
def test_a_live_recording_with_a_push_downloads_as_mcap_and_replays_to_its_hash(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    from grasplab.client import Lab

    served = start_server()
    try:
        with Lab(served.url) as lab:
            wait_for(lab, lambda s: s["grasp"]["released"])
            assert lab.request("GET", "/api/recording").get("rows") == 0
            with pytest.raises(Exception, match="nothing recorded"):
                lab.request("GET", "/api/recording.mcap")
            lab.set_recording(True)
            lab.perturb("push")
            wait_for(lab, lambda s: lab.recording()["rows"] > 3000)
            lab.set_recording(False)
            r = httpx.get(f"{served.url}/api/recording.mcap", timeout=120.0)
            assert r.status_code == 200
        out = tmp_path / "live.mcap"
        out.write_bytes(r.content)
        times, _, meta, _ = _read(out)
        assert len(times["/hand/slip"]) == int(meta["ticks"]) > 3000
        assert len(times["/tf"]) >= int(meta["ticks"]) // FRAME_TICKS - 1  # the poses kept
        kinds = set()
        with open(out, "rb") as fh:
            for _, _, m in make_reader(fh).iter_messages(topics=["/events"]):
                kinds.add(json.loads(m.data)["name"])
        assert "perturb" in kinds
        assert main(["replay", str(out), "--json"]) == 0
        assert json.loads(capsys.readouterr().out)["hash_matches"] is True
        # Recorded in one scene, downloaded after a change to another of fewer bodies: the
        # poses keep the recorded scene's bodies (this answered 500 in a contract run).
        with Lab(served.url) as lab:
            lab.set_recording(True)
            wait_for(lab, lambda s: lab.recording()["rows"] > 400)
            lab.set_scene("egg", "tri")  # the recording ends with the cup's episode
            r = httpx.get(f"{served.url}/api/recording.mcap", timeout=120.0)
        assert r.status_code == 200, r.text
        out.write_bytes(r.content)
        with open(out, "rb") as fh:
            *_, last = make_reader(fh).iter_messages(topics=["/tf"])
        names = {t["child_frame_id"] for t in json.loads(last[2].data)["transforms"]}
        cup = World.build(SceneConfig("cup", "tri")).model
        assert names == {cup.body(b).name for b in range(1, cup.nbody)}  # the cup's, not the egg's
    finally:
        stop_server(served)
