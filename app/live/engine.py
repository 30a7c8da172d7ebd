"""The live engine: one thread owns the world and the controller and steps them in real time.

Every action from the GUI or the HTTP API is a command on a queue, drained at the start of a
tick; nothing else touches MjData. After each chunk of ticks the engine publishes a snapshot
and appends the chunk to the telemetry ring (DESIGN.md: a sim thread paced to real time keeps
the API responsive; a free-running one starves it through the GIL).
"""

from __future__ import annotations

import collections
import dataclasses
import logging
import math
import queue
import threading
import time
from collections.abc import Callable
from concurrent.futures import Future
from dataclasses import dataclass, field
from typing import Any, TypeVar

import numpy as np

from grasplab.app.batch.trial import attach_pose_model
from grasplab.app.live.telemetry import Telemetry
from grasplab.app.rig import SERIES_COLUMNS, Rig
from grasplab.app.rig import build_controller as _build_controller
from grasplab.controllers import CONTROLLERS
from grasplab.controllers.interface import Controller
from grasplab.controllers.presets import get_preset
from grasplab.controllers.slip import SlipParams
from grasplab.controllers.spec import (
    ParamError,
    ParamValue,
    check_range,
    params_dict,
    replace_params,
)
from grasplab.sim import quality
from grasplab.sim.metrics import TRUE_SLIP_SPEED_MPS
from grasplab.sim.objects import GRASPS, OBJECTS
from grasplab.sim.perturb import DIRECTIONS, Impulse, Perturbation, ProbePush, WristShake
from grasplab.sim.scene import SceneConfig, SceneError
from grasplab.sim.world import DivergenceError, World

log = logging.getLogger("grasplab.engine")

CHUNK_TICKS = 10  # 5 ms of simulated time between pacing sleeps
PUBLISH_PERIOD_S = 0.01  # snapshots at 100 Hz, and at once after a command
QUALITY_PERIOD_S = 0.5  # grasp quality (a convex hull) twice a second, off the engine thread
MAX_BEHIND_S = 0.2  # further behind schedule than this: skip ahead and count dropped ticks
SPEED_RANGE = (0.1, 1.0)
STEP_RANGE = (1, 20000)
TELEMETRY_S = 60.0
RECORDING_MAX_S = 600.0
COMMAND_TIMEOUT_S = 10.0
DIVERGE_AGAIN_S = 1.0  # a second divergence this soon after a reset restores default gains
# Default grip of the live lab: 3x the least normal force friction allows (trials and Table 6
# use seed 000's precarious 1.6x). A lab that is left alone should keep holding; the grip
# slider goes down to the precarious range.
LIVE_SAFETY = 3.0

T = TypeVar("T")


def numeric_state(state: dict[str, object]) -> dict[str, object]:
    """The entries of a law's state that can be plotted: numbers and lists of numbers (not
    booleans, not None, not strings)."""

    def number(x: object) -> bool:
        return isinstance(x, int | float) and not isinstance(x, bool)

    out: dict[str, object] = {}
    for k, v in state.items():
        if number(v):
            out[k] = float(v)  # type: ignore[arg-type]
        elif isinstance(v, list) and v and all(number(x) for x in v):
            out[k] = [float(x) for x in v]
    return out


class EngineError(RuntimeError):
    """The engine did not answer a command (it is stopped or stuck)."""


class ConflictError(RuntimeError):
    """A command that does not apply in the current run state (e.g. stepping while running)."""


@dataclass(frozen=True)
class EngineEvent:
    """Something the user should know about: a divergence and its recovery, a reset."""

    time_s: float
    wall_time: float
    kind: str
    message: str


@dataclass(frozen=True)
class Settings:
    """What the user has chosen, with a version that changes whenever any of it does."""

    version: int
    controller: str
    preset: str | None
    params: dict[str, ParamValue]
    slip_enabled: bool
    slip_params: dict[str, ParamValue]
    object: str
    grasp: str
    force_ref_n: tuple[float, float, float]
    custom_force_ref: bool
    scene_version: int


