"""The live lab's state and what the commands do to it: no threads, no clock, deterministic.

The threaded Engine (app.live.engine) applies commands here at the start of a tick and then
ticks; a headless replay (app.live.session) does the same from a session's log, so a session
replays to the same trajectory, bit for bit.
"""

from __future__ import annotations

import collections
import dataclasses
import logging
import threading
import time
from collections.abc import Callable
from typing import Any

from grasplab.app.batch.protocol import attach_pose_model
from grasplab.app.live.commands import (
    Act,
    ApplyPreset,
    Command,
    Fork,
    Perturb,
    Reset,
    SetController,
    SetDrag,
    SetForceRefs,
    SetGrip,
    SetParams,
    SetReferences,
    SetScene,
    SetSlip,
    SetSlipParams,
)
from grasplab.app.live.history import QUIET, Frame, History
from grasplab.app.live.records import ConflictError, EngineEvent, PerturbationRecord, Settings
from grasplab.app.rig import Rig, build_controller, grip_refs
from grasplab.controllers import CONTROLLERS
from grasplab.controllers.interface import Controller
from grasplab.controllers.presets import get_preset
from grasplab.controllers.slip import SlipParams
from grasplab.core.params import ParamError, ParamValue, params_dict, replace_params
from grasplab.sim.perturb import make_perturbations
from grasplab.sim.scene import SceneConfig, SceneError
from grasplab.sim.world import DivergenceError, World

log = logging.getLogger("grasplab.engine")

# Default grip of the live lab: 3x the least normal force friction allows (trials and Table 6
# use seed 000's precarious 1.6x). A lab that is left alone should keep holding; the grip
# slider goes down to the precarious range.
LIVE_SAFETY = 3.0
DIVERGE_AGAIN_S = 1.0  # a second divergence this soon after a reset restores default gains


def build_world(object_name: str, grasp: str, seed: int) -> World:
    """The scene (planning a grasp takes up to a few seconds: build it off the engine thread).

    Raises:
        ParamError: unknown names, or a grasp the hand cannot reach.
    """
    SetScene(object=object_name, grasp=grasp).check()
    try:
        return World.build(SceneConfig(object_name, grasp), seed=seed)
    except SceneError as e:
        raise ParamError(str(e)) from None


