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

import hashlib
import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from grasplab.app.rig import SERIES_COLUMNS
from grasplab.sim.hand import SENSED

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
    """Every body's pose at one time (app.live.history.Frame's fields), with the contacts
    (sim.contacts' rows) and each sensed pad's taxels (sim.tactile) where they were kept."""

    time_s: float
    body_pos: np.ndarray
    body_quat: np.ndarray  # wxyz
    contacts: list[dict[str, object]] | None = None
    taxels_n: np.ndarray | None = None  # (sensed pads, N_TAXELS), N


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


def _add(
    w: Any,
    channels: dict[str, int],
    topic: str,
    t_s: float,
    msg: dict[str, Any],
    counts: dict[str, int],
) -> None:
    """One JSON message on topic (its channel registered at its first message)."""
    if topic not in channels:
        schema = w.register_schema(f"grasplab{topic.replace('/', '.')}", "jsonschema", b"{}")
        channels[topic] = w.register_channel(topic, "json", schema)
    w.add_message(channels[topic], _ns(t_s), json.dumps(msg).encode(), _ns(t_s))
    counts[topic] = counts.get(topic, 0) + 1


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
        frames: dict[str, int] = {}  # the per-frame JSON topics' channels, made when first used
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
            if p.contacts is not None:
                _add(w, frames, "/hand/contacts", p.time_s, {"contacts": p.contacts}, counts)
            if p.taxels_n is not None:
                pads = {f: p.taxels_n[k].tolist() for k, f in enumerate(SENSED)}
                _add(w, frames, "/hand/tactile", p.time_s, pads, counts)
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
