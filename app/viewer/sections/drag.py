"""Drag: grab the object in the 3D view and pull it (sim.drag's bounded spring), through a
gizmo this browser's scene shows on the object while the box is ticked; each move of the
gizmo is a logged engine command, so a session with drags replays bit for bit."""

from __future__ import annotations

from typing import Any

import numpy as np

from grasplab.app.live.records import EngineError, Snapshot
from grasplab.app.viewer.context import PanelContext
from grasplab.app.viewer.inputs import Handle, param_input
from grasplab.core.params import ParamError, ParamInfo, param_infos, params_dict
from grasplab.sim.drag import DragRequest

GIZMO = "/drag"  # the gizmo's scene node (this client's scene only)
SPRING = ("stiffness_n_per_m", "max_force_n")  # the spring's settings in the panel


class DragSection:
    def __init__(self, ctx: PanelContext) -> None:
        self.ctx = ctx
        gui = ctx.gui
        self.box = ctx.control(
            gui.add_checkbox(
                "Drag the object",
                False,
                hint="a gizmo on the object: move it and a spring pulls the object after it",
            ),
            lambda v: self._toggle(bool(v)),
        )
        defaults = params_dict(DragRequest())
        self.inputs: dict[str, tuple[ParamInfo, Handle]] = {}
        for info in param_infos(DragRequest):
            if info.name in SPRING:
                handle = param_input(gui, info, defaults[info.name])
                ctx.controls.append(handle)
                self.inputs[info.name] = (info, handle)
        self.force = gui.add_markdown("*not dragging*")
        self.gizmo: Any = None

    def _spring(self) -> dict[str, float]:
        return {name: float(h.value) for name, (_, h) in self.inputs.items()}  # numbers

    def _toggle(self, on: bool) -> None:
        if not on:
            if self.gizmo is not None:
                self.gizmo.remove()
                self.gizmo = None
            self.ctx.engine.release_drag()
            return
        if self.gizmo is None:
            at = self.ctx.engine.snapshot().object_pos_m
            self.gizmo = self.ctx.client.scene.add_transform_controls(
                GIZMO, scale=0.08, disable_rotations=True, position=np.asarray(at), depth_test=False
            )
            self.gizmo.on_update(lambda _: self._move())
        self._move()

    def _move(self) -> None:
        x, y, z = (float(v) for v in self.gizmo.position)
        spring = self._spring()
        try:  # a point outside the drag's declared range is refused, and said
            self.ctx.engine.drag((x, y, z), spring["stiffness_n_per_m"], spring["max_force_n"])
        except (ParamError, EngineError) as e:
            self.ctx.notify("Not applied", str(e))

    def sync(self, snap: Snapshot) -> None:
        """While dragging: how far the object trails the gizmo, and the spring's pull."""
        if self.gizmo is None:
            return
        gap = np.asarray(self.gizmo.position) - np.asarray(snap.object_pos_m)
        spring = self._spring()
        pull = min(spring["stiffness_n_per_m"] * float(np.linalg.norm(gap)), spring["max_force_n"])
        self.force.content = (
            f"**dragging**: the object {np.linalg.norm(gap) * 1000:.1f} mm from the gizmo, "
            f"pulled with about {pull:.2f} N (at most {spring['max_force_n']:g} N)"
        )
