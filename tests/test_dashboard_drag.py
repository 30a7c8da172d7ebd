"""Drag in the dashboard, in a real browser (Playwright driving Debian's Chromium): the box
puts a gizmo on the object and holds it with the spring (a logged engine command), the panel
says so with the pull, and unticking it lets go."""

from __future__ import annotations

import pytest
from playwright.sync_api import Browser

from tests.conftest import Served
from tests.test_dashboard import ARTIFACTS, _wait, browser  # noqa: F401  (the fixture)


@pytest.mark.slow
@pytest.mark.usefixtures("lab")  # the shared server back at its defaults first
def test_the_drag_box_holds_the_object_with_the_spring_and_lets_go(
    server: Served,
    browser: Browser,  # noqa: F811
) -> None:
    with server.client() as api:

        def drags() -> list[dict[str, object]]:
            cmds = api.get("/api/session").json()["commands"]
            return [c for c in cmds if c["kind"] == "set_drag"]

        before = len(drags())
        page = browser.new_page(viewport={"width": 1600, "height": 1000})
        page.goto(server.viser_url)
        viewer = page
        label = viewer.locator("label", has_text="Drag the object")
        label.wait_for(timeout=60_000)
        viewer.locator(f'[id="{label.get_attribute("for")}"]').click()
        _wait(lambda: len(drags()) > before)
        held = drags()[-1]
        assert held["target_m"] is not None and held["max_force_n"] == 5.0
        viewer.get_by_text("dragging").first.wait_for(timeout=30_000)
        ARTIFACTS.mkdir(exist_ok=True)
        page.screenshot(path=str(ARTIFACTS / "dashboard-drag.png"))
        viewer.locator(f'[id="{label.get_attribute("for")}"]').click()
        _wait(lambda: drags()[-1]["target_m"] is None)  # let go
        page.close()
