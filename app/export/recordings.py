"""What a recording holds, from where it exists: a replayed session, the live lab's
recording, a recorded trial (app.export.mcap writes it)."""

from __future__ import annotations

import dataclasses
import json
import tempfile
from collections.abc import Sequence
from concurrent.futures import Executor, Future
from pathlib import Path
from typing import Any

import numpy as np

from grasplab import __version__
from grasplab.app.batch.protocol import Trial
from grasplab.app.batch.trial import TrialResult
from grasplab.app.batch.trialspec import TrialSpec
from grasplab.app.export.mcap import QUIET_KINDS, Pose, Recording, write
from grasplab.app.live.engine import Engine
from grasplab.app.live.history import Frame
from grasplab.app.live.lab import LiveLab
from grasplab.app.live.records import ConflictError
from grasplab.app.live.session import Replay, Session
from grasplab.app.rig import SERIES_COLUMNS
from grasplab.sim.world import World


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
    frames = engine.recorded_poses()
    rec = _recording(engine.lab, session, rows, frames, first, engine.recorded_world)
    return lane.submit(to_bytes, rec)


def _recording(
    lab: LiveLab,
    session: Session,
    rows: np.ndarray,
    frames: Sequence[Frame],
    first_tick: int,
    world: World | None = None,
) -> Recording:
    """world: the recorded scene (the lab's now, if not given)."""
    world = world or lab.rig.world
    end = first_tick + len(rows)
    with lab.lock:
        events = [(e.time_s, e.kind, e.message) for e in lab.events]
    release = lab.rig.release_s  # the scene letting go of the object (the last episode's)
    if release is not None:
        events.append((release, "release", "the scene let go of the object"))
    model = world.model
    return Recording(
        rows=rows,
        poses=[
            Pose(f.time_s, f.body_pos, f.body_quat, f.contacts.rows(), f.taxels_n)
            for f in frames
            if first_tick < f.tick <= end
        ],
        body_names=[model.body(b).name for b in range(model.nbody)],
        events=_events(events, session, rows, first_tick),
        session=session.to_dict(),
        first_tick=first_tick,
        seed=int(session.start["seed"]),
        version=session.version,
        mjcf=world.xml,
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
