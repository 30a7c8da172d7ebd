"""Tactile: whether the 3D view and the chart panel draw the pads' taxels, and the force at the
top of their colour scale (from app.viewer.tactile.TactileViewControls). A view setting: it
sends no engine command."""

from __future__ import annotations

import viser

from grasplab.app.viewer.inputs import spec_input
from grasplab.app.viewer.tactile import TactileView, TactileViewControls


class TactileSection:
    def __init__(self, gui: viser.GuiApi, view: TactileView) -> None:
        self.view = view
        self.shown = spec_input(gui, TactileViewControls, "shown", view.shown)
        self.scale = spec_input(gui, TactileViewControls, "full_scale_n", view.full_scale_n)
        gui.add_markdown(
            "Each sensed pad's 12 taxels (4 along, 3 across; ground truth, not what the hand "
            "senses: the slip detector reads the FSRs), coloured by the normal force of the "
            "contacts in each: navy 0 N to yellow at the full scale."
        )
        self.shown.on_update(lambda _: view.set(shown=bool(self.shown.value)))
        self.scale.on_update(lambda _: view.set(full_scale_n=float(self.scale.value)))
        self._version = view.version

    def sync(self) -> None:
        """Show a change another browser made."""
        if self.view.version == self._version:
            return
        self._version = self.view.version
        if self.shown.value != self.view.shown:
            self.shown.value = self.view.shown
        if self.scale.value != self.view.full_scale_n:
            self.scale.value = self.view.full_scale_n
