"""The live engine's public controls: each checks its input, makes a command, and waits for
the engine thread to apply it at the start of its next tick (also while paused)."""

from __future__ import annotations

import asyncio
import queue
import threading
from collections.abc import Callable
from concurrent.futures import Future
from typing import Any

import numpy as np

from grasplab.app.live import commands as c
from grasplab.app.live.history import Frame, History
from grasplab.app.live.lab import LiveLab, build_world
from grasplab.app.live.records import EngineError, PerturbationRecord, Snapshot
from grasplab.app.live.session import Session
from grasplab.app.live.trace import LawTrace
from grasplab.app.rig import SERIES_COLUMNS, Rig
from grasplab.core.params import ParamValue
from grasplab.sim.world import World

COMMAND_TIMEOUT_S = 10.0
Job = tuple[c.Command | Callable[[Rig], Any], World | None, Future[Any]]


class EngineControls:
    """The commands of the live engine (its thread is app.live.engine.Engine)."""

    lab: LiveLab
    trace: LawTrace
    _queue: queue.Queue[Job]
    _wake: threading.Event  # set with each job: the pacing sleep ends for it
    _lock: threading.Lock
    _recorded: list[np.ndarray]
    recorded_from: int  # the tick of the recording's first row
    recorded_frames: list[Frame]
    recorded_world: World  # the recording's scene: a later scene change does not rename it

    @property
    def running(self) -> bool:
        raise NotImplementedError

    def snapshot(self) -> Snapshot:
        raise NotImplementedError

    def _begin_steps(self, cmd: c.Step, done: threading.Event) -> None:
        raise NotImplementedError

    def submit(self, cmd: c.Command, prepared: World | None = None) -> Any:
        """Check cmd, apply it on the engine thread at the start of its next tick, return
        what it returns (a bad command raises here and changes nothing)."""
        cmd.check()
        return self._wait(cmd, prepared)

    def _enqueue(
        self, job: c.Command | Callable[[Rig], Any], prepared: World | None
    ) -> Future[Any]:
        """Queue job for the engine thread and end its pacing sleep; the answer's future."""
        fut: Future[Any] = Future()
        if not self.running:
            raise EngineError("the engine is not running")
        self._queue.put((job, prepared, fut))
        self._wake.set()
        return fut

    @staticmethod
    def _no_answer(fut: Future[Any]) -> EngineError:
        fut.cancel()  # not applied later behind the caller's back
        return EngineError(f"the engine did not answer within {COMMAND_TIMEOUT_S:g} s")

    def _wait(self, job: c.Command | Callable[[Rig], Any], prepared: World | None) -> Any:
        fut = self._enqueue(job, prepared)
        try:
            return fut.result(COMMAND_TIMEOUT_S)
        except TimeoutError:
            raise self._no_answer(fut) from None

    async def submit_async(self, cmd: c.Command) -> Any:
        """submit() for an event loop: the loop goes on while the engine applies cmd (no
        thread parked on the answer)."""
        cmd.check()
        fut = self._enqueue(cmd, None)
        try:
            return await asyncio.wait_for(asyncio.wrap_future(fut), COMMAND_TIMEOUT_S)
        except TimeoutError:
            raise self._no_answer(fut) from None

    def set_params(
        self, overrides: dict[str, object], replace: bool = False
    ) -> dict[str, ParamValue]:
        """Change gains of the running law (replace: the others go back to default). Checked
        once, on the engine thread against the law running then: a bad value raises here,
        naming the field, and changes nothing."""
        result: dict[str, ParamValue] = self.submit(c.SetParams(dict(overrides), replace))
        return result

    async def set_params_async(
        self, overrides: dict[str, object], replace: bool = False
    ) -> dict[str, ParamValue]:
        """set_params() for an event loop."""
        cmd = c.SetParams(dict(overrides), replace)
        result: dict[str, ParamValue] = await self.submit_async(cmd)
        return result

    def set_controller(self, name: str) -> str:
        """Switch the law mid-grasp: handed over without a jump, or the grasp reset (an
        event says which)."""
        return str(self.submit(c.SetController(name=name)))

    def apply_preset(self, name: str) -> str:
        """Load a named configuration (its law takes over the live grasp)."""
        return str(self.submit(c.ApplyPreset(name=name)))

    def act(self, action: str) -> str:
        return str(self.submit(c.Act(action=action)))

    def set_slip(self, enabled: bool) -> bool:
        """Slip prevention on or off, whatever law runs (off sets e_s to zero)."""
        return bool(self.submit(c.SetSlip(enabled=enabled)))

    def set_slip_params(self, overrides: dict[str, object]) -> dict[str, ParamValue]:
        result: dict[str, ParamValue] = self.submit(c.SetSlipParams(dict(overrides)))
        return result

    def set_force_refs(self, refs: tuple[float, float, float] | None) -> tuple[float, ...]:
        """Desired fingertip forces (thumb, index, middle), N; None: the object's default."""
        return tuple(self.submit(c.SetForceRefs(refs=refs)))

    def set_grip(self, **grip: float | bool | None) -> tuple[float, ...]:
        """A grip strength (grip_n), some fingers' forces (thumb_n, index_n, middle_n; the
        others kept) or default=True, merged with the running references on the engine
        thread."""
        return tuple(self.submit(c.SetGrip(**grip)))  # type: ignore[arg-type]

    def set_scene(self, object_name: str, grasp: str) -> tuple[str, str]:
        """Change object and grasp: the world is built here, in the caller's thread (planning
        takes up to a few seconds), then swapped in by the engine."""
        cmd = c.SetScene(object=object_name, grasp=grasp)
        cmd.check()
        world = build_world(object_name, grasp, self.lab.seed)
        obj, grasp_name = self.submit(cmd, world)
        return str(obj), str(grasp_name)

    def set_references(
        self,
        source: str,
        cpg: dict[str, float] | None = None,
        object_name: str = "",
        label: str = "",
    ) -> str:
        """Where x_ds comes from (planner, cpg, object); the grasp starts again."""
        cmd = c.SetReferences(source=source, cpg=dict(cpg or {}), object=object_name, label=label)
        return str(self.submit(cmd))

    def set_run(self, paused: bool | None = None, speed: float | None = None) -> None:
        self.submit(c.SetRun(paused=paused, speed=speed))

    def step(self, count: int = 1) -> float:
        """Advance `count` ticks while paused; returns the simulated time afterwards."""
        done = threading.Event()
        cmd = c.Step(count=count)
        cmd.check()
        self._wait(lambda _: self._begin_steps(cmd, done), None)
        if not done.wait(COMMAND_TIMEOUT_S + count * 0.005):
            raise EngineError(f"steps: {count} ticks did not finish in time")
        return self.snapshot().time_s

    def reset(self) -> None:
        """Back to the open hand and the object held by the scene, settings kept."""
        self.submit(c.Reset())

    def perturb(self, kind: str, **spec: Any) -> PerturbationRecord:
        """A perturbation from now (or after spec['delay_s']): push, shake or impulse."""
        rec: PerturbationRecord = self.submit(c.Perturb(type=kind, spec=dict(spec)))
        return rec

    def drag(
        self,
        target_m: tuple[float, float, float],
        stiffness_n_per_m: float = 200.0,
        max_force_n: float = 5.0,
        grab_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
    ) -> None:
        """Pull the object's grab point toward target_m with a bounded spring (sim.drag)."""
        cmd = c.SetDrag(tuple(target_m), stiffness_n_per_m, max_force_n, tuple(grab_m))
        self.submit(cmd)

    def release_drag(self) -> None:
        self.submit(c.SetDrag(None))

    def fork(self, tick: int | None = None, time_s: float | None = None) -> Frame:
        """Continue from a frame of the history kept (its tick, or the newest at or before
        time_s), its exact state restored: a new episode (app.live.history)."""
        cmd = c.Fork(frame_tick=tick, time_s=time_s)
        cmd.check()
        frame: Frame = self.submit(cmd)
        return frame

    def history(self) -> History:
        """The frames and checkpoints kept (read its frames with timeline() or frame_at())."""
        return self.lab.history

    def perturbations(self) -> list[tuple[PerturbationRecord, str]]:
        snap = self.snapshot()
        with self.lab.lock:
            recs = list(self.lab.perturbations)
            final = dict(self.lab.pert_final)
        return [(r, final.get(r.id) or r.status(snap.time_s, snap.episode)) for r in recs]

    def set_recording(self, active: bool) -> int:
        """Start (clearing the last recording) or stop recording the time series."""
        return int(self.submit(c.SetRecording(active=active)))

    def recorded(self) -> np.ndarray:
        with self._lock:
            parts = list(self._recorded)
        if not parts:
            return np.zeros((0, len(SERIES_COLUMNS)))
        return np.concatenate(parts)

    def recorded_poses(self) -> list[Frame]:
        """The history's pose frames taken while the recording ran (every FRAME_TICKS)."""
        with self._lock:
            return list(self.recorded_frames)

    def session(self) -> Session:
        """The session so far: seed, start settings and the log of applied commands."""
        session: Session = self._wait(lambda _: Session.of(self.lab), None)
        return session

    def inject(self, fn: Callable[[Rig], None]) -> None:
        """Run fn on the live rig from the engine thread (tests and fault drills; not logged:
        a session with injections does not replay)."""
        self._wait(fn, None)

    def law_trace(self, key: str, seconds: float) -> tuple[np.ndarray, np.ndarray]:
        """Times and values of a numeric entry of the law's state over the last seconds."""
        return self.trace.window(key, seconds)

    def law_keys(self) -> list[str]:
        return self.trace.keys()
