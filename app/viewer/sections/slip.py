"""Slip prevention: the detector's and e_s's settings, from controllers.slip.SlipParams."""

from __future__ import annotations

from typing import Any

from grasplab.app.live.records import Settings
from grasplab.app.viewer.context import PanelContext
from grasplab.app.viewer.inputs import Handle, coerce, param_input
from grasplab.controllers.slip import SlipParams
from grasplab.core.params import ParamInfo, param_infos


class SlipSection:
    def __init__(self, ctx: PanelContext, st: Settings) -> None:
        self.handles: dict[str, Handle] = {}
        for info in param_infos(SlipParams):
            handle = param_input(ctx.gui, info, st.slip_params[info.name])

            def setter(v: Any, info: ParamInfo = info) -> object:
                return ctx.engine.set_slip_params({info.name: coerce(info, v)})

            self.handles[info.name] = ctx.control(handle, setter)

    def sync_settings(self, st: Settings) -> None:
        for name, h in self.handles.items():
            h.value = st.slip_params[name]
