"""The contacts in a real browser (Playwright, Debian's Chromium) at 1600 x 1000: the arrows on
a held cup, in their cone-use colours, gone when the Contacts box is cleared, and redder
during a push before the slip detector reports; both screenshots saved."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

import httpx
import numpy as np
import pytest
from playwright.sync_api import Browser, FrameLocator, Page

from tests.conftest import Served
from tests.test_dashboard import ARTIFACTS, _wait, browser

__all__ = ["browser"]  # the module's browser fixture, shared with the dashboard's tests

PUSH_SPEED = 0.2  # x real time: the push's tenth of a second of sliding lasts half a second
# The 3D view between the chart panel (left, 470 px) and the control panel (right, from about
# 1270 px) on a 1600 x 1000 page: what the contacts' toggle may change there is their drawing.
VIEW_X, VIEW_Y = (480, 1250), (40, 1000)


def _shot(page: Page, path: Path) -> np.ndarray:
    """A screenshot saved at path; returns the 3D view's pixels between the panels (RGB)."""
    from PIL import Image

    page.screenshot(path=str(path))
    with Image.open(path) as im:
        rgb = np.asarray(im.convert("RGB"), dtype=np.int16)
    return rgb[VIEW_Y[0] : VIEW_Y[1], VIEW_X[0] : VIEW_X[1]]


def _arrow_pixels(on: np.ndarray, off: np.ndarray) -> np.ndarray:
    """The pixels the contact drawing changes: clearly different with it than without."""
    changed = np.abs(on - off).sum(axis=2) > 90
    return on[changed]


def _toggle(viewer: FrameLocator, page: Page) -> None:
    viewer.locator("label", has_text="Contacts").first.click()
    page.wait_for_timeout(1500)  # the publisher's next frames, the browser's next render


def set_tactile(viewer: FrameLocator, page: Page, shown: bool) -> None:
    """The Tactile pads box checked or not (a view setting every browser shares)."""
    label = viewer.locator("label", has_text="Tactile pads").first
    label.wait_for(timeout=60_000)
    if viewer.locator(f'[id="{label.get_attribute("for")}"]').is_checked() != shown:
        label.click()
        page.wait_for_timeout(1500)


def _force_scale(viewer: FrameLocator, page: Page, mm_per_n: float) -> None:
    label = viewer.locator("label", has_text="Force scale (mm/N)").first
    field = viewer.locator(f'[id="{label.get_attribute("for")}"]').locator("xpath=..")
    number = field.locator("input.mantine-NumberInput-input")
    number.fill(f"{mm_per_n:g}")
    number.press("Enter")
    page.wait_for_timeout(1500)  # the publisher's next frames, the browser's next render


def _shows(viewer: FrameLocator, time_s: float) -> None:
    """Until the viewer's status reads the paused engine's time: the 3D view is drawn from
    the same publisher, so it shows that moment (a screenshot before it once showed a view
    7 s behind the engine in a full run)."""
    viewer.get_by_text(f"{time_s:8.3f} s".strip()).first.wait_for(timeout=60_000)
    viewer.locator("body").page.wait_for_timeout(1500)  # the browser's next render


def _pixels_with_and_without(page: Page, viewer: FrameLocator, name: str) -> np.ndarray:
    """The arrows' pixels: the view with them against the view with them shrunk to 1 mm/N.
    Not against the Contacts box cleared: that also makes the cup opaque again, and the pads
    seen through it or not then count as the drawing's pixels, as the camera happens to sit."""
    on = _shot(page, ARTIFACTS / name)
    _force_scale(viewer, page, 1.0)
    off = _shot(page, ARTIFACTS / "contacts-off.png")
    _force_scale(viewer, page, 30.0)
    return _arrow_pixels(on, off)


