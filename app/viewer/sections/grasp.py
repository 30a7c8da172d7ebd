"""Grasp: object, grasp type, grip strength, slip prevention on or off (from
app.live.settings)."""

from __future__ import annotations

from grasplab.app.live.records import Settings
from grasplab.app.live.settings import FORCE_MAX_N, GripControls, SceneControls
from grasplab.app.viewer.context import PanelContext
from grasplab.app.viewer.inputs import Handle, spec_input


class GraspSection:
    def __init__(self, ctx: PanelContext, st: Settings) -> None:
        gui, e = ctx.gui, ctx.engine
        self.object: Handle = spec_input(gui, SceneControls, "object", st.object)
        self.grasp: Handle = spec_input(gui, SceneControls, "grasp", st.grasp)
        ctx.control(self.object, lambda v: e.set_scene(str(v), str(self.grasp.value)))
        ctx.control(self.grasp, lambda v: e.set_scene(str(self.object.value), str(v)))
        self.grip = ctx.control(
            spec_input(gui, GripControls, "grip_n", st.force_ref_n[0]),
            lambda v: e.set_grip(grip_n=float(v)),
        )
        ctx.button("Default grip", lambda: e.set_force_refs(None))
        self.slip = ctx.control(
            gui.add_checkbox(
                "Slip prevention",
                st.slip_enabled,
                hint="seed 000's e_s, for whichever law runs; off sets it to zero",
            ),
            lambda v: e.set_slip(bool(v)),
        )

    def sync_settings(self, st: Settings) -> None:
        self.object.value = st.object
        self.grasp.value = st.grasp
        self.grip.value = min(max(st.force_ref_n[0], 0.0), FORCE_MAX_N)
        self.slip.value = st.slip_enabled
