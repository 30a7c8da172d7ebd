"""What every section of one browser's control panel shares: the client, the engine, and the
registry of controls that the access token locks and unlocks."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import viser

from grasplab.app.live.engine import ConflictError, Engine, EngineError
from grasplab.app.viewer.inputs import Handle
from grasplab.core.params import ParamError


class PanelContext:
    """One client's controls.

    Args:
        client: the viser client.
        engine: the live engine.
        token: if set, controls stay disabled until this client enters it.
    """

    def __init__(self, client: viser.ClientHandle, engine: Engine, token: str | None) -> None:
        self.client = client
        self.engine = engine
        self.token = token
        self.authorized = token is None
        self.controls: list[Handle] = []

    @property
    def gui(self) -> viser.GuiApi:
        return self.client.gui

    def control(self, handle: Handle, action: Callable[[Any], object]) -> Handle:
        """Register a control whose user changes run action(value) as an engine command
        (callbacks only enqueue commands; a refused one shows as a notification)."""
        self.controls.append(handle)

        def on_update(event: viser.GuiEvent) -> None:
            if event.client is None:
                return  # a value set by sync(), not by this user
            if not self.authorized:
                self.notify("Locked", "enter the access token to change the lab")
                return
            try:
                action(handle.value)
            except (ParamError, ConflictError, EngineError) as e:
                self.notify("Not applied", str(e))

        if isinstance(handle, viser.GuiButtonHandle):
            handle.on_click(on_update)
        else:
            handle.on_update(on_update)
        return handle

    def button(self, label: str, action: Callable[[], object], **kw: Any) -> Handle:
        return self.control(self.gui.add_button(label, **kw), lambda _: action())

    def forget(self, handle: Handle) -> None:
        """Remove a control (the gains of a law that stopped running)."""
        self.controls.remove(handle)
        handle.remove()

    def notify(self, title: str, body: str) -> None:
        self.client.add_notification(title, body, auto_close_seconds=6.0, color="red")

    def set_enabled(self, enabled: bool) -> None:
        for h in self.controls:
            h.disabled = not enabled
