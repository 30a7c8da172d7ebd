"""One browser's control panel: run controls, grasp, controller gains (from the parameter
specs), perturbations, recording, and the live charts. Callbacks only enqueue engine commands;
sync() brings every control back in line with the engine, so a change made in one browser or
over HTTP shows in all of them."""

from __future__ import annotations

import hmac
import logging
from collections.abc import Callable
from typing import Any

import viser

from grasplab.app.live.engine import ConflictError, Engine, EngineError, Snapshot
from grasplab.app.live.records import Settings
from grasplab.app.live.telemetry import to_csv
from grasplab.app.rig import SERIES_COLUMNS, grip_refs
from grasplab.app.viewer.charts import ChartPanel, PlotSet
from grasplab.app.viewer.inputs import Handle, coerce, param_input
from grasplab.controllers import CONTROLLERS
from grasplab.controllers.presets import PRESETS
from grasplab.controllers.slip import SlipParams
from grasplab.controllers.spec import ParamError, ParamInfo, param_infos, params_dict
from grasplab.sim.objects import GRASPS, OBJECTS
from grasplab.sim.perturb import REQUESTS

log = logging.getLogger("grasplab.panels")

CUSTOM = "(custom)"  # the preset menu's entry once settings differ from every preset


class Panel:
    """The GUI of one connected client.

    Args:
        client: the viser client.
        engine: the live engine.
        plots: the shared chart feeder.
        token: if set, controls stay disabled until this client enters it.
    """

    def __init__(
        self, client: viser.ClientHandle, engine: Engine, plots: PlotSet, token: str | None
    ) -> None:
        self.client = client
        self.engine = engine
        self.token = token
        self.authorized = token is None
        self._controls: list[Handle] = []
        self._gain_handles: dict[str, Handle] = {}
        self._gains_for = ""
        self._version = -1
        snap = engine.snapshot()
        gui = client.gui
        with gui.add_folder("Status"):
            self.status = gui.add_markdown(self._status_text(snap))
            if token is not None:
                self._add_token_input()
        with gui.add_folder("Run"):
            self._add_run(snap)
        with gui.add_folder("Grasp"):
            self._add_grasp(snap.settings)
        with gui.add_folder("Controller"):
            self._add_controller(snap.settings)
        with gui.add_folder("Slip prevention", expand_by_default=False):
            self._add_slip(snap.settings)
        with gui.add_folder("Perturbations"):
            self._add_perturbations()
        with gui.add_folder("Record"):
            self._add_record()
        self.plots = ChartPanel(client, snap)
        self._set_enabled(self.authorized)
        self.sync(snap)

    # --- helpers ---------------------------------------------------------------------------

    def _control(self, handle: Handle, action: Callable[[Any], object]) -> Handle:
        """Register a control whose user changes run action(value) as an engine command."""
        self._controls.append(handle)

        def on_update(event: viser.GuiEvent) -> None:
            if event.client is None:
                return  # a value set by sync(), not by this user
            if not self.authorized:
                self._notify("Locked", "enter the access token to change the lab")
                return
            try:
                action(handle.value)
            except (ParamError, ConflictError, EngineError) as e:
                self._notify("Not applied", str(e))

        if isinstance(handle, viser.GuiButtonHandle):
            handle.on_click(on_update)
        else:
            handle.on_update(on_update)
        return handle

    def _button(self, label: str, action: Callable[[], object], **kw: Any) -> Handle:
        return self._control(self.client.gui.add_button(label, **kw), lambda _: action())

    def _notify(self, title: str, body: str) -> None:
        self.client.add_notification(title, body, auto_close_seconds=6.0, color="red")

    def _set_enabled(self, enabled: bool) -> None:
        for h in self._controls:
            h.disabled = not enabled

    def _add_token_input(self) -> None:
        box = self.client.gui.add_text("Access token", initial_value="", hint="needed to change")

        @box.on_update
        def _(_: viser.GuiEvent) -> None:
            ok = hmac.compare_digest(box.value.encode(), (self.token or "").encode())
            self.authorized = ok
            self._set_enabled(ok)

    # --- panels ----------------------------------------------------------------------------

    def _add_run(self, snap: Snapshot) -> None:
        gui, e = self.client.gui, self.engine
        self.paused = self._control(
            gui.add_checkbox("Paused", initial_value=snap.paused),
            lambda v: e.set_run(paused=bool(v)),
        )
        self._button("Step 1 tick", lambda: e.step(1))
        self._button("Step 10 ms", lambda: e.step(20))
        self._button("Reset", e.reset, color="red")
        self.speed = self._control(
            gui.add_slider("Speed (x real time)", 0.1, 1.0, 0.05, snap.speed),
            lambda v: e.set_run(speed=float(v)),
        )

    def _add_grasp(self, st: Settings) -> None:
        gui, e = self.client.gui, self.engine
        self.object: Handle = gui.add_dropdown("Object", tuple(OBJECTS), initial_value=st.object)
        self.grasp: Handle = gui.add_dropdown("Grasp", GRASPS, initial_value=st.grasp)
        self._control(self.object, lambda v: e.set_scene(str(v), str(self.grasp.value)))
        self._control(self.grasp, lambda v: e.set_scene(str(self.object.value), str(v)))
        self.grip = self._control(
            gui.add_slider(
                "Grip strength (N)",
                0.0,
                20.0,
                0.05,
                st.force_ref_n[0],
                hint="desired thumb force; index and middle share it",
            ),
            lambda v: e.set_force_refs(grip_refs(float(v), str(self.grasp.value))),
        )
        self._button("Default grip", lambda: e.set_force_refs(None))
        self.slip = self._control(
            gui.add_checkbox(
                "Slip prevention",
                st.slip_enabled,
                hint="seed 000's e_s, for whichever law runs; off sets it to zero",
            ),
            lambda v: e.set_slip(bool(v)),
        )

    def _add_controller(self, st: Settings) -> None:
        gui = self.client.gui
        self.preset = self._control(
            gui.add_dropdown(
                "Preset",
                (CUSTOM, *PRESETS),
                initial_value=st.preset or CUSTOM,
                hint="a named configuration: the papers' published laws and the lab's own",
            ),
            lambda v: None if v == CUSTOM else self.engine.apply_preset(str(v)),
        )
        self.controller = self._control(
            gui.add_dropdown("Law", tuple(CONTROLLERS), initial_value=st.controller),
            lambda v: self.engine.set_controller(str(v)),
        )
        self.law_state = gui.add_markdown("")
        self.actions_folder = gui.add_folder("Actions")
        self._action_handles: list[Handle] = []
        self.gains = gui.add_folder("Gains")
        self._build_gains(st)

    def _build_gains(self, st: Settings) -> None:
        """A slider for every parameter of the active controller, from its spec."""
        for h in self._gain_handles.values():
            self._controls.remove(h)
            h.remove()
        self._gain_handles = {}
        with self.gains:
            for info in param_infos(CONTROLLERS[st.controller].params_type):
                handle = param_input(self.client.gui, info, st.params[info.name])
                self._gain_handles[info.name] = self._control(handle, self._gain_setter(info))
        for h in self._action_handles:
            self._controls.remove(h)
            h.remove()
        self._action_handles = []
        with self.actions_folder:
            for action in CONTROLLERS[st.controller].actions:
                self._action_handles.append(self._button(action.capitalize(), self._action(action)))
        self.actions_folder.visible = bool(self._action_handles)
        self._gains_for = st.controller
        self._set_enabled(self.authorized)

    def _action(self, name: str) -> Callable[[], object]:
        return lambda: self.engine.act(name)

    def _gain_setter(self, info: ParamInfo) -> Callable[[Any], object]:
        name = info.name
        return lambda v: self.engine.set_params({name: coerce(info, v)})

    def _add_slip(self, st: Settings) -> None:
        """Slip prevention's detector and e_s settings, from their spec."""
        self._slip_handles: dict[str, Handle] = {}
        for info in param_infos(SlipParams):
            handle = param_input(self.client.gui, info, st.slip_params[info.name])

            def setter(v: Any, info: ParamInfo = info) -> object:
                return self.engine.set_slip_params({info.name: coerce(info, v)})

            self._slip_handles[info.name] = self._control(handle, setter)

    def _add_perturbations(self) -> None:
        """One group per kind of perturbation, its inputs from the request's spec (the same
        declaration the HTTP schema uses), and a button that triggers it with them."""
        gui = self.client.gui
        for kind, request in REQUESTS.items():
            with gui.add_folder(kind.capitalize(), expand_by_default=kind == "push"):
                handles: dict[str, tuple[ParamInfo, Handle]] = {}
                for info in param_infos(request):
                    handle = param_input(gui, info, params_dict(request())[info.name])
                    self._controls.append(handle)
                    handles[info.name] = (info, handle)
                self._button(
                    f"Trigger {kind}",
                    self._trigger(kind, handles),
                    color="blue",
                    hint=request.__doc__,
                )

    def _trigger(
        self, kind: str, handles: dict[str, tuple[ParamInfo, Handle]]
    ) -> Callable[[], object]:
        def trigger() -> object:
            values = {name: coerce(info, h.value) for name, (info, h) in handles.items()}
            vec = {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}
            return self.engine.perturb(kind, **vec)

        return trigger

    def _add_record(self) -> None:
        gui = self.client.gui
        self.recording = self._control(
            gui.add_checkbox("Recording", False, hint="the full-rate time series, up to 10 min"),
            lambda v: self.engine.set_recording(bool(v)),
        )
        self._button("Download CSV", self._download)

    def _download(self) -> None:
        rows = self.engine.recorded()
        name = "grasplab-recording.csv"
        if len(rows) == 0:  # nothing recorded: the telemetry ring (this episode, 60 s)
            rows, name = self.engine.telemetry.rows(), "grasplab-last-60s.csv"
        self.client.send_file_download(name, to_csv(SERIES_COLUMNS, rows).encode())

    # --- sync ------------------------------------------------------------------------------

    def _status_text(self, s: Snapshot) -> str:
        state = s.outcome if s.released else "closing (held by the scene)"
        if s.failure_reason:
            state += f" ({s.failure_reason})"
        lines = [
            f"**t** {s.time_s:8.3f} s · **RTF** {s.rtf:.2f} · lag p99 {s.tick_lag_p99_ms:.1f} ms"
            f" · dropped {s.dropped_ticks}",
            f"**grasp** {state}",
            f"**slip events** {s.slip_events} · **object slip** {s.object_slip_m * 1e3:.1f} mm"
            f" · **e_s** {s.slip_integral_m * 1e3:.2f} mm",
            _quality_text(s.quality),
        ]
        if s.events:
            ev = s.events[-1]
            lines.append(f"**last event** ({ev.kind}, t={ev.time_s:.2f} s): {ev.message}")
        if self.token is not None and not self.authorized:
            lines.append("*read-only: enter the access token to change the lab*")
        return "  \n".join(lines)

    def sync(self, snap: Snapshot) -> None:
        """Show the engine's state in this client's controls."""
        self.status.content = self._status_text(snap)
        self.law_state.content = _law_state_text(snap.controller_state)
        self.plots.sync(snap)
        self.paused.value = snap.paused
        self.speed.value = snap.speed
        self.recording.value = snap.recording
        st = snap.settings
        if st.version == self._version:
            return
        self._version = st.version
        if st.controller != self._gains_for:
            self._build_gains(st)
        self.controller.value = st.controller
        self.preset.value = st.preset or CUSTOM
        for name, h in self._gain_handles.items():
            h.value = st.params[name]
        for name, h in self._slip_handles.items():
            h.value = st.slip_params[name]
        self.object.value = st.object
        self.grasp.value = st.grasp
        self.grip.value = min(max(st.force_ref_n[0], 0.0), 20.0)
        self.slip.value = st.slip_enabled


def _quality_text(q: dict[str, object]) -> str:
    eps = q.get("epsilon")
    if eps is None:
        return "**grasp quality** (not yet computed)"
    closure = "force closure" if q.get("force_closure") else "no force closure"
    n = q.get("n_contacts")
    return f"**grasp quality** {closure} · **epsilon** {float(eps):.3f} ({n} contacts)"  # type: ignore[arg-type]


def _law_state_text(state: dict[str, object]) -> str:
    """The active law's internal state (integrators, modes, estimates) as a short list."""

    def fmt(v: object) -> str:
        if isinstance(v, float):
            return f"{v:.4g}"
        if isinstance(v, list | tuple):
            return "[" + ", ".join(fmt(x) for x in v) + "]"
        return str(v)

    return "  \n".join(f"`{k}` {fmt(v)}" for k, v in state.items()) or "*no internal state*"
