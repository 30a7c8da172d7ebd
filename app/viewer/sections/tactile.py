"""Tactile: whether the 3D view and the chart panel draw the pads' taxels, and the force at the
top of their colour scale (from app.viewer.tactile.TactileViewControls). A view setting: it
sends no engine command."""

from __future__ import annotations

import viser

from grasplab.app.viewer.sections.view_setting import ViewSettingSection
from grasplab.app.viewer.tactile import TactileView, TactileViewControls


class TactileSection(ViewSettingSection):
    def __init__(self, gui: viser.GuiApi, view: TactileView) -> None:
        text = (
            "Each sensed pad's 12 taxels (4 along, 3 across; ground truth, not what the hand "
            "senses: the slip detector reads the FSRs), coloured by the normal force of the "
            "contacts in each: navy 0 N to yellow at the full scale."
        )
        super().__init__(gui, TactileViewControls, view, "full_scale_n", text)