@pytest.mark.slow
@pytest.mark.usefixtures("lab")  # the shared server back at its defaults first
def test_contact_arrows_on_a_held_cup_redden_in_a_push_before_the_detector(
    server: Served, browser: Browser
) -> None:
    with server.client() as api:
        api.post("/api/run/resets").raise_for_status()  # a fresh grasp of the cup
        _wait(lambda: _state(api)["grasp"]["released"], timeout=60.0)
        page = browser.new_page(viewport={"width": 1600, "height": 1000})
        page.goto(server.url + "/")
        viewer = page.frame_locator("#viewer")
        viewer.locator("canvas").first.wait_for(state="visible", timeout=60_000)
        viewer.locator("label", has_text="Force scale (mm/N)").wait_for(timeout=60_000)
        viewer.locator(".uplot", has_text="Friction-cone use").wait_for(timeout=30_000)
        # The taxels' patches off: they cover the contact points the arrows start from, and
        # keep the cup see-through with the arrows off (tests/test_tactile_browser.py).
        set_tactile(viewer, page, False)
        box = _view_box(page, viewer)
        assert box["x"] <= VIEW_X[0] and box["x"] + box["width"] >= VIEW_X[1]  # the 3D view
        # Round to the cup's side and closer (a drag orbits, the wheel dollies): the pads
        # press the cup's far side from the default camera.
        cx, cy = (VIEW_X[0] + VIEW_X[1]) / 2, (VIEW_Y[0] + VIEW_Y[1]) / 2
        page.mouse.move(cx, cy)
        page.mouse.down()
        page.mouse.move(cx - 350, cy, steps=15)
        page.mouse.up()
        for _ in range(6):
            page.mouse.wheel(0, -200)
            page.wait_for_timeout(100)
        ARTIFACTS.mkdir(exist_ok=True)

        _wait_holding(api)
        api.patch("/api/run", json={"paused": True}).raise_for_status()
        held = _state(api)
        assert len(held["contacts"]) == 3, held["grasp"]
        assert _mean_use(held) < 0.9 and not any(c["sliding"] for c in held["contacts"])
        _shows(viewer, held["time_s"])
        held_px = _pixels_with_and_without(page, viewer, "contacts-held.png")
        assert len(held_px) > 20, "no contact arrows drawn on the held cup"

        api.patch("/api/run", json={"paused": False, "speed": PUSH_SPEED}).raise_for_status()
        api.post("/api/perturbations", json={"kind": "push"}).raise_for_status()
        _wait(lambda: _on_cone(_state(api)), timeout=60.0)
        api.patch("/api/run", json={"paused": True}).raise_for_status()
        pushed = _state(api)
        assert _mean_use(pushed) >= 0.95
        assert not any(f["slip_signal"] for f in pushed["fingertips"]), "the detector fired"
        _shows(viewer, pushed["time_s"])
        push_px = _pixels_with_and_without(page, viewer, "contacts-push.png")
        assert len(push_px) > 20
        # Redder: of the arrows' pixels, more are red than on the held cup.
        assert _red_share(push_px) > _red_share(held_px) + 0.2, (
            _red_share(push_px),
            _red_share(held_px),
        )
        # Gone when the Contacts box is cleared: where the arrows were, the view changed.
        on = _shot(page, ARTIFACTS / "contacts-push.png")
        _force_scale(viewer, page, 1.0)
        arrows = np.abs(on - _shot(page, ARTIFACTS / "contacts-off.png")).sum(axis=2) > 90
        _force_scale(viewer, page, 30.0)
        _toggle(viewer, page)
        cleared = _shot(page, ARTIFACTS / "contacts-cleared.png")
        _toggle(viewer, page)
        still = np.abs(on - cleared).sum(axis=2)[arrows] <= 90  # an arrow pixel left as it was
        assert arrows.sum() > 20 and still.mean() < 0.2, still.mean()
        api.patch("/api/run", json={"paused": False, "speed": 1.0}).raise_for_status()
        set_tactile(viewer, page, True)
        page.close()


_LARGEST_CANVAS = """() => {
  let best = null;
  for (const c of document.querySelectorAll("canvas")) {
    const r = c.getBoundingClientRect();
    if (!best || r.width * r.height > best.width * best.height) best = r;
  }
  return {x: best.x, y: best.y, width: best.width, height: best.height};
}"""


def _view_box(page: Page, viewer: FrameLocator) -> dict[str, float]:
    """The 3D view's place on the page: the viewer frame's largest canvas (the charts draw
    on their own)."""
    frame = page.locator("#viewer").bounding_box()
    assert frame is not None
    box: dict[str, float] = viewer.locator("body").evaluate(_LARGEST_CANVAS)
    return box | {"x": frame["x"] + box["x"], "y": frame["y"] + box["y"]}


def _state(api: httpx.Client) -> dict[str, Any]:
    r = api.get("/api/state")
    r.raise_for_status()
    return dict(r.json())


def _wait_holding(api: httpx.Client, timeout: float = 60.0) -> None:
    """Until the cup is let go by the scene and held by the three pads."""
    deadline = time.monotonic() + timeout
    while True:
        s = _state(api)
        if s["grasp"]["released"] and s["time_s"] > 1.5 and len(s["contacts"]) == 3:
            return
        assert time.monotonic() < deadline, (s["time_s"], s["grasp"], s["contacts"], s["run"])
        time.sleep(0.1)


def _mean_use(s: dict[str, Any]) -> float:
    return float(np.mean([c["cone_use"] for c in s["contacts"]]))


def _on_cone(s: dict[str, Any]) -> bool:
    """The push has brought the contacts onto their cones and the detector has not fired."""
    near = len(s["contacts"]) == 3 and _mean_use(s) >= 0.95
    return near and not any(f["slip_signal"] for f in s["fingertips"])


def _red_share(px: np.ndarray) -> float:
    """Of the pixels in the cone-use colours, the share that are red (the cone's end) rather
    than green or yellow (the stick end); the see-through cup's orange is neither."""
    r, g, b = (px[:, i].astype(float) for i in range(3))
    red = (r > 100) & (g < 0.45 * r) & (b < 0.45 * r)
    stick = (g > 100) & (g > 0.75 * r) & (b < 0.5 * g)
    n = int(red.sum() + stick.sum())
    assert n > 20, "no pixels in the cone-use colours"
    return float(red.sum()) / n
