"""The live lab's recent past: poses to scrub back through, checkpoints to fork from.

The engine does not rewind. Every FRAME_TICKS it keeps the bodies' poses, the contacts and
the taxels (the 3D view and the charts scrub through them, issue 24 item 4), and every
CHECKPOINT_TICKS, and right after any command that changes the lab, a checkpoint: MuJoCo's
whole MjData (mj_copyData: the state, the warm start and every derived quantity the next
tick reads) and a deep copy of the rig's Python state (law, detector, filters, the sensors'
random generator). "Continue from here" (the Fork command) restores the latest checkpoint at
or before the chosen tick and re-runs the ticks between, which hold no command but drags (a
changing command checkpoints after itself), so the fork starts from exactly the state the run
had there; logged, it replays too.
"""

from __future__ import annotations

import collections
import copy
import threading
from dataclasses import dataclass
from typing import Any, Protocol

import mujoco
import numpy as np

from grasplab.app.live.commands import Command, Fork, SetDrag, SetRecording, SetRun, Step
from grasplab.app.live.readers import contact_reader, tactile_reader
from grasplab.app.live.records import ConflictError
from grasplab.app.rig import Rig
from grasplab.sim.contacts import Contacts

HISTORY_S = 60.0  # simulated time kept behind the newest tick
FRAME_TICKS = 40  # a pose frame every 20 ms at 2 kHz: above the viewer's 40 Hz pose rate
CHECKPOINT_TICKS = 1000  # a fork re-runs at most 0.5 s of ticks to reach its tick
MAX_CHECKPOINTS = 400  # under slider drags (a checkpoint per change), the oldest go first
# Commands a fork may re-run between a checkpoint and its tick: they touch nothing but the
# world's drag (or the run), so they take no checkpoint of their own.
QUIET = (SetDrag, SetRun, Step, SetRecording)
# The lab-level settings a checkpoint holds beside the rig (the sliders' values then).
SETTINGS = (
    "params",
    "slip_params",
    "slip_enabled",
    "controller_name",
    "preset",
    "references_cmd",
)


class LiveLab(Protocol):
    """What the history reads and restores of app.live.lab.LiveLab (which imports this
    module), beside the SETTINGS it sets back."""

    rig: Rig
    ticks: int
    log: list[tuple[int, Command]]


@dataclass(frozen=True)
class Frame:
    """The bodies' poses before tick `tick` (counted from the session's start)."""

    tick: int
    time_s: float
    body_pos: np.ndarray  # (nbody, 3), m, world frame
    body_quat: np.ndarray  # (nbody, 4), wxyz
    contacts: Contacts  # the hand-object contacts then (sim.contacts)
    taxels_n: np.ndarray  # (sensed pads, N_TAXELS), N (sim.tactile)


@dataclass
class Checkpoint:
    tick: int
    time_s: float
    after_commands: bool  # taken after the commands applied before `tick`, not before them
    rig: Rig
    data: mujoco.MjData
    settings: dict[str, Any]