@dataclass(frozen=True)
class PerturbationRecord:
    id: int
    kind: str
    onset_s: float
    end_s: float
    episode: int
    spec: dict[str, Any]

    def status(self, time_s: float, episode: int) -> str:
        if episode != self.episode:
            return "done" if time_s >= self.end_s else "cancelled"
        if time_s < self.onset_s:
            return "pending"
        return "active" if time_s < self.end_s else "done"


@dataclass(frozen=True)
class Snapshot:
    """A copy of the live state after a chunk of ticks: safe to read from any thread."""

    time_s: float
    episode: int
    paused: bool
    speed: float
    rtf: float
    tick_lag_p99_ms: float
    tick_lag_max_ms: float
    dropped_ticks: int
    ticks: int
    body_pos: np.ndarray
    body_quat: np.ndarray
    tip_pos: np.ndarray
    tip_normal: np.ndarray
    tip_normal_n: tuple[float, ...]
    tip_tangential_n: tuple[float, ...]
    tip_contact: tuple[bool, ...]
    tip_slipping: tuple[bool, ...]
    slip_signal: tuple[bool, ...]
    slip_integral_m: float
    force_n: tuple[float, ...]
    force_ref_n: tuple[float, ...]
    drive_pos: tuple[float, ...]
    drive_target: tuple[float, ...]
    probe_travel_m: float
    object_pos_m: tuple[float, ...]
    released: bool
    outcome: str
    failure_reason: str
    slip_events: int
    object_slip_m: float
    settings: Settings
    controller_state: dict[str, object]
    events: tuple[EngineEvent, ...]
    recording: bool
    recorded_rows: int
    quality: dict[str, object]
    model: Any  # the scene's MjModel (read-only once built): what the viewer draws
    object_body_id: int


@dataclass
class _Health:
    lags_s: collections.deque[float] = field(default_factory=lambda: collections.deque(maxlen=400))
    rate: collections.deque[tuple[float, float]] = field(
        default_factory=lambda: collections.deque(maxlen=220)
    )
    dropped: int = 0
    ticks: int = 0

    def rtf(self) -> float:
        if len(self.rate) < 2:
            return 0.0
        (w0, s0), (w1, s1) = self.rate[0], self.rate[-1]
        return (s1 - s0) / (w1 - w0) if w1 > w0 else 0.0

    _lag_cache: tuple[float, float, float] = (0.0, 0.0, -1.0)  # p99, max, computed at

    def lag_ms(self) -> tuple[float, float]:
        """Tick lag p99 and max over the last 400 chunks (2 s), recomputed every 0.25 s."""
        p99, mx, at = self._lag_cache
        now = time.perf_counter()
        if now - at >= 0.25 and self.lags_s:
            a = np.array(self.lags_s)
            p99, mx = float(np.percentile(a, 99) * 1e3), float(a.max() * 1e3)
            self._lag_cache = (p99, mx, now)
        return p99, mx


