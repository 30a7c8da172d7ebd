"""The tactile pads in a real browser (Playwright, Debian's Chromium) at 1600 x 1000: on a held
cup, each pad's taxel patch beside the contact arrows (the unloaded taxels navy, the loaded
one warm), gone when its box is cleared, and the chart panel's taxel image; screenshots saved
(tests/artifacts/tactile-held-cup.png: the README's docs/tactile-held-cup.png is one)."""

from __future__ import annotations

import numpy as np
import pytest
from playwright.sync_api import Browser, FrameLocator, Page

from tests.conftest import Served
from tests.test_contacts_browser import (
    VIEW_X,
    VIEW_Y,
    _shot,
    _state,
    _view_box,
    _wait_holding,
    set_tactile,
)
from tests.test_dashboard import ARTIFACTS, _wait, browser

__all__ = ["browser"]  # the module's browser fixture, shared with the dashboard's tests


def _toggle(viewer: FrameLocator, page: Page) -> None:
    viewer.locator("label", has_text="Tactile pads").first.click()
    page.wait_for_timeout(1500)  # the publisher's next frames, the browser's next render


def _heat_pixels(on: np.ndarray, off: np.ndarray) -> tuple[int, int]:
    """Of the pixels the taxel drawing changes, how many are in the scale's unloaded navy and
    how many in its loaded part (purple through red to yellow)."""
    changed = np.abs(on - off).sum(axis=2) > 60
    return int((changed & _navy(on)).sum()), int((changed & _loaded(on)).sum())


def _navy(px: np.ndarray) -> np.ndarray:
    """The scale's unloaded navy, seen directly or through the see-through cup (its orange
    at 0.3 over it)."""
    r, g, b = (px[..., i].astype(float) for i in range(3))
    return (b > g + 5) & (r < 130) & (g < 110)


def _loaded(px: np.ndarray) -> np.ndarray:
    """The scale's loaded part, purple to yellow (directly or through the cup)."""
    r, g, b = (px[..., i].astype(float) for i in range(3))
    return (r > 150) & (r > b + 50) & (g < 0.6 * r)


@pytest.mark.slow
@pytest.mark.usefixtures("lab")  # the shared server back at its defaults first
def test_tactile_patches_on_a_held_cup_in_the_view_and_the_chart_panel(
    server: Served, browser: Browser
) -> None:
    with server.client() as api:
        api.post("/api/run/resets").raise_for_status()  # a fresh grasp of the cup
        _wait(lambda: _state(api)["grasp"]["released"], timeout=60.0)
        page = browser.new_page(viewport={"width": 1600, "height": 1000})
        page.goto(server.url + "/")
        viewer = page.frame_locator("#viewer")
        viewer.locator("canvas").first.wait_for(state="visible", timeout=60_000)
        viewer.locator("label", has_text="Tactile full scale (N)").wait_for(timeout=60_000)
        viewer.locator(".uplot", has_text="Friction-cone use").wait_for(timeout=30_000)
        set_tactile(viewer, page, True)
        box = _view_box(page, viewer)
        assert box["x"] <= VIEW_X[0] and box["x"] + box["width"] >= VIEW_X[1]  # the 3D view
        # Round to the cup's side and closer, as the contacts' test: the pads press the cup's
        # far side from the default camera.
        cx, cy = (VIEW_X[0] + VIEW_X[1]) / 2, (VIEW_Y[0] + VIEW_Y[1]) / 2
        page.mouse.move(cx, cy)
        page.mouse.down()
        page.mouse.move(cx - 350, cy, steps=15)
        page.mouse.up()
        for _ in range(10):
            page.mouse.wheel(0, -200)
            page.wait_for_timeout(100)
        ARTIFACTS.mkdir(exist_ok=True)

        _wait_holding(api)
        api.patch("/api/run", json={"paused": True}).raise_for_status()
        held = _state(api)
        lit = [sum(x > 0.0 for x in f["taxels_n"]) for f in held["fingertips"]]
        assert lit == [1, 1, 1], held["fingertips"]
        page.wait_for_timeout(1500)
        shot = ARTIFACTS / "tactile-held-cup.png"
        on = _shot(page, shot)
        _toggle(viewer, page)
        off = _shot(page, ARTIFACTS / "tactile-off.png")
        image = viewer.locator("img[src^='blob:']")  # viser's GUI image (its icons are SVG)
        assert not image.is_visible()  # the chart panel's image goes with the patches
        _toggle(viewer, page)
        navy, loaded = _heat_pixels(on, off)
        assert navy > 40, "no unloaded taxels drawn on the pads"
        assert loaded > 40, "no loaded taxel drawn on the pads"

        # The chart panel's image: three 3 x 4 grids, a loaded cell in each.
        image.scroll_into_view_if_needed()
        image.wait_for(state="visible", timeout=10_000)
        image.screenshot(path=str(ARTIFACTS / "tactile-image.png"))
        from PIL import Image

        with Image.open(ARTIFACTS / "tactile-image.png") as im:
            px = np.asarray(im.convert("RGB"), dtype=np.int16)
        thirds = np.array_split(px[: int(px.shape[0] * 0.8)], 3, axis=1)
        for third in thirds:
            r, g = third[..., 0], third[..., 1]
            assert ((r > 100) & (r > g + 50)).sum() > 100  # the loaded taxel, purple to yellow
            assert _navy(third).sum() > 5 * 100  # the unloaded ones
        api.patch("/api/run", json={"paused": False, "speed": 1.0}).raise_for_status()
        page.close()
