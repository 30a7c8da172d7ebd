"""Contacts: whether the 3D view draws the hand-object contacts, and their force scale (from
app.viewer.contacts.ContactViewControls). A view setting: it sends no engine command."""

from __future__ import annotations

import viser

from grasplab.app.viewer.contacts import ContactView, ContactViewControls
from grasplab.app.viewer.sections.view_setting import ViewSettingSection


class ContactsSection(ViewSettingSection):
    def __init__(self, gui: viser.GuiApi, view: ContactView) -> None:
        text = (
            "Arrows: normal (thick) and tangential (thin) force the pad receives; colour: "
            "cone use |f_t| / (mu f_n), green stick to red on the cone; magenta dot: sliding. "
            "The object is drawn see-through meanwhile."
        )
        super().__init__(gui, ContactViewControls, view, "force_scale_mm_per_n", text)