class LiveLab:
    """The rig, every law's parameters, slip prevention, the episode, events, perturbations,
    and the log of applied commands with the tick each was applied before.

    Args:
        object_name, grasp, controller: the scene to start with.
        slip: slip prevention on.
        seed: sensor noise seed.
        pose_model: seed 001's stable-pose GMM file for the hierarchical law.
        world: the start scene, if already built.
    """

    def __init__(
        self,
        object_name: str = "cup",
        grasp: str = "tri",
        controller: str = "parallel",
        slip: bool = True,
        seed: int = 0,
        pose_model: str | None = None,
        world: World | None = None,
    ) -> None:
        SetController(name=controller).check()
        self.start = {
            "object": object_name,
            "grasp": grasp,
            "controller": controller,
            "slip": slip,
            "seed": seed,
            "pose_model": pose_model,
        }
        self.seed = seed
        self.pose_model = pose_model
        self.lock = threading.Lock()  # guards events and perturbations for other threads
        self.params: dict[str, Any] = {n: c.params_type() for n, c in CONTROLLERS.items()}
        self.slip_params = SlipParams()
        self.slip_enabled = slip
        self.controller_name = controller
        self.preset: str | None = None
        self.references_cmd = SetReferences()
        world = world or build_world(object_name, grasp, seed)
        self.rig = Rig(world, self._law(controller), self.slip_params, None, LIVE_SAFETY)
        self.rig.slip_enabled = slip
        self.ticks = 0  # ticks applied since the start, across episodes
        self.episode = 0
        self.last_time = 0.0  # simulated time of the last tick, kept across a reset
        self.events: collections.deque[EngineEvent] = collections.deque(maxlen=50)
        self.perturbations: list[PerturbationRecord] = []
        self.pert_final: dict[int, str] = {}  # status of records whose episode has ended
        self._next_pert_id = 1
        self.version = 0
        self.scene_version = 0
        self.log: list[tuple[int, Command]] = []
        self.history = History()  # to scrub and fork from (app.live.history)
        self._noop = False
        self.on_new_episode: Callable[[], None] = lambda: None
        self.settings = Settings.of(self, self.version)

    # --- applying commands ------------------------------------------------------------------

    def apply(self, cmd: Command, prepared: World | None = None) -> Any:
        """Apply one command now (before the next tick) and log it; a bad one raises
        ParamError and changes nothing. prepared: the world a SetScene was built into."""
        self._noop = False
        handler = _HANDLERS.get(type(cmd))
        result = handler(self, cmd, prepared) if handler else None
        # A command that changed nothing (a slider sent back its value) is not logged: the
        # session's log grows with what the user changed, not with how often a client asks.
        if not self._noop:
            self.log.append((self.ticks, cmd))
            self.history.checkpoint_due |= not isinstance(cmd, QUIET)
        return result

    def note(self, cmd: Command) -> None:
        """Log a command the engine applied itself (run controls): no effect on the lab."""
        self.log.append((self.ticks, cmd))

    def tick(self) -> None:
        """One control tick; a diverging simulation is reset (see _recover)."""
        self.history.before_tick(self)
        try:
            self.rig.tick()
        except DivergenceError as e:
            self._recover(str(e))
        self._report_slip_events()
        self.ticks += 1
        self.last_time = self.rig.world.time_s
        self.history.after_tick(self)

    def _set_params(self, cmd: SetParams, _: World | None) -> dict[str, ParamValue]:
        name = self.controller_name
        cls = CONTROLLERS[name].params_type
        new = replace_params(cls() if cmd.replace else self.params[name], cmd.overrides)
        if new == self.params[name]:
            self._noop = True
            return params_dict(new)
        self.params[name] = new
        self.rig.controller.params = new
        self.preset = None
        self.changed()
        return params_dict(new)

    def _set_controller(self, cmd: SetController, _: World | None) -> str:
        how = self.switch(cmd.name)
        if how != "unchanged":
            self.preset = None
        return how

    def _apply_preset(self, cmd: ApplyPreset, _: World | None) -> str:
        preset = get_preset(cmd.name)
        self.params[preset.law] = preset.law_params(CONTROLLERS[preset.law].params_type)
        self.slip_params = preset.slip_params()
        rig = self.rig
        rig.set_slip_params(self.slip_params)
        # Slip prevention starts afresh under the new settings; the law taking over absorbs
        # the old e_s in its own state (its hand-over starts from the last targets).
        rig.slip.reset()
        rig.obs.slip_pos_m[:] = 0.0
        rig.obs.slip_force_n[:] = 0.0
        how = self.switch(preset.law, fresh=True)
        self.preset = cmd.name
        self.event("preset", f"preset {cmd.name} loaded ({preset.law}, {how})")
        return how

    def _act(self, cmd: Act, _: World | None) -> str:
        ctrl = self.rig.controller
        if cmd.action not in ctrl.actions:
            names = ", ".join(ctrl.actions) or "none"
            raise ParamError(
                f"action: unknown {cmd.action!r} for {self.controller_name}; allowed: {names}"
            )
        ctrl.act(cmd.action)
        self.event("action", f"{self.controller_name}: {cmd.action}")
        return cmd.action

    def _set_slip(self, cmd: SetSlip, _: World | None) -> bool:
        self.slip_enabled = self.rig.slip_enabled = cmd.enabled
        self.changed()
        return cmd.enabled

    def _set_slip_params(self, cmd: SetSlipParams, _: World | None) -> dict[str, ParamValue]:
        new = replace_params(self.slip_params, cmd.overrides, prefix="slip.")
        if new == self.slip_params:
            self._noop = True
            return params_dict(new)
        self.slip_params = new
        self.rig.set_slip_params(self.slip_params)
        self.preset = None
        self.changed()
        return params_dict(self.slip_params)

    def _set_force_refs(self, cmd: SetForceRefs, _: World | None) -> tuple[float, ...]:
        out = self.rig.set_force_refs(cmd.refs)
        self.changed()
        return out

    def _set_grip(self, cmd: SetGrip, _: World | None) -> tuple[float, ...]:
        refs: tuple[float, float, float] | None
        if cmd.default:
            refs = None
        elif cmd.grip_n is not None:
            refs = grip_refs(cmd.grip_n, self.rig.grasp)
        else:
            given = (cmd.thumb_n, cmd.index_n, cmd.middle_n)
            if all(v is None for v in given):
                return self.rig.force_ref_n  # nothing asked: nothing changes
            now = self.rig.force_ref_n
            refs = (
                now[0] if cmd.thumb_n is None else cmd.thumb_n,
                now[1] if cmd.index_n is None else cmd.index_n,
                now[2] if cmd.middle_n is None else cmd.middle_n,
            )
        out = self.rig.set_force_refs(refs)
        self.changed()
        return out

    def _set_scene(self, cmd: SetScene, prepared: World | None) -> tuple[str, str]:
        world = prepared or build_world(cmd.object, cmd.grasp, self.seed)
        # x_ds from another object may not exist in the new grasp (the book has no pinch):
        # then the planner's, and an event says so; nothing is changed before this is known.
        fallback = ""
        try:
            references = self.references_cmd.references(cmd.grasp, self.rig.world.cfg.hand)
        except (ParamError, ConflictError) as e:
            references, fallback = None, f"; {e}, so x_ds from the planner"
            self.references_cmd = SetReferences()
        custom = self.rig.force_ref_n if self.rig.custom_force_ref else None
        self._report_slip_events(end=True)  # the old scene's event under way ends with it
        self.rig = Rig(
            world, self._law(self.controller_name), self.slip_params, custom, LIVE_SAFETY
        )
        self.rig.set_references(references)
        self.rig.slip_enabled = self.slip_enabled
        self.scene_version += 1
        self.new_episode("scene", f"scene changed to {cmd.object} ({cmd.grasp}){fallback}")
        return cmd.object, cmd.grasp

    def _set_references(self, cmd: SetReferences, _: World | None) -> str:
        references = cmd.references(self.rig.grasp, self.rig.world.cfg.hand)  # bad: no change
        self.references_cmd = cmd
        self.rig.set_references(references)
        self.rig.reset()
        self.changed()
        label = self.rig.references.source
        self.new_episode("references", f"references from {label}; grasp reset")
        return label

    def _reset(self, cmd: Reset, _: World | None) -> None:
        self.rig.reset()
        self.new_episode("reset", "reset by the user")

    def _perturb(self, cmd: Perturb, _: World | None) -> PerturbationRecord:
        parts = make_perturbations(cmd.type, cmd.spec)
        t = self.rig.world.time_s
        started = [dataclasses.replace(p, onset_s=t + p.onset_s) for p in parts]
        for p in started:
            self.rig.perturb(p)
        rec = PerturbationRecord(
            self._next_pert_id,
            cmd.type,
            started[0].onset_s,
            max(p.end_s for p in started),
            self.episode,
            dict(cmd.spec),
        )
        self._next_pert_id += 1
        with self.lock:
            self.perturbations.append(rec)
        return rec

    def _set_drag(self, cmd: SetDrag, _: World | None) -> tuple[float, ...] | None:
        self.rig.world.set_drag(None if cmd.target_m is None else cmd.request())
        return cmd.target_m

    def _fork(self, cmd: Fork, _: World | None) -> Frame:
        frame = self.history.fork(self, cmd)
        self.new_episode("fork", f"continued from t = {frame.time_s:.3f} s (tick {frame.tick})")
        self.last_time = frame.time_s
        return frame

    # --- law switching, episodes, events ------------------------------------------------------

    def switch(self, name: str, fresh: bool = False) -> str:
        """Make name the running law. A law that can take over (handover(obs, cmd)) starts
        from the last command without a jump; any other resets the grasp (a new episode).
        fresh: a new instance (new parameters) takes over even if the law is the same."""
        if name == self.controller_name and not fresh:
            return "unchanged"
        old = self.controller_name
        self.controller_name = name
        ctrl = self._law(name)
        rig = self.rig
        rig.set_controller(ctrl)
        if ctrl.hands_over:
            ctrl.handover(rig.obs, rig.cmd)
            self.event("controller", f"{old} -> {name}: handed over without a jump")
            return "handed over"
        rig.reset()
        self.new_episode(
            "controller", f"{old} -> {name}: {name} cannot take over a live grasp; grasp reset"
        )
        return "reset"

    def _law(self, name: str) -> Controller:
        ctrl = build_controller(name, self.params[name])
        if self.pose_model and ctrl.uses_pose_model:
            attach_pose_model(ctrl, self.pose_model)
        return ctrl

    def _recover(self, reason: str) -> None:
        """A diverging simulation resets to the initial scene; if it diverges again right
        away, the running law's gains go back to their defaults as well."""
        t = self.rig.world.time_s
        log.warning("simulation diverged: %s", reason)
        self.event("diverged", f"simulation diverged: {reason}; reset to the initial scene")
        if t < DIVERGE_AGAIN_S:
            name = self.controller_name
            self.params[name] = CONTROLLERS[name].params_type()
            self.rig.controller.params = self.params[name]
            again = f"diverged again within {DIVERGE_AGAIN_S:g} s: {name} gains back to default"
            self.event("diverged", again)
        self.rig.reset()
        self.new_episode(None, "")

    def new_episode(self, kind: str | None, message: str) -> None:
        self._report_slip_events()  # the event the reset ended (Rig.reset)
        if kind != "fork":  # a fork keeps the history before its tick
            self.history.clear()
        with self.lock:
            for r in self.perturbations:
                if r.id not in self.pert_final and r.episode == self.episode:
                    self.pert_final[r.id] = "done" if self.last_time >= r.end_s else "cancelled"
        self.episode += 1
        self.on_new_episode()
        if kind is not None:
            self.event(kind, message)
        self.changed()

    def event(self, kind: str, message: str) -> None:
        with self.lock:
            self.events.append(EngineEvent(self.rig.world.time_s, time.time(), kind, message))
        self.changed()

    def _report_slip_events(self, end: bool = False) -> None:
        """The rig's slip events completed since the last call (end: it ends the one under way)."""
        with self.lock:  # the snapshot copies the events under it (0.7 us a tick, measured)
            self.events.extend(map(EngineEvent.of_slip, self.rig.slip_events.take(end)))

    def changed(self) -> None:
        self.version += 1
        self.settings = Settings.of(self, self.version)


_HANDLERS: dict[type, Callable[[LiveLab, Any, World | None], Any]] = {
    SetParams: LiveLab._set_params,
    SetController: LiveLab._set_controller,
    ApplyPreset: LiveLab._apply_preset,
    Act: LiveLab._act,
    SetSlip: LiveLab._set_slip,
    SetSlipParams: LiveLab._set_slip_params,
    SetForceRefs: LiveLab._set_force_refs,
    SetGrip: LiveLab._set_grip,
    SetScene: LiveLab._set_scene,
    SetReferences: LiveLab._set_references,
    Reset: LiveLab._reset,
    Perturb: LiveLab._perturb,
    SetDrag: LiveLab._set_drag,
    Fork: LiveLab._fork,
}
