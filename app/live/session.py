"""A live session as data (seed, start settings, the log of applied commands) and its replay.

`GET /api/session` downloads one; `grasplab replay FILE` re-runs it headless: the same
commands at the same ticks, so the same trajectory, bit for bit.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from grasplab import __version__
from grasplab.app.live import commands as c
from grasplab.app.live.history import FRAME_TICKS, Frame
from grasplab.app.rig import SERIES_COLUMNS
from grasplab.core.params import ParamError

if TYPE_CHECKING:
    from grasplab.app.live.lab import LiveLab

FORMAT = "grasplab-session/1"
START_KEYS = ("object", "grasp", "controller", "slip", "seed", "pose_model")


@dataclass(frozen=True)
class Session:
    """Everything that decides a live run's trajectory.

    Attributes:
        start: the lab's start settings (object, grasp, controller, slip, seed, pose_model).
        commands: (tick, command): each applied before that tick (counted from the start).
        ticks: ticks run when the session was taken.
    """

    start: dict[str, Any]
    commands: tuple[tuple[int, c.Command], ...] = ()
    ticks: int = 0
    version: str = field(default=__version__)

    @staticmethod
    def of(lab: LiveLab) -> Session:
        return Session(dict(lab.start), tuple(lab.log), lab.ticks)

    def to_dict(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "version": self.version,
            "start": self.start,
            "ticks": self.ticks,
            "commands": [{"tick": t, **cmd.to_dict()} for t, cmd in self.commands],
        }

    def to_json(self) -> str:
        return json.dumps(self.to_dict())

    @staticmethod
    def from_dict(d: Any) -> Session:
        """Raises ParamError naming what is wrong with a session file."""
        if not isinstance(d, dict) or d.get("format") != FORMAT:
            raise ParamError(f"session: not a {FORMAT} file")
        start = d.get("start")
        if not isinstance(start, dict) or set(start) != set(START_KEYS):
            raise ParamError(f"session: start must name exactly {', '.join(START_KEYS)}")
        cmds = []
        for i, entry in enumerate(d.get("commands", [])):
            body = dict(entry)
            tick = body.pop("tick", None)
            if not isinstance(tick, int) or tick < 0:
                raise ParamError(f"session: command {i} has no tick")
            cmds.append((tick, c.from_dict(body)))
        ticks = d.get("ticks")
        if not isinstance(ticks, int) or ticks < 0:
            raise ParamError("session: ticks must be a whole number")
        return Session(start, tuple(cmds), ticks, str(d.get("version", "")))


@dataclass
class Replay:
    """A replayed session: every tick's row of SERIES_COLUMNS, and the lab at the end."""

    rows: np.ndarray
    lab: LiveLab
    errors: list[str]
    frames: list[Frame] = field(default_factory=list)  # every body's pose every FRAME_TICKS


def replay(session: Session) -> Replay:
    """Re-run a session headless: each command applied before the tick it was applied
    before live, then the tick. Commands that failed live fail again (they are not logged,
    so none should); run controls (pause, speed, steps, recording) do nothing here."""
    from grasplab.app.live.lab import LiveLab

    s = session.start
    lab = LiveLab(s["object"], s["grasp"], s["controller"], s["slip"], s["seed"], s["pose_model"])
    rows = np.zeros((session.ticks, len(SERIES_COLUMNS)))
    pending = list(session.commands)
    errors: list[str] = []
    frames: list[Frame] = []
    i = 0
    for n in range(session.ticks):
        while i < len(pending) and pending[i][0] == n:
            cmd = pending[i][1]
            i += 1
            if isinstance(cmd, c.SetRun | c.Step | c.SetRecording):
                continue
            try:
                lab.apply(cmd)
            except ParamError as e:
                errors.append(f"tick {n}: {cmd.kind}: {e}")
        lab.tick()
        lab.rig.write_row(rows[n])
        if lab.ticks % FRAME_TICKS == 0:
            frames.append(lab.history.frames[-1])  # the frame the tick just kept
    return Replay(rows, lab, errors, frames)
