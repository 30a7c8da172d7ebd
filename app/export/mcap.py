"""A recording as MCAP, for Foxglove, PlotJuggler and any MCAP reader (issue 25).

Topics on Foxglove's conventions: the full-rate series as JSON messages grouped by what they
measure (`/hand/fingertip_force`, `/hand/slider_position`, `/hand/slip`: Foxglove and
PlotJuggler plot their numeric fields), every body's pose on `/tf` (foxglove.FrameTransforms,
quaternions x, y, z, w), the lab's events on `/events` (foxglove.Log). Log times are
simulated time. The file describes itself: metadata `grasplab` (version, seed, ticks, the
trajectory's hash) and attachments (the session or trial that re-simulates it, the scene's
MJCF), so `grasplab replay FILE.mcap` re-runs it and says whether the hash matches.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import tempfile
from collections.abc import Sequence
from concurrent.futures import Executor, Future
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from grasplab import __version__
from grasplab.app.batch.protocol import Trial
from grasplab.app.batch.trial import TrialResult
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.live.engine import Engine
from grasplab.app.live.history import Frame
from grasplab.app.live.lab import LiveLab
from grasplab.app.live.records import ConflictError
from grasplab.app.live.session import Replay, Session
from grasplab.app.rig import SERIES_COLUMNS

FORMAT = "grasplab-mcap/1"
SESSION_ATTACHMENT = "session.json"  # a live session's (app.live.session), or
TRIAL_ATTACHMENT = "trial.json"  # a trial's spec (app.batch.trialspec): what re-runs it
SCENE_ATTACHMENT = "scene.mjcf.xml"
LOG_INFO = 2  # foxglove.Log level INFO
QUIET_KINDS = ("set_run", "step", "set_recording")  # run controls: not the trajectory's

# Topic -> {field: series column}: the dashboard's three charts.
TOPICS: dict[str, dict[str, str]] = {
    "/hand/fingertip_force": {
        **{f"{f}_n": f"force_{f}_n" for f in ("thumb", "index", "middle")},
        **{f"{f}_ref_n": f"force_ref_{f}_n" for f in ("thumb", "index", "middle")},
        **{f"{f}_true_n": f"true_normal_{f}_n" for f in ("thumb", "index", "middle")},
    },
    "/hand/slider_position": {
        **{d: f"pos_{d}" for d in ("index", "middle", "thumb_fe", "thumb_aa", "ring_little")},
        **{
            f"{d}_ref": f"pos_ref_{d}"
            for d in ("index", "middle", "thumb_fe", "thumb_aa", "ring_little")
        },
    },
    "/hand/slip": {
        "signal": "slip_signal",
        "e_s_m": "slip_integral_m",
        "probe_travel_m": "probe_travel_m",
        "object_slip_m": "object_slip_m",
    },
}


def trajectory_hash(rows: np.ndarray) -> str:
    """The rows' SHA-256 as little-endian float64: the same on any machine."""
    return hashlib.sha256(np.ascontiguousarray(rows, dtype="<f8").tobytes()).hexdigest()


@dataclass(frozen=True)
class Pose:
    """Every body's pose at one time (app.live.history.Frame's fields)."""

    time_s: float
    body_pos: np.ndarray
    body_quat: np.ndarray  # wxyz


@dataclass(frozen=True)
class Recording:
    """What a file holds: the series rows (SERIES_COLUMNS), the poses, events as (time_s,
    kind, message), the session (or trial spec) that re-simulates it and where its rows
    start in it."""

    rows: np.ndarray
    poses: Sequence[Pose]
    body_names: Sequence[str]
    events: Sequence[tuple[float, str, str]]
    session: dict[str, Any]  # a Session's to_dict(), or a TrialSpec's fields (trial=True)
    first_tick: int
    seed: int
    version: str
    mjcf: str
    trial: bool = False


def _ns(t: float) -> int:
    return round(t * 1e9)