class History:
    """Frames and checkpoints of the current episode (a fork keeps those before its tick).
    The engine thread writes; the viewer reads frames under the lock."""

    def __init__(self) -> None:
        self.lock = threading.Lock()
        self.frames: collections.deque[Frame] = collections.deque()
        self.checkpoints: collections.deque[Checkpoint] = collections.deque()
        self._spare: list[mujoco.MjData] = []  # MjData of dropped checkpoints, reused
        self._model: mujoco.MjModel | None = None
        self._shared: dict[int, Any] = {}
        self.checkpoint_due = False  # a command changed the lab before this tick
        self._fresh = True  # an episode began: checkpoint at the next boundary

    # --- recording (engine thread) ------------------------------------------------------

    def before_tick(self, lab: LiveLab) -> None:
        """At a tick boundary, after its commands: a checkpoint if one changed the lab."""
        if self.checkpoint_due:
            self.checkpoint_due = False
            self._checkpoint(lab, after_commands=True)

    def after_tick(self, lab: LiveLab) -> None:
        """At the next boundary, before its commands: a frame, and the periodic checkpoint
        (and the first of an episode: a divergence starts one inside a tick)."""
        tick, w = lab.ticks, lab.rig.world
        if tick % FRAME_TICKS == 0:
            d = w.data
            contacts = contact_reader(w).read(d)  # read only: no mj_forward, no change
            taxels = tactile_reader(w).read(d, contacts)
            frame = Frame(tick, w.time_s, d.xpos.copy(), d.xquat.copy(), contacts, taxels)
            with self.lock:
                self.frames.append(frame)
                while frame.time_s - self.frames[0].time_s > HISTORY_S:
                    self.frames.popleft()
        if tick % CHECKPOINT_TICKS == 0 or self._fresh:
            self._fresh = False
            self._checkpoint(lab, after_commands=False)

    def _checkpoint(self, lab: LiveLab, after_commands: bool) -> None:
        rig, w = lab.rig, lab.rig.world
        if w.model is not self._model:  # a new scene: new MjData shapes and shared objects
            self.clear()
            self._model, self._spare = w.model, []
            self._shared = _mujoco_objects(rig)
        data = self._spare.pop() if self._spare else mujoco.MjData(w.model)
        mujoco.mj_copyData(data, w.model, w.data)
        settings = {name: copy.copy(getattr(lab, name)) for name in SETTINGS}  # params: a dict
        saved = copy.deepcopy(rig, dict(self._shared))
        self.checkpoints.append(
            Checkpoint(lab.ticks, w.time_s, after_commands, saved, data, settings)
        )
        oldest = self.frames[0].tick if self.frames else lab.ticks
        while len(self.checkpoints) > MAX_CHECKPOINTS or (
            len(self.checkpoints) > 1 and self.checkpoints[1].tick <= oldest
        ):
            self._spare.append(self.checkpoints.popleft().data)

    def clear(self) -> None:
        """A new episode (reset, scene, law reset, divergence): the past is another run's."""
        with self.lock:
            self.frames.clear()
        self._spare += [c.data for c in self.checkpoints]
        self.checkpoints.clear()
        self._fresh = True

    # --- reading (any thread) -----------------------------------------------------------

    def timeline(self) -> tuple[np.ndarray, np.ndarray]:
        """Every frame's tick and simulated time, oldest first."""
        with self.lock:
            frames = list(self.frames)
        return np.array([f.tick for f in frames], dtype=np.int64), np.array(
            [f.time_s for f in frames]
        )

    def span(self) -> tuple[float, float] | None:
        """The oldest and newest frame's simulated time (None: no frame yet)."""
        with self.lock:
            if not self.frames:
                return None
            return self.frames[0].time_s, self.frames[-1].time_s

    def frame_at(self, time_s: float) -> Frame | None:
        """The newest frame at or before time_s (the oldest if time_s is older); None if
        there is none."""
        with self.lock:
            frames = list(self.frames)
        if not frames:
            return None
        times = np.array([f.time_s for f in frames])
        i = max(int(np.searchsorted(times, time_s, side="right")) - 1, 0)
        return frames[i]

    # --- forking (engine thread) --------------------------------------------------------

    def fork(self, lab: LiveLab, cmd: Fork) -> Frame:
        """Restore the lab to the frame cmd names (its tick, or the newest at or before its
        time); the commands of the ticks in between are re-applied from the log.

        Raises:
            ConflictError: no such frame in the history kept (it holds the last HISTORY_S
                of the current episode, and of the branch a fork continues).
        """
        frame = self._target(cmd)
        # The newest checkpoint before the frame's tick, or at it but before its commands.
        ckpt = next(
            (
                c
                for c in reversed(self.checkpoints)
                if c.tick < frame.tick or (c.tick == frame.tick and not c.after_commands)
            ),
            None,
        )
        if ckpt is None:
            raise ConflictError(f"fork: tick {frame.tick} is older than the checkpoints kept")
        lab.rig = copy.deepcopy(ckpt.rig, dict(self._shared))
        mujoco.mj_copyData(lab.rig.world.data, lab.rig.world.model, ckpt.data)
        for name, value in ckpt.settings.items():
            setattr(lab, name, copy.copy(value))
        pending = [(t, c) for t, c in lab.log if ckpt.tick <= t < frame.tick]
        for n in range(ckpt.tick, frame.tick):
            for t, c in pending:
                if t == n and not (ckpt.after_commands and t == ckpt.tick):
                    _rerun(lab, c)
            lab.rig.tick()
            lab.rig.slip_events.take(False)  # reported when these ticks first ran
        with self.lock:
            while self.frames and self.frames[-1].tick > frame.tick:
                self.frames.pop()
        while self.checkpoints and self.checkpoints[-1].tick > frame.tick:
            self._spare.append(self.checkpoints.pop().data)
        return frame  # the Fork command, logged, checkpoints after itself (before_tick)

    def _target(self, cmd: Fork) -> Frame:
        with self.lock:
            frames = list(self.frames)
        if not frames:
            raise ConflictError("fork: the history is empty (it starts with the episode)")
        lo, hi = frames[0], frames[-1]
        if cmd.frame_tick is not None:
            found = next((f for f in frames if f.tick == cmd.frame_tick), None)
            if found is None:
                raise ConflictError(
                    f"fork: tick {cmd.frame_tick} is not a frame of the history; allowed: multiples"
                    f" of {FRAME_TICKS} from {lo.tick} to {hi.tick} in the current branch"
                )
            return found
        assert cmd.time_s is not None
        if not lo.time_s <= cmd.time_s <= hi.time_s + 1e-9:
            raise ConflictError(
                f"fork: time_s {cmd.time_s:g} is outside the history; allowed:"
                f" {lo.time_s:.3f} to {hi.time_s:.3f} s"
            )
        found = self.frame_at(cmd.time_s)
        assert found is not None
        return found


def _rerun(lab: LiveLab, cmd: Command) -> None:
    """A command of the re-run ticks, applied again without logging it."""
    if isinstance(cmd, SetDrag):
        lab.rig.world.set_drag(None if cmd.target_m is None else cmd.request())
    elif not isinstance(cmd, QUIET):  # a changing command checkpoints after itself
        raise AssertionError(f"fork: {cmd.kind} between a checkpoint and its tick")


def _mujoco_objects(rig: Rig) -> dict[int, Any]:
    """A deep copy's memo that keeps MuJoCo's model, data and every array viewing them
    shared: the copy is of the Python state; MjData is restored in place (mj_copyData)."""
    memo: dict[int, Any] = {}
    seen: set[int] = set()
    stack: list[Any] = [rig]
    while stack:
        o = stack.pop()
        if id(o) in seen:
            continue
        seen.add(id(o))
        if isinstance(o, mujoco.MjModel | mujoco.MjData):
            memo[id(o)] = o
        elif isinstance(o, np.ndarray):
            if o.base is not None and type(o.base).__name__ == "PyCapsule":  # MuJoCo's memory
                memo[id(o)] = o
        elif isinstance(o, dict):
            stack += [*o.keys(), *o.values()]
        elif isinstance(o, list | tuple | set | frozenset | collections.deque):
            stack += list(o)
        elif hasattr(o, "__dict__"):
            stack += list(vars(o).values())
    return memo
