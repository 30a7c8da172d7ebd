"""Perturbations: one group per kind, its inputs from the request's spec (sim.perturb, the
same declaration the HTTP schema uses), and a button that triggers it with them."""

from __future__ import annotations

from collections.abc import Callable

from grasplab.app.viewer.context import PanelContext
from grasplab.app.viewer.inputs import Handle, coerce, param_input
from grasplab.core.params import ParamInfo, param_infos, params_dict
from grasplab.sim.perturb import REQUESTS


class PerturbSection:
    def __init__(self, ctx: PanelContext) -> None:
        self.ctx = ctx
        gui = ctx.gui
        for kind, request in REQUESTS.items():
            with gui.add_folder(kind.capitalize(), expand_by_default=kind == "push"):
                handles: dict[str, tuple[ParamInfo, Handle]] = {}
                defaults = params_dict(request())
                for info in param_infos(request):
                    handle = param_input(gui, info, defaults[info.name])
                    ctx.controls.append(handle)
                    handles[info.name] = (info, handle)
                ctx.button(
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
            body = {k: list(v) if isinstance(v, tuple) else v for k, v in values.items()}
            return self.ctx.engine.perturb(kind, **body)

        return trigger