def _stamp(t: float) -> dict[str, int]:
    ns = _ns(t)
    return {"sec": ns // 1_000_000_000, "nsec": ns % 1_000_000_000}


def _object_schema(title: str, fields: Sequence[str]) -> bytes:
    props = {f: {"type": "number"} for f in fields}
    return json.dumps({"title": title, "type": "object", "properties": props}).encode()


_TRANSFORMS_SCHEMA = {
    "title": "foxglove.FrameTransforms",
    "type": "object",
    "properties": {
        "transforms": {
            "type": "array",
            "items": {
                "type": "object",
                "properties": {
                    "timestamp": {"type": "object"},
                    "parent_frame_id": {"type": "string"},
                    "child_frame_id": {"type": "string"},
                    "translation": {"type": "object"},
                    "rotation": {"type": "object"},
                },
            },
        }
    },
}
_LOG_SCHEMA = {
    "title": "foxglove.Log",
    "type": "object",
    "properties": {
        "timestamp": {"type": "object"},
        "level": {"type": "integer"},
        "message": {"type": "string"},
        "name": {"type": "string"},
        "file": {"type": "string"},
        "line": {"type": "integer"},
    },
}


def _mcap() -> Any:
    try:
        import mcap.reader
        import mcap.writer
    except ImportError:
        raise RuntimeError(
            "MCAP export needs the mcap package: pip install 'grasplab[export]'"
        ) from None
    return mcap


def write(path: str | Path, rec: Recording, extra: dict[str, str] | None = None) -> dict[str, Any]:
    """Write rec as MCAP (zstd chunks), extra in its grasplab metadata; what was written
    (topics and message counts, size, the metadata)."""
    Writer = _mcap().writer.Writer

    col = {c: i for i, c in enumerate(SERIES_COLUMNS)}
    counts: dict[str, int] = {}
    with open(path, "wb") as fh:
        w = Writer(fh)
        w.start(profile="", library=f"grasplab {rec.version}")
        series = []
        for topic, names in TOPICS.items():
            schema = w.register_schema(
                f"grasplab{topic.replace('/', '.')}",
                "jsonschema",
                _object_schema(topic, list(names)),
            )
            cid = w.register_channel(topic, "json", schema)
            series.append((cid, topic, [(k, col[c]) for k, c in names.items()]))
        t_col = col["time_s"]
        for row in rec.rows:
            t = _ns(float(row[t_col]))
            for cid, topic, fields in series:
                msg = {k: float(row[i]) for k, i in fields}
                w.add_message(cid, t, json.dumps(msg).encode(), t)
                counts[topic] = counts.get(topic, 0) + 1
        tf = w.register_channel(
            "/tf",
            "json",
            w.register_schema(
                "foxglove.FrameTransforms", "jsonschema", json.dumps(_TRANSFORMS_SCHEMA).encode()
            ),
        )
        for p in rec.poses:
            stamp = _stamp(p.time_s)
            transforms = [
                {
                    "timestamp": stamp,
                    "parent_frame_id": "world",
                    "child_frame_id": name,
                    "translation": dict(zip("xyz", map(float, p.body_pos[b]), strict=True)),
                    "rotation": dict(zip("wxyz", map(float, p.body_quat[b]), strict=True)),
                }
                for b, name in enumerate(rec.body_names)
                if b > 0  # the world body is the frame itself
            ]
            w.add_message(
                tf, _ns(p.time_s), json.dumps({"transforms": transforms}).encode(), _ns(p.time_s)
            )
            counts["/tf"] = counts.get("/tf", 0) + 1
        log = w.register_channel(
            "/events",
            "json",
            w.register_schema("foxglove.Log", "jsonschema", json.dumps(_LOG_SCHEMA).encode()),
        )
        for t_s, kind, message in rec.events:
            entry = {
                "timestamp": _stamp(t_s),
                "level": LOG_INFO,
                "message": message,
                "name": kind,
                "file": "",
                "line": 0,
            }
            w.add_message(log, _ns(t_s), json.dumps(entry).encode(), _ns(t_s))
            counts["/events"] = counts.get("/events", 0) + 1
        meta = {
            "format": FORMAT,
            "version": rec.version,
            "seed": str(rec.seed),
            "ticks": str(len(rec.rows)),
            "first_tick": str(rec.first_tick),
            "columns": ",".join(SERIES_COLUMNS),
            "trajectory_sha256": trajectory_hash(rec.rows),
            **(extra or {}),
        }
        w.add_metadata("grasplab", meta)
        w.add_attachment(
            0,
            0,
            TRIAL_ATTACHMENT if rec.trial else SESSION_ATTACHMENT,
            "application/json",
            json.dumps(rec.session).encode(),
        )
        w.add_attachment(0, 0, SCENE_ATTACHMENT, "application/xml", rec.mjcf.encode())
        w.finish()
    return {"path": str(path), "bytes": Path(path).stat().st_size, "messages": counts, **meta}


def _events(
    events: list[tuple[float, str, str]], session: Session, rows: np.ndarray, first_tick: int
) -> list[tuple[float, str, str]]:
    """The lab's events within the rows' times, with the commands applied meanwhile (pushes,
    law switches, gains, drags: at the time of their tick), in time order."""
    t0, t1 = (float(rows[0, 0]), float(rows[-1, 0])) if len(rows) else (0.0, -1.0)
    out = [e for e in events if t0 <= e[0] <= t1]
    for tick, cmd in session.commands:
        if first_tick <= tick < first_tick + len(rows) and cmd.kind not in QUIET_KINDS:
            fields = {k: v for k, v in cmd.to_dict().items() if k != "kind"}
            out.append((float(rows[tick - first_tick, 0]), cmd.kind, json.dumps(fields)))
    return sorted(out, key=lambda e: e[0])


def from_replay(
    result: Replay, session: Session, first_tick: int = 0, ticks: int | None = None
) -> Recording:
    """The recording of a replayed session's ticks [first_tick, first_tick + ticks): its rows,
    the poses kept meanwhile, the events of that stretch."""
    end = len(result.rows) if ticks is None else first_tick + ticks
    return _recording(result.lab, session, result.rows[first_tick:end], result.frames, first_tick)


def live_recording(engine: Engine, lane: Executor) -> Future[bytes]:
    """The live lab's recording as MCAP, written in lane (a worker): the rows and the poses
    kept while it ran, the events and commands of its stretch, the session to replay it.

    Raises:
        ConflictError: nothing recorded.
    """
    session = engine.session()
    first = engine.recorded_from
    rows = engine.recorded()[: max(0, session.ticks - first)]  # what the session covers
    if len(rows) == 0:
        raise ConflictError("recording: nothing recorded; PUT /api/recording first")
    rec = _recording(engine.lab, session, rows, engine.recorded_poses(), first)
    return lane.submit(to_bytes, rec)


def _recording(
    lab: LiveLab, session: Session, rows: np.ndarray, frames: Sequence[Frame], first_tick: int
) -> Recording:
    end = first_tick + len(rows)
    with lab.lock:
        events = [(e.time_s, e.kind, e.message) for e in lab.events]
    release = lab.rig.release_s  # the scene letting go of the object (the last episode's)
    if release is not None:
        events.append((release, "release", "the scene let go of the object"))
    model = lab.rig.world.model
    return Recording(
        rows=rows,
        poses=[
            Pose(f.time_s, f.body_pos, f.body_quat) for f in frames if first_tick < f.tick <= end
        ],
        body_names=[model.body(b).name for b in range(model.nbody)],
        events=_events(events, session, rows, first_tick),
        session=session.to_dict(),
        first_tick=first_tick,
        seed=int(session.start["seed"]),
        version=session.version,
        mjcf=lab.rig.world.xml,
    )


def to_bytes(rec: Recording) -> bytes:
    """rec as an MCAP file's bytes (in a worker: 4 messages a tick take a while)."""
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "recording.mcap"
        write(path, rec)
        return path.read_bytes()


def from_trial(result: TrialResult) -> Recording:
    """A recorded trial (run_trial(spec, record=True)): its series, poses, release and each
    perturbation's slip event, and its spec, which re-runs it."""
    assert result.series is not None, "run the trial with record=True"
    rows = np.column_stack([result.series[c] for c in SERIES_COLUMNS])
    events = [
        (e.onset_s, "perturbation", json.dumps(e.to_dict())) for e in result.perturbation_events
    ]
    if result.release_s is not None:
        events.append((result.release_s, "release", "the scene let go of the object"))
    world = Trial.from_spec(result.spec).world  # the trial's own scene, as it ran
    return Recording(
        rows=rows,
        poses=[Pose(t, p, q) for t, p, q in result.poses],
        body_names=[world.model.body(b).name for b in range(world.model.nbody)],
        events=sorted(events, key=lambda e: e[0]),
        session=dataclasses.asdict(result.spec),
        first_tick=0,
        seed=result.spec.seed,
        version=__version__,
        mjcf=world.xml,
        trial=True,
    )


def trial_spec(fields: dict[str, Any]) -> TrialSpec:
    """A trial spec from its fields as JSON wrote them (lists back to tuples)."""
    types = {f.name: str(f.type) for f in dataclasses.fields(TrialSpec)}
    values: dict[str, Any] = {
        k: tuple(v) if isinstance(v, list) and "tuple" in types.get(k, "") else v
        for k, v in fields.items()
    }
    spec = TrialSpec(**values)
    spec.validate()
    return spec


@dataclass(frozen=True)
class Written:
    """A file read back: its grasplab metadata and what re-runs it (a session, or a trial)."""

    meta: dict[str, str]
    session: dict[str, Any] | None
    trial: dict[str, Any] | None


def read(path: str | Path) -> Written:
    """The metadata and the session (or trial spec) of a grasplab MCAP file.

    Raises:
        ValueError: not a grasplab recording (no `grasplab` metadata, nothing to re-run).
    """
    with open(path, "rb") as fh:
        reader = _mcap().reader.make_reader(fh)
        meta = next(
            (dict(m.metadata) for m in reader.iter_metadata() if m.name == "grasplab"), None
        )
        attached = {
            a.name: json.loads(a.data)
            for a in reader.iter_attachments()
            if a.name.endswith(".json")
        }
    session, trial = attached.get(SESSION_ATTACHMENT), attached.get(TRIAL_ATTACHMENT)
    if meta is None or meta.get("format") != FORMAT or (session is None and trial is None):
        raise ValueError(
            f"{path}: not a {FORMAT} recording (no grasplab metadata, or nothing to re-run)"
        )
    return Written(meta, session, trial)
