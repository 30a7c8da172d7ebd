"""The live engine: one thread owns the lab and steps it in real time.

Every action from the GUI or the HTTP API is a command (app.live.commands) on a queue, drained
at the start of a tick; nothing else touches MjData. After each chunk of ticks the engine
publishes a snapshot and appends the chunk to the telemetry ring (DESIGN.md: a sim thread paced
to real time keeps the API responsive; a free-running one starves it through the GIL).
"""

from __future__ import annotations

import gc
import logging
import queue
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future
from typing import Any

import numpy as np

from grasplab.app.live import commands as c
from grasplab.app.live.controls import EngineControls, Job
from grasplab.app.live.history import Frame
from grasplab.app.live.lab import LIVE_SAFETY, LiveLab, build_world
from grasplab.app.live.quality import QualityWorker
from grasplab.app.live.records import (
    ConflictError,
    EngineError,
    Health,
    Snapshot,
)
from grasplab.app.live.snapshot import contact_row, take_snapshot
from grasplab.app.live.telemetry import CONTACT_COLUMNS, Telemetry
from grasplab.app.live.trace import LawTrace
from grasplab.app.rig import SERIES_COLUMNS, Rig, build_controller
from grasplab.controllers import CONTROLLERS
from grasplab.controllers.slip import SlipParams
from grasplab.sim.world import World

__all__ = ["ConflictError", "Engine", "EngineError", "Snapshot"]

log = logging.getLogger("grasplab.engine")

CHUNK_TICKS = 10  # 5 ms of simulated time between pacing sleeps
PUBLISH_PERIOD_S = 0.01  # snapshots at 100 Hz, and at once after a command
MAX_BEHIND_S = 0.2  # further behind schedule than this: skip ahead and count dropped ticks
TELEMETRY_S = 60.0
RECORDING_MAX_S = 600.0
WARM_UP_TICKS = 20  # per law, before the clock starts (Engine.warm_up)


