"""A finished A/B comparison in the lab: its body poses over HTTP (GET /api/comparisons/{id}/
poses, Lab.comparison_poses) and, in a real browser (Playwright driving Debian's Chromium) at
1600 x 1000, shown from the Compare folder as two ghosts over the scene with its charts and
slip metrics; the screenshot saved as docs/ab-ghost.png."""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from playwright.sync_api import Browser, FrameLocator, Page

from grasplab.client import Lab, LabError
from tests.conftest import Served
from tests.test_dashboard import _wait, browser

__all__ = ["browser"]  # the dashboard tests' browser fixture

DOCS = Path(__file__).resolve().parent.parent / "docs"
TRIAL = {  # seed 000 Table 6's cup under one 1 cm push at 4 cm/s, 3 s (the push at 2.2 s)
    "controller": "parallel",
    "preset": "seed000",
    "object": "cup",
    "grasp": "tri",
    "pushes": 1,
    "duration_s": 3.0,
    "seed": 3,
}
B = {"controller": "parallel", "preset": "lab-parallel", "slip": False}  # lets the cup go
SHOT_S = 2.5  # B's cup 2 cm below A's: their parting in one picture
VIEW_X, VIEW_Y = (480, 1250), (40, 1000)  # the 3D view between the two panels


@pytest.fixture(scope="module")
def finished(server: Served) -> dict[str, Any]:
    with Lab(server.url) as lab:
        job = lab.compare(TRIAL, B)
        done = lab.wait_comparison(job["id"], timeout=300.0)
    assert done["status"] == "done", done.get("error")
    return done


@pytest.mark.slow
def test_a_comparisons_poses_start_alike_and_part_after_the_push(
    lab: Lab, finished: dict[str, Any]
) -> None:
    job_id = finished["id"]
    assert finished["poses"] == f"/api/comparisons/{job_id}/poses"
    assert "poses" not in finished["result"]  # the result stays small; the poses apart
    poses = lab.comparison_poses(job_id)
    bodies, o = poses["bodies"], poses["object"]
    assert bodies[o] == "object" and {"palm", "index_cap", "probe"} <= set(bodies)
    assert poses["hz"] == 50.0 and poses["labels"] == ["seed000, slip on", "lab-parallel, slip off"]
    a, b = ({k: np.array(poses[s][k]) for k in ("time_s", "pos_m", "quat")} for s in ("a", "b"))
    n = len(a["time_s"])
    assert n == 151 and a["pos_m"].shape == (n, len(bodies), 3) == b["pos_m"].shape
    assert a["quat"].shape == (n, len(bodies), 4)
    assert a["time_s"][0] == 0.0
    np.testing.assert_array_equal(a["pos_m"][0], b["pos_m"][0])  # the same seeded start
    np.testing.assert_array_equal(a["quat"][0], b["quat"][0])
    push_s = finished["result"]["a"]["events"][0]["onset_s"]
    apart_mm = 1e3 * np.linalg.norm(a["pos_m"][:, o] - b["pos_m"][:, o], axis=1)
    assert apart_mm[a["time_s"] < push_s].max() < 1.0
    assert apart_mm[a["time_s"] > push_s + 0.5].min() > 20.0  # B's cup dropped
    with pytest.raises(LabError) as e:
        lab.comparison_poses(10**6)
    assert e.value.status == 404


def _view(page: Page, path: Path) -> np.ndarray:
    """The 3D view's pixels between the panels (RGB); the page saved at path."""
    from PIL import Image

    page.screenshot(path=str(path))
    with Image.open(path) as im:
        rgb = np.asarray(im.convert("RGB"), dtype=np.int16)
    return rgb[VIEW_Y[0] : VIEW_Y[1], VIEW_X[0] : VIEW_X[1]]


def _blue(rgb: np.ndarray) -> int:
    """Pixels of A's ghost, lit and seen through: bluish (nothing in the live scene is but
    the axes' gizmo)."""
    r, g, b = rgb[..., 0], rgb[..., 1], rgb[..., 2]
    return int(np.count_nonzero((b - r > 30) & (b - g > 15)))


def _control(viewer: FrameLocator, label: str) -> Any:
    """A viser input found by its label's exact text."""
    lab = viewer.locator("label", has_text=re.compile(f"^{re.escape(label)}$"))
    return viewer.locator(f'[id="{lab.get_attribute("for")}"]')


@pytest.mark.slow
@pytest.mark.usefixtures("lab")  # the shared server back at its defaults first
def test_a_comparison_shown_from_the_compare_folder_draws_ghosts_charts_and_metrics(
    server: Served,
    browser: Browser,
    finished: dict[str, Any],
    tmp_path: Path,
) -> None:
    job_id = finished["id"]
    page = browser.new_page(viewport={"width": 1600, "height": 1000})
    page.goto(server.url + "/")
    viewer = page.frame_locator("#viewer")
    viewer.locator("canvas").first.wait_for(state="visible", timeout=60_000)
    show = viewer.get_by_role("button", name="Show in 3D")
    show.wait_for(timeout=60_000)
    page.wait_for_timeout(1500)
    before = _view(page, tmp_path / "live.png")
    option = f"#{job_id}: seed000, slip on vs lab-parallel, slip off"
    _control(viewer, "comparison").click()  # finished before the page: offered from the start
    viewer.get_by_role("option", name=option, exact=True).click()
    show.click()
    viewer.get_by_role("button", name="Hide").wait_for(timeout=30_000)
    # The charts and the slip metrics, in the chart panel's A/B tab.
    viewer.get_by_role("tab", name="A/B compare").click()
    for title in ("A/B: object slip", "A/B: grip force"):
        chart = viewer.locator(".uplot", has_text=title)
        chart.wait_for(timeout=30_000)
        legend = chart.locator(".u-legend").inner_text()
        assert "seed000, slip on" in legend and "lab-parallel, slip off" in legend, legend
        assert "B - A" in legend
    table = viewer.locator("table", has_text="detection latency (ms)")
    table.wait_for(timeout=30_000)
    text = table.inner_text()
    assert "held" in text and "dropped" in text and "time to recover (ms)" in text
    # To the moment B's cup has slid 2 cm from A's, with the slider's keys (0.02 s a step).
    thumb = _control(viewer, "time (s)").locator("[role=slider]")
    thumb.press("Home")
    for _ in range(round(SHOT_S / 0.02)):
        thumb.press("ArrowRight")
    _wait(lambda: abs(float(thumb.get_attribute("aria-valuenow") or 0) - SHOT_S) < 1e-6)
    page.wait_for_timeout(2000)  # the publisher's next frames, the browser's next render
    DOCS.mkdir(exist_ok=True)
    after = _view(page, DOCS / "ab-ghost.png")
    assert _blue(after) > _blue(before) + 1000, (_blue(before), _blue(after))
    # Play: the slider follows the replay.
    viewer.get_by_role("button", name="Play / pause").click()
    _wait(lambda: float(thumb.get_attribute("aria-valuenow") or 0) != SHOT_S, timeout=30.0)
    viewer.get_by_role("button", name="Hide").click()
    show.wait_for(timeout=30_000)
    page.wait_for_timeout(2000)
    hidden = _view(page, tmp_path / "hidden.png")
    assert _blue(hidden) < _blue(after) - 1000  # the ghosts gone again
    page.close()