class Engine:
    """The live run. Public methods validate their input, enqueue a command and wait for the
    engine thread to apply it (at the start of its next tick, also while paused).

    Args:
        object_name, grasp, controller: the scene to start with.
        slip: slip prevention on.
        seed: sensor noise seed.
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
        self.seed = seed
        self.pose_model = pose_model  # seed 001's stable-pose GMM for the hierarchical law
        self._queue: queue.Queue[tuple[Callable[[], Any], Future[Any]]] = queue.Queue()
        self._lock = threading.Lock()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._params: dict[str, Any] = {
            name: cls.params_type() for name, cls in CONTROLLERS.items()
        }
        self._slip_params = SlipParams()
        self._slip_enabled = slip
        self._controller_name = controller
        self._preset: str | None = None
        world = self._build_world(object_name, grasp)
        self.rig = Rig(world, self._law(controller), self._slip_params, None, LIVE_SAFETY)
        self.rig.slip_enabled = slip
        self.telemetry = Telemetry(SERIES_COLUMNS, int(TELEMETRY_S / world.dt))
        self._chunk = np.zeros((CHUNK_TICKS, len(SERIES_COLUMNS)))
        self._recording: list[np.ndarray] | None = None
        self._recorded: list[np.ndarray] = []
        self._recorded_rows = 0
        self._paused = False
        self._speed = 1.0
        self._pending_steps = 0
        self._step_waiters: list[threading.Event] = []
        self._rebase = False
        self._published_at = 0.0
        self._contact_set: tuple[Any, ...] | None = None
        self._contacts_at = 0.0
        self._quality: dict[str, object] = {"force_closure": None, "epsilon": None, "time_s": None}
        self._quality_thread: threading.Thread | None = None
        self._trace: collections.deque[tuple[float, dict[str, object]]] = collections.deque(
            maxlen=int(TELEMETRY_S / PUBLISH_PERIOD_S)
        )
        self._episode = 0
        self._episode_start_wall = time.time()
        self._health = _Health()
        self._events: collections.deque[EngineEvent] = collections.deque(maxlen=50)
        self._perturbations: list[PerturbationRecord] = []
        self._pert_final: dict[int, str] = {}  # status of records whose episode has ended
        self._last_time = 0.0  # simulated time of the last tick, kept across a reset
        self._next_pert_id = 1
        self._version = 0
        self._scene_version = 0
        self._settings = self._make_settings()
        self._snapshot = self._make_snapshot()

    # --- lifecycle -------------------------------------------------------------------------

    def start(self) -> None:
        if self._thread is not None:
            return
        self._stop.clear()
        self._thread = threading.Thread(target=self._run, name="grasplab-engine", daemon=True)
        self._thread.start()
        self._quality_thread = threading.Thread(
            target=self._run_quality, name="grasplab-quality", daemon=True
        )
        self._quality_thread.start()

    def stop(self, timeout: float = 5.0) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout)
            self._thread = None
        if self._quality_thread is not None:
            self._quality_thread.join(timeout)
            self._quality_thread = None

    @property
    def running(self) -> bool:
        return self._thread is not None and self._thread.is_alive()

    def snapshot(self) -> Snapshot:
        with self._lock:
            return self._snapshot

    # --- commands (called from any thread) -------------------------------------------------

    def call(self, fn: Callable[[], T], timeout: float = COMMAND_TIMEOUT_S) -> T:
        """Run fn on the engine thread at the start of its next tick and return its result."""
        fut: Future[T] = Future()
        if not self.running:
            raise EngineError("the engine is not running")
        self._queue.put((fn, fut))
        try:
            return fut.result(timeout)
        except TimeoutError:
            fut.cancel()  # not applied later behind the caller's back
            raise EngineError(f"the engine did not answer within {timeout:g} s") from None

    def set_params(
        self, overrides: dict[str, object], replace: bool = False
    ) -> dict[str, ParamValue]:
        """Change gains of the active controller (replace: the others go back to default)."""
        # Checked here (a bad value fails at once, naming the field), merged on the engine
        # thread: two changes in flight both land, on the law active when they apply.
        replace_params(CONTROLLERS[self._controller_name].params_type(), overrides)

        def apply() -> dict[str, ParamValue]:
            name = self._controller_name
            cls = CONTROLLERS[name].params_type
            new = replace_params(cls() if replace else self._params[name], overrides)
            self._params[name] = new
            self.rig.controller.params = new
            self._preset = None
            self._changed()
            return params_dict(new)

        return self.call(apply)

    def apply_preset(self, name: str) -> str:
        """Load a named configuration: its law (taking over the live grasp if it can, as
        set_controller), its parameters and slip prevention's; everything the preset does not
        name goes back to its default. Returns how the law switched."""
        preset = get_preset(name)
        params = preset.law_params(CONTROLLERS[preset.law].params_type)
        slip = preset.slip_params()

        def apply() -> str:
            self._params[preset.law] = params
            self._slip_params = slip
            rig = self.rig
            rig.set_slip_params(slip)
            # Slip prevention starts afresh under the new settings; the law taking over
            # absorbs the old e_s in its own state (its hand-over starts from the last
            # targets), so nothing jumps.
            rig.slip.reset()
            rig.obs.slip_pos_m[:] = 0.0
            rig.obs.slip_force_n[:] = 0.0
            how = self._switch(preset.law, fresh=True)
            self._preset = name
            self._event("preset", f"preset {name} loaded ({preset.law}, {how})")
            return how

        return self.call(apply)

    def set_controller(self, name: str) -> str:
        """Switch the control law mid-grasp. A law that can take over (it has a
        handover(obs, cmd) method) starts from the last command, without a jump; any other
        resets the grasp (a new episode). Either way an event says which happened."""
        if name not in CONTROLLERS:
            raise ParamError(f"controller: unknown {name!r}; allowed: {', '.join(CONTROLLERS)}")

        def apply() -> str:
            how = self._switch(name)
            if how != "unchanged":
                self._preset = None
            return how

        return self.call(apply)

    def _switch(self, name: str, fresh: bool = False) -> str:
        """On the engine thread: make name the running law (see set_controller); fresh: a
        new instance (new parameters) takes over even if the law is the same."""
        if name == self._controller_name and not fresh:
            return "unchanged"
        old = self._controller_name
        self._controller_name = name
        ctrl = self._law(name)
        handover = getattr(ctrl, "handover", None)
        rig = self.rig
        if handover is not None:
            handover(rig.obs, rig.cmd)
            rig.set_controller(ctrl)
            self._event("controller", f"{old} -> {name}: handed over without a jump")
            return "handed over"
        rig.set_controller(ctrl)
        rig.reset()
        self._new_episode(
            "controller", f"{old} -> {name}: {name} cannot take over a live grasp; grasp reset"
        )
        return "reset"

    def act(self, action: str) -> str:
        """A controller's own action (e.g. the hybrid law's release)."""

        def apply() -> str:
            # Checked on the engine thread, against the law active when it applies.
            allowed = tuple(getattr(self.rig.controller, "actions", ()))
            if action not in allowed:
                names = ", ".join(allowed) or "none"
                raise ParamError(
                    f"action: unknown {action!r} for {self._controller_name}; allowed: {names}"
                )
            self.rig.controller.act(action)  # type: ignore[attr-defined]
            self._event("action", f"{self._controller_name}: {action}")
            return action

        return self.call(apply)

    def set_slip(self, enabled: bool) -> bool:
        """Slip prevention on or off, whatever law runs (off sets e_s to zero)."""

        def apply() -> bool:
            self._slip_enabled = enabled
            self.rig.slip_enabled = enabled
            self._changed()
            return enabled

        return self.call(apply)

    def set_slip_params(self, overrides: dict[str, object]) -> dict[str, ParamValue]:
        replace_params(self._slip_params, overrides, prefix="slip.")

        def apply() -> dict[str, ParamValue]:
            new = replace_params(self._slip_params, overrides, prefix="slip.")
            self._slip_params = new
            self.rig.set_slip_params(new)
            self._preset = None
            self._changed()
            return params_dict(new)

        return self.call(apply)

    def set_force_refs(self, refs: tuple[float, float, float] | None) -> tuple[float, ...]:
        """Desired fingertip forces (thumb, index, middle), N; None: the object's default."""
        if refs is not None:
            for name, f in zip(("thumb", "index", "middle"), refs, strict=True):
                if not isinstance(f, int | float) or not math.isfinite(f) or not 0 <= f <= 20:
                    raise ParamError(f"force_ref.{name}: {f!r} is out of range; allowed [0, 20] N")

        def apply() -> tuple[float, ...]:
            out = self.rig.set_force_refs(refs)
            self._changed()
            return out

        return self.call(apply)

    def set_scene(self, object_name: str, grasp: str) -> tuple[str, str]:
        """Change object and grasp. The world is built here, in the caller's thread (planning
        a grasp takes up to a few seconds), then swapped in by the engine."""
        world = self._build_world(object_name, grasp)

        def apply() -> tuple[str, str]:
            custom = self.rig.force_ref_n if self.rig.custom_force_ref else None
            ctrl = self._law(self._controller_name)
            self.rig = Rig(world, ctrl, self._slip_params, custom, LIVE_SAFETY)
            self.rig.slip_enabled = self._slip_enabled
            self._scene_version += 1
            self._new_episode("scene", f"scene changed to {object_name} ({grasp})")
            return object_name, grasp

        return self.call(apply)

    def set_run(self, paused: bool | None = None, speed: float | None = None) -> None:
        if speed is not None and (
            isinstance(speed, bool)
            or not isinstance(speed, int | float)
            or not math.isfinite(speed)
            or not SPEED_RANGE[0] <= speed <= SPEED_RANGE[1]
        ):
            raise ParamError(f"speed: {speed!r} is out of range; allowed [0.1, 1] (x real time)")

        def apply() -> None:
            if paused is not None:
                self._paused = paused
                self._pending_steps = 0
                self._release_step_waiters()  # steps still owed are cancelled
            if speed is not None:
                self._speed = float(speed)

        self.call(apply)

    def step(self, count: int = 1) -> float:
        """Advance `count` ticks while paused; returns the simulated time afterwards."""
        check_range("count", count, *STEP_RANGE, integer=True)
        done = threading.Event()

        def apply() -> None:
            if not self._paused:
                raise ConflictError("run: stepping needs the run paused; pause it first")
            self._pending_steps += count
            self._step_waiters.append(done)

        self.call(apply)
        if not done.wait(COMMAND_TIMEOUT_S + count * 0.005):
            raise EngineError(f"steps: {count} ticks did not finish in time")
        return self.snapshot().time_s

    def _release_step_waiters(self) -> None:
        for ev in self._step_waiters:
            ev.set()
        self._step_waiters = []

    def reset(self) -> None:
        """Back to the open hand and the object held by the scene, settings kept."""

        def apply() -> None:
            self.rig.reset()
            self._new_episode("reset", "reset by the user")

        self.call(apply)

    def perturb(self, kind: str, **spec: Any) -> PerturbationRecord:
        """Start a perturbation now (or after spec['delay_s']): push, shake or impulse."""
        parts = make_perturbations(kind, spec)

        def apply() -> PerturbationRecord:
            t = self.rig.world.time_s
            started = [dataclasses.replace(p, onset_s=t + p.onset_s) for p in parts]
            for p in started:
                self.rig.world.add_perturbation(p)
            rec = PerturbationRecord(
                self._next_pert_id,
                kind,
                started[0].onset_s,
                max(p.end_s for p in started),
                self._episode,
                dict(spec),
            )
            self._next_pert_id += 1
            with self._lock:
                self._perturbations.append(rec)
            return rec

        return self.call(apply)

    def perturbations(self) -> list[tuple[PerturbationRecord, str]]:
        snap = self.snapshot()
        with self._lock:
            recs = list(self._perturbations)
            final = dict(self._pert_final)
        return [(r, final.get(r.id) or r.status(snap.time_s, snap.episode)) for r in recs]

    def set_recording(self, active: bool) -> int:
        """Start (clearing the last recording) or stop recording the time series."""

        def apply() -> int:
            if active and self._recording is None:
                self._recorded = []
                self._recorded_rows = 0
                self._recording = self._recorded
            elif not active:
                self._recording = None
            return self._recorded_rows

        return self.call(apply)

    def recorded(self) -> np.ndarray:
        with self._lock:
            parts = list(self._recorded)
        if not parts:
            return np.zeros((0, len(SERIES_COLUMNS)))
        return np.concatenate(parts)

    def inject(self, fn: Callable[[Rig], None]) -> None:
        """Run fn on the live rig from the engine thread (tests and fault drills)."""
        self.call(lambda: fn(self.rig))

    # --- the engine thread -----------------------------------------------------------------

    def _law(self, name: str) -> Controller:
        ctrl = _build_controller(name, self._params[name])
        if self.pose_model and hasattr(ctrl, "set_pose_model"):
            attach_pose_model(ctrl, self.pose_model)
        return ctrl

    def _build_world(self, object_name: str, grasp: str) -> World:
        if object_name not in OBJECTS:
            raise ParamError(f"object: unknown {object_name!r}; allowed: {', '.join(OBJECTS)}")
        if grasp not in GRASPS:
            raise ParamError(f"grasp: unknown {grasp!r}; allowed: {', '.join(GRASPS)}")
        try:
            return World(SceneConfig(object_name, grasp), seed=self.seed)
        except SceneError as e:
            raise ParamError(str(e)) from None

    def _drain(self, block_s: float = 0.0) -> None:
        """Apply every queued command; then publish a snapshot before answering, so a caller
        reads its own change back."""
        if not block_s and not self._queue.queue:
            return  # the common case, without the queue's lock (a late put waits one tick)
        answers: list[tuple[Future[Any], Any, BaseException | None]] = []
        while True:
            try:
                fn, fut = self._queue.get(timeout=block_s) if block_s else self._queue.get_nowait()
            except queue.Empty:
                break
            block_s = 0.0
            if not fut.set_running_or_notify_cancel():
                continue
            try:
                answers.append((fut, fn(), None))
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
        dt = self.rig.world.dt
        next_wall = time.perf_counter()
        while not self._stop.is_set():
            if self._paused and self._pending_steps == 0:
                self._drain(block_s=0.02)
                next_wall = time.perf_counter()
                self._health.rate.clear()
                self._publish()
                continue
            n = CHUNK_TICKS if not self._paused else min(self._pending_steps, CHUNK_TICKS)
            self._health.lags_s.append(max(0.0, time.perf_counter() - next_wall))
            done = self._run_chunk(n)
            if self._paused:
                self._pending_steps = max(0, self._pending_steps - done)
                if self._pending_steps == 0 and self._step_waiters:
                    self._publish()
                    self._release_step_waiters()
            if time.perf_counter() - self._contacts_at >= QUALITY_PERIOD_S:
                self._grab_contacts()
            if self._paused or time.perf_counter() - self._published_at >= PUBLISH_PERIOD_S:
                self._publish()
            next_wall += done * dt / self._speed
            now = time.perf_counter()
            if self._rebase:
                next_wall, self._rebase = now, False
            self._health.rate.append((now, self.rig.world.time_s))
            behind = now - next_wall
            if behind > MAX_BEHIND_S:
                self._health.dropped += int(behind * self._speed / dt)
                next_wall = now
            elif behind < 0:
                time.sleep(-behind)

    def _run_chunk(self, n: int) -> int:
        rows = self._chunk
        done = 0
        first = 0  # rows before a reset inside this chunk belong to the old episode
        episode = self._episode
        try:
            for i in range(n):
                self._drain()
                if self._episode != episode:
                    episode, first = self._episode, i
                if self._paused and self._pending_steps == 0:
                    break
                self.rig.tick()
                self.rig.write_row(rows[i])
                self._last_time = self.rig.world.time_s
                done += 1
        except DivergenceError as e:
            self._recover(str(e))
            return done
        finally:
            self._health.ticks += done
        self.telemetry.append(rows[first:done])
        if self._recording is not None and done > first:
            with self._lock:
                self._recording.append(rows[first:done].copy())
                self._recorded_rows += done - first
            if self._recorded_rows * self.rig.world.dt >= RECORDING_MAX_S:
                self._recording = None
                self._event("recording", f"recording stopped at its {RECORDING_MAX_S:.0f} s limit")
        return done

    def _grab_contacts(self) -> None:
        """The true finger-object contacts, copied for the quality thread (the hull is
        milliseconds of work: it must not run on the engine thread)."""
        w = self.rig.world
        cs = quality.contacts(w.model, w.data, w.object_body_id)
        scale = quality.object_radius(w.model, w.data, w.object_body_id)
        centre = w.data.xipos[w.object_body_id].copy()
        self._contact_set = (cs, centre, scale, w.time_s)
        self._contacts_at = time.perf_counter()

    def _run_quality(self) -> None:
        """Grasp quality (seed 002: force closure, epsilon) of the latest contacts, twice a
        second, on its own thread."""
        while not self._stop.wait(QUALITY_PERIOD_S):
            grabbed = self._contact_set
            if grabbed is None:
                continue
            cs, centre, scale, t = grabbed
            if cs:
                pts = np.array([c[0] for c in cs])
                nrm = np.array([c[1] for c in cs])
                mus = np.array([c[2] for c in cs])
                fc, eps = quality.epsilon(pts, nrm, mus, centre, scale)
            else:
                fc, eps = False, 0.0
            result: dict[str, object] = {
                "force_closure": bool(fc),
                "epsilon": float(eps),
                "n_contacts": len(cs),
                "time_s": t,
            }
            self._quality = result

    def _recover(self, reason: str) -> None:
        """A diverging simulation resets to the initial scene; if it diverges again right
        away, the active controller's gains go back to their defaults as well."""
        t = self.rig.world.time_s
        log.warning("simulation diverged: %s", reason)
        self._event("diverged", f"simulation diverged: {reason}; reset to the initial scene")
        if t < DIVERGE_AGAIN_S:
            name = self._controller_name
            self._params[name] = CONTROLLERS[name].params_type()
            self.rig.controller.params = self._params[name]
            again = f"diverged again within {DIVERGE_AGAIN_S:g} s: {name} gains back to default"
            self._event("diverged", again)
        self.rig.reset()
        self._new_episode(None, "")

    def _new_episode(self, kind: str | None, message: str) -> None:
        with self._lock:
            for r in self._perturbations:
                if r.id not in self._pert_final and r.episode == self._episode:
                    self._pert_final[r.id] = "done" if self._last_time >= r.end_s else "cancelled"
        self._episode += 1
        self._health.rate.clear()
        self._rebase = True  # a new episode starts on schedule: no catching up
        self.telemetry.clear()
        if self._recording is not None:
            self._recording = None
            self._event("recording", "recording stopped: the episode ended")
        if kind is not None:
            self._event(kind, message)
        self._changed()

    def _event(self, kind: str, message: str) -> None:
        with self._lock:
            self._events.append(EngineEvent(self.rig.world.time_s, time.time(), kind, message))
        self._changed()

    def _changed(self) -> None:
        self._version += 1
        self._settings = self._make_settings()

    def _make_settings(self) -> Settings:
        rig = self.rig
        return Settings(
            version=self._version,
            controller=self._controller_name,
            preset=self._preset,
            params=params_dict(self.rig.controller.params),
            slip_enabled=self._slip_enabled,
            slip_params=params_dict(self._slip_params),
            object=rig.object_name,
            grasp=rig.grasp,
            force_ref_n=rig.force_ref_n,
            custom_force_ref=rig.custom_force_ref,
            scene_version=self._scene_version,
        )

    def _make_snapshot(self) -> Snapshot:
        rig = self.rig
        w, d, obs, cmd, truth = rig.world, rig.world.data, rig.obs, rig.cmd, rig.truth
        m = rig.recorder.m
        sites = w.tip_site_ids
        lag99, lagmax = self._health.lag_ms()
        return Snapshot(
            time_s=w.time_s,
            episode=self._episode,
            paused=self._paused,
            speed=self._speed,
            rtf=0.0 if self._paused else self._health.rtf(),
            tick_lag_p99_ms=lag99,
            tick_lag_max_ms=lagmax,
            dropped_ticks=self._health.dropped,
            ticks=self._health.ticks,
            body_pos=d.xpos.copy(),
            body_quat=d.xquat.copy(),
            tip_pos=d.site_xpos[sites].copy(),
            tip_normal=-d.site_xmat[sites][:, 2::3].copy(),
            tip_normal_n=truth.normal_n,
            tip_tangential_n=truth.tangential_n,
            tip_contact=truth.tip_contact,
            tip_slipping=tuple(v > TRUE_SLIP_SPEED_MPS for v in truth.slip_speed_mps),
            slip_signal=tuple(bool(s) for s in obs.slip),
            slip_integral_m=rig.slip.e_s,
            force_n=tuple(obs.force_n.tolist()),
            force_ref_n=tuple(obs.force_ref_n.tolist()),
            drive_pos=tuple(obs.drive_pos.tolist()),
            drive_target=tuple(cmd.drive_target.tolist()),
            probe_travel_m=w.probe_travel_m,
            object_pos_m=tuple(d.xpos[w.object_body_id].tolist()),
            released=w.released,
            outcome=m.outcome,
            failure_reason=m.failure_reason,
            slip_events=m.slip_events,
            object_slip_m=m.slip_distance_m,
            settings=self._settings,
            controller_state=rig.law_state(),
            events=tuple(self._events),
            recording=self._recording is not None,
            recorded_rows=self._recorded_rows,
            quality=self._quality,
            model=w.model,
            object_body_id=w.object_body_id,
        )

    def law_trace(self, key: str, seconds: float) -> tuple[np.ndarray, np.ndarray]:
        """Times and values (one column per element) of a numeric entry of the law's state
        over the last `seconds` (sampled with the snapshots, 100 Hz)."""
        keep: list[tuple[float, object]] = []
        with self._lock:  # newest first, only the window: the trace holds 60 s
            if not self._trace:
                return np.zeros(0), np.zeros((0, 0))
            t_end = self._trace[-1][0]
            for t, st in reversed(self._trace):
                if t < t_end - seconds:
                    break
                if key in st:
                    keep.append((t, st[key]))
        if not keep:
            return np.zeros(0), np.zeros((0, 0))
        keep.reverse()
        t_arr = np.array([k[0] for k in keep])
        v = np.array([k[1] for k in keep], dtype=float).reshape(len(keep), -1)
        return t_arr, v

    def law_keys(self) -> list[str]:
        """The numeric entries of the active law's state (what law_trace can plot)."""
        with self._lock:
            return list(self._trace[-1][1]) if self._trace else []

    def _record_law_state(self, state: dict[str, object], t: float) -> None:
        numeric = numeric_state(state)
        with self._lock:
            if self._trace and (self._trace[-1][0] > t or set(self._trace[-1][1]) != set(numeric)):
                self._trace.clear()  # a new episode or another law
            self._trace.append((t, numeric))

    def _publish(self) -> None:
        self._published_at = time.perf_counter()
        snap = self._make_snapshot()
        self._record_law_state(snap.controller_state, snap.time_s)
        with self._lock:
            self._snapshot = snap


