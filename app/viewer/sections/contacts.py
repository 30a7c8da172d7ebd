"""Contacts: whether the 3D view draws the hand-object contacts, and their force scale (from
app.viewer.contacts.ContactViewControls). A view setting: it sends no engine command."""

from __future__ import annotations

import viser

from grasplab.app.viewer.contacts import ContactView, ContactViewControls
from grasplab.app.viewer.inputs import spec_input


class ContactsSection:
    def __init__(self, gui: viser.GuiApi, view: ContactView) -> None:
        self.view = view
        self.shown = spec_input(gui, ContactViewControls, "shown", view.shown)
        self.scale = spec_input(
            gui, ContactViewControls, "force_scale_mm_per_n", view.force_scale_mm_per_n
        )
        gui.add_markdown(
            "Arrows: normal (thick) and tangential (thin) force the pad receives; colour: "
            "cone use |f_t| / (mu f_n), green stick to red on the cone; magenta dot: sliding. "
            "The object is drawn see-through meanwhile."
        )
        self.shown.on_update(lambda _: view.set(shown=bool(self.shown.value)))
        self.scale.on_update(lambda _: view.set(force_scale_mm_per_n=float(self.scale.value)))
        self._version = view.version

    def sync(self) -> None:
        """Show a change another browser made."""
        if self.view.version == self._version:
            return
        self._version = self.view.version
        if self.shown.value != self.view.shown:
            self.shown.value = self.view.shown
        if self.scale.value != self.view.force_scale_mm_per_n:
            self.scale.value = self.view.force_scale_mm_per_n