class Engine(EngineControls):
    """The live run: a thread that drains the command queue at the start of each tick, ticks
    the lab in real time and publishes snapshots. Its public methods (EngineControls) check
    their input, enqueue a command and wait for the engine thread to apply it.

    Args:
        object_name, grasp, controller: the scene to start with.
        slip: slip prevention on.
        seed: sensor noise seed.
        pose_model: seed 001's stable-pose GMM file for the hierarchical law.
    """

    def __init__(
        self,
        object_name: str = "cup",
        grasp: str = "tri",
        controller: str = "parallel",
        slip: bool = True,
        seed: int = 0,
        pose_model: str | None = None,
    ) -> None:
        self.lab = LiveLab(object_name, grasp, controller, slip, seed, pose_model)
        self.lab.on_new_episode = self._on_new_episode
        dt = self.lab.rig.world.dt
        self.telemetry = Telemetry(SERIES_COLUMNS, int(TELEMETRY_S / dt))
        self.trace = LawTrace(int(TELEMETRY_S / PUBLISH_PERIOD_S))
        self.contact_telemetry = Telemetry(CONTACT_COLUMNS, int(TELEMETRY_S / PUBLISH_PERIOD_S))
        self.quality = QualityWorker()
        self._queue: queue.Queue[Job] = queue.Queue()
        self._wake = threading.Event()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._clock_started = threading.Event()
        self._failed: BaseException | None = None
        self._thread: threading.Thread | None = None
        self._chunk = np.zeros((CHUNK_TICKS, len(SERIES_COLUMNS)))
        self._recording: list[np.ndarray] | None = None
        self._recorded: list[np.ndarray] = []
        self._recorded_rows = 0
        self.recorded_from = 0
        self.recorded_frames: list[Frame] = []
        self.recorded_world = self.lab.rig.world
        self._paused = False
        self._speed = 1.0
        self._pending_steps = 0
        self._step_waiters: list[threading.Event] = []
        self._rebase = False
        self._published_at = 0.0
        self._health = Health()
        self._snapshot = self._take()

    @property
    def rig(self) -> Rig:
        return self.lab.rig

    # --- lifecycle -------------------------------------------------------------------------

    def start(self, wait: bool = True) -> None:
        """Start the engine thread: it prepares (warm_up), then starts the clock. Until then
        the snapshot says preparing, and commands are answered between warm-up ticks.

        Args:
            wait: return once the clock runs (else at once: `grasplab serve` answers the
                API and the dashboard while the kernels compile).
        """
        if self._thread is not None:
            return
        self._stop.clear()
        self._thread = threading.Thread(target=self._main, name="grasplab-engine", daemon=True)
        self._thread.start()
        self.quality.start()
        if wait:
            self.wait_until_running()

    def wait_until_running(self, timeout: float | None = None) -> bool:
        """Block until the clock runs; whether it runs (False: timed out).

        Raises:
            EngineError: preparing failed (the thread ended without starting the clock).
        """
        while not self._clock_started.wait(0.1 if timeout is None else timeout):
            if timeout is not None:
                break
            if not self.running:
                raise EngineError(f"the engine stopped while preparing: {self._failed!r}")
        return self._clock_started.is_set()

    def warm_up(self, between: Callable[[], None] = lambda: None) -> None:
        """Tick a throwaway copy of the lab's scene (its grasp already planned: the lab's
        own) with every law, and publish a snapshot: the tick's kernels load from their
        cache (or compile, once per version of the code, about 20 s) here instead of as
        ticks the engine would drop; between() runs after each tick."""
        world = build_world(self.lab.rig.object_name, self.lab.rig.grasp, 0)
        row = np.zeros(len(SERIES_COLUMNS))
        for name in CONTROLLERS:
            if self._stop.is_set():
                return  # stopped while preparing: stop() need not wait for every law
            rig = Rig(world, build_controller(name), SlipParams(), None, LIVE_SAFETY)
            rig.slip_enabled = True
            for _ in range(WARM_UP_TICKS):
                rig.tick()
                rig.write_row(row)
                between()
            rig.law_state()
        self._publish()

    def _main(self) -> None:
        """The engine thread: prepare, then run the clock."""
        try:
            self.warm_up(between=self._drain)
        except BaseException as e:
            self._failed = e
            log.exception("the engine failed while preparing")
            raise
        if self._stop.is_set():
            return
        # What preparing built (numba's compiled kernels, hundreds of thousands of objects)
        # stays out of the collector's full passes, which otherwise stall the clock for tens
        # of ms at a time; and a full pass now, before the clock, costs no ticks.
        gc.collect()
        gc.freeze()
        self._health.preparing = False
        self._clock_started.set()
        self._publish()
        self._run()

    def stop(self, timeout: float = 5.0) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)
            self._thread = None
        self.quality.stop(timeout)

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def snapshot(self) -> Snapshot:
        with self._lock:
            return self._snapshot

    # --- the engine thread -----------------------------------------------------------------

    def _run_command(self, cmd: c.Command, prepared: World | None) -> Any:
        if isinstance(cmd, c.SetRun):
            if cmd.paused is not None:
                self._paused = cmd.paused
                self._pending_steps = 0
                self._release_step_waiters()  # steps still owed are cancelled
            if cmd.speed is not None:
                self._speed = float(cmd.speed)
        elif isinstance(cmd, c.SetRecording):
            if cmd.active and self._recording is None:
                self._recorded, self._recorded_rows = [], 0
                self._recording = self._recorded
                self.recorded_frames = []  # the history's pose frames meanwhile
            elif not cmd.active:
                self._recording = None
        else:
            return self.lab.apply(cmd, prepared)
        self.lab.note(cmd)
        return self._recorded_rows if isinstance(cmd, c.SetRecording) else None

    def _begin_steps(self, cmd: c.Step, done: threading.Event) -> None:
        if not self._paused:
            raise ConflictError("run: stepping needs the run paused; pause it first")
        self.lab.note(cmd)
        self._pending_steps += cmd.count
        self._step_waiters.append(done)

    def _release_step_waiters(self) -> None:
        for ev in self._step_waiters:
            ev.set()
        self._step_waiters = []

    def _drain(self, block_s: float = 0.0) -> None:
        """Apply every queued command; then publish a snapshot before answering, so a caller
        reads its own change back."""
        if not block_s and not self._queue.queue:
            return  # the common case, without the queue's lock (a late put waits one tick)
        answers: list[tuple[Future[Any], Any, BaseException | None]] = []
        while True:
            try:
                job = self._queue.get(timeout=block_s) if block_s else self._queue.get_nowait()
            except queue.Empty:
                break
            block_s = 0.0
            fn, prepared, fut = job
            if not fut.set_running_or_notify_cancel():
                continue
            try:
                if isinstance(fn, c.Command):
                    answers.append((fut, self._run_command(fn, prepared), None))
                else:
                    answers.append((fut, fn(self.lab.rig), None))
            except Exception as e:  # a bad command fails alone; the engine goes on
                answers.append((fut, None, e))
        if not answers:
            return
        self._publish()
        for fut, result, error in answers:
            if error is None:
                fut.set_result(result)
            else:
                fut.set_exception(error)

    def _run(self) -> None:
        dt = self.lab.rig.world.dt
        next_wall = time.perf_counter()
        while not self._stop.is_set():
            if self._paused and self._pending_steps == 0:
                self._drain(block_s=0.02)
                next_wall = time.perf_counter()
                self._health.rate.clear()
                self._publish()
                continue
            n = CHUNK_TICKS if not self._paused else min(self._pending_steps, CHUNK_TICKS)
            self._health.lag(max(0.0, time.perf_counter() - next_wall))
            done = self._run_chunk(n)
            if self._paused:
                self._pending_steps = max(0, self._pending_steps - done)
                if self._pending_steps == 0 and self._step_waiters:
                    self._publish()
                    self._release_step_waiters()
            if self.quality.due():
                self.quality.grab(self.lab.rig.world)
            if self._paused or time.perf_counter() - self._published_at >= PUBLISH_PERIOD_S:
                self._publish()
            next_wall += done * dt / self._speed
            now = time.perf_counter()
            if self._paused:  # single steps run as fast as they go, unpaced
                next_wall = now
            if self._rebase:
                next_wall, self._rebase = now, False
            self._health.rate.append((now, self.lab.rig.world.time_s))
            behind = now - next_wall
            if behind > MAX_BEHIND_S:
                self._health.drop(int(behind * self._speed / dt))
                next_wall = now
            elif behind < 0:
                self._pace(next_wall)

    def _pace(self, until: float) -> None:
        """Sleep until the schedule's next tick, answering commands that arrive meanwhile
        at once (between ticks: the world does not move) instead of at the next chunk."""
        while True:
            left = until - time.perf_counter()
            if left <= 0.0:
                return
            if self._wake.wait(left):
                self._wake.clear()
                self._drain()

    def _run_chunk(self, n: int) -> int:
        rows, lab = self._chunk, self.lab
        done = 0
        first = 0  # rows before a new episode inside this chunk belong to the old one
        episode, start_tick = lab.episode, lab.ticks
        for i in range(n):
            self._drain()
            if self._paused and self._pending_steps == 0:
                break
            lab.tick()
            if lab.episode != episode:  # a command or a divergence began a new episode
                episode, first = lab.episode, i
            lab.rig.write_row(rows[i])
            done += 1
        self._health.ticks += done
        self.telemetry.append(rows[first:done])
        if self._recording is not None and done > first:
            frames = lab.history.frames
            with self._lock:
                if self._recorded_rows == 0:  # the chunk's rows from its first, or the episode's
                    self.recorded_from = start_tick + first
                    self.recorded_world = lab.rig.world  # its scene (the recording ends with it)
                self._recording.append(rows[first:done].copy())
                self._recorded_rows += done - first
                if frames and (
                    not self.recorded_frames or frames[-1] is not self.recorded_frames[-1]
                ):
                    self.recorded_frames.append(frames[-1])  # a chunk (10 ticks) adds at most one
            if self._recorded_rows * lab.rig.world.dt >= RECORDING_MAX_S:
                self._recording = None
                lab.event("recording", f"recording stopped at its {RECORDING_MAX_S:.0f} s limit")
        return done

    def _on_new_episode(self) -> None:
        self._health.rate.clear()
        self._rebase = True  # a new episode starts on schedule: no catching up
        self.telemetry.clear()
        self.contact_telemetry.clear()
        if self._recording is not None:
            self._recording = None
            self.lab.event("recording", "recording stopped: the episode ended")

    def _take(self) -> Snapshot:
        return take_snapshot(
            self.lab,
            paused=self._paused,
            speed=self._speed,
            health=self._health,
            recording=self._recording is not None,
            recorded_rows=self._recorded_rows,
            quality=self.quality.result,
        )

    def _publish(self) -> None:
        self._published_at = time.perf_counter()
        snap = self._take()
        self.trace.record(snap.controller_state, snap.time_s)
        self.contact_telemetry.append_sample(contact_row(snap))
        with self._lock:
            self._snapshot = snap