PERTURBATION_KINDS = ("push", "shake", "impulse")


def make_perturbations(kind: str, spec: dict[str, Any]) -> list[Perturbation]:
    """The perturbations of one request, onsets counted from now; raises ParamError naming a
    bad field. A push may repeat (count, interval_s), as in seed 000's two-push trials."""

    def num(name: str, default: float, lo: float, hi: float, unit: str) -> float:
        return check_range(name, spec.get(name, default), lo, hi, unit)

    delay = num("delay_s", 0.0, 0.0, 10.0, "s")
    if kind == "push":
        direction = spec.get("direction", "down")
        if direction not in DIRECTIONS:
            raise ParamError(f"direction: unknown {direction!r}; allowed: {', '.join(DIRECTIONS)}")
        count = spec.get("count", 1)
        check_range("count", count, 1, 10, "pushes", integer=True)
        interval = num("interval_s", 1.5, 0.2, 10.0, "s")
        distance = num("distance_m", 0.01, 0.0, 0.05, "m")
        speed = num("speed_mps", 0.04, 0.001, 0.2, "m/s")
        return [
            ProbePush(delay + i * interval, distance, speed, str(direction)) for i in range(count)
        ]
    if kind == "shake":
        return [
            WristShake(
                delay,
                num("period_s", 0.5, 0.05, 5.0, "s"),
                num("amplitude_deg", 5.0, 0.0, 30.0, "deg"),
                num("duration_s", 1.0, 0.05, 10.0, "s"),
            )
        ]
    if kind == "impulse":
        force = spec.get("force_n", [0.0, 0.0, -2.0])
        if not isinstance(force, list | tuple) or len(force) != 3:
            raise ParamError(f"force_n: {force!r} is not three numbers; allowed [-50, 50] N each")
        fx, fy, fz = (check_range("force_n", f, -50.0, 50.0, "N") for f in force)
        return [Impulse(delay, (fx, fy, fz), num("duration_s", 0.02, 0.001, 1.0, "s"))]
    raise ParamError(f"kind: unknown {kind!r}; allowed: {', '.join(PERTURBATION_KINDS)}")
