"""A view setting's controls: whether something is drawn and its scale, from a declared
controls class, written to a shared view object (every browser's), sending no engine command."""

from __future__ import annotations

from typing import Any

import viser

from grasplab.app.viewer.inputs import spec_input


class ViewSettingSection:
    """Args:
    gui: the client's GUI.
    controls: the declared controls (a `shown` switch and the scale field).
    view: the shared view object (its fields; set(**fields); version).
    scale: the scale field's name.
    text: what the drawing shows.
    """

    def __init__(self, gui: viser.GuiApi, controls: type, view: Any, scale: str, text: str) -> None:
        self.view, self._field = view, scale
        self.shown = spec_input(gui, controls, "shown", view.shown)
        self.scale = spec_input(gui, controls, scale, getattr(view, scale))
        gui.add_markdown(text)
        self.shown.on_update(lambda _: view.set(shown=bool(self.shown.value)))
        self.scale.on_update(lambda _: view.set(**{scale: float(self.scale.value)}))
        self._version = view.version

    def sync(self) -> None:
        """Show a change another browser made."""
        if self.view.version == self._version:
            return
        self._version = self.view.version
        if self.shown.value != self.view.shown:
            self.shown.value = self.view.shown
        if self.scale.value != getattr(self.view, self._field):
            self.scale.value = getattr(self.view, self._field)
