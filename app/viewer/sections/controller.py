"""Controller: preset, law, the law's internal state, its actions and its gains (one control
per parameter of its spec, rebuilt when another law runs)."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from grasplab.app.live.engine import Snapshot
from grasplab.app.live.records import Settings
from grasplab.app.viewer.context import PanelContext
from grasplab.app.viewer.inputs import Handle, coerce, param_input
from grasplab.controllers import CONTROLLERS
from grasplab.controllers.presets import PRESETS
from grasplab.core.params import ParamInfo, param_infos

CUSTOM = "(custom)"  # the preset menu's entry once settings differ from every preset


class ControllerSection:
    def __init__(self, ctx: PanelContext, st: Settings) -> None:
        self.ctx = ctx
        gui, e = ctx.gui, ctx.engine
        self.preset = ctx.control(
            gui.add_dropdown(
                "Preset",
                (CUSTOM, *PRESETS),
                initial_value=st.preset or CUSTOM,
                hint="a named configuration: the papers' published laws and the lab's own",
            ),
            lambda v: None if v == CUSTOM else e.apply_preset(str(v)),
        )
        self.law = ctx.control(
            gui.add_dropdown("Law", tuple(CONTROLLERS), initial_value=st.controller),
            lambda v: e.set_controller(str(v)),
        )
        self.law_state = gui.add_markdown("")
        self.actions_folder = gui.add_folder("Actions")
        self.gains = gui.add_folder("Gains")
        self._gain_handles: dict[str, Handle] = {}
        self._action_handles: list[Handle] = []
        self._gains_for = ""
        self._build(st)

    def _build(self, st: Settings) -> None:
        """A control for every parameter of the running law, from its spec."""
        ctx = self.ctx
        for h in [*self._gain_handles.values(), *self._action_handles]:
            ctx.forget(h)
        self._gain_handles, self._action_handles = {}, []
        law = CONTROLLERS[st.controller]
        with self.gains:
            for info in param_infos(law.params_type):
                handle = param_input(ctx.gui, info, st.params[info.name])
                self._gain_handles[info.name] = ctx.control(handle, self._setter(info))
        with self.actions_folder:
            for action in law.actions:
                self._action_handles.append(ctx.button(action.capitalize(), self._act(action)))
        self.actions_folder.visible = bool(self._action_handles)
        self._gains_for = st.controller
        ctx.set_enabled(ctx.authorized)

    def _act(self, name: str) -> Callable[[], object]:
        return lambda: self.ctx.engine.act(name)

    def _setter(self, info: ParamInfo) -> Callable[[Any], object]:
        name = info.name
        return lambda v: self.ctx.engine.set_params({name: coerce(info, v)})

    def sync(self, snap: Snapshot) -> None:
        self.law_state.content = _law_state_text(snap.controller_state)

    def sync_settings(self, st: Settings) -> None:
        if st.controller != self._gains_for:
            self._build(st)
        self.law.value = st.controller
        self.preset.value = st.preset or CUSTOM
        for name, h in self._gain_handles.items():
            h.value = st.params[name]


def _law_state_text(state: dict[str, object]) -> str:
    """The running law's internal state (integrators, modes, estimates) as a short list."""

    def fmt(v: object) -> str:
        if isinstance(v, float):
            return f"{v:.4g}"
        if isinstance(v, list | tuple):
            return "[" + ", ".join(fmt(x) for x in v) + "]"
        return str(v)

    return "  \n".join(f"`{k}` {fmt(v)}" for k, v in state.items()) or "*no internal state*"
