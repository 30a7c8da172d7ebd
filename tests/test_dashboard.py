"""The dashboard in a real browser: Playwright driving Debian's Chromium (not downloaded)."""

from __future__ import annotations

import time
from collections.abc import Iterator
from pathlib import Path

import pytest
from playwright.sync_api import Browser, sync_playwright

from tests.conftest import Served, start_server, stop_server

CHROMIUM = "/usr/bin/chromium"
# Headless flags for this machine: no GPU, no sandbox as root, no background networking
# (the closed network refuses those connections).
CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-quic",
    "--no-first-run",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--disable-default-apps",
]
ARTIFACTS = Path(__file__).resolve().parent / "artifacts"


@pytest.fixture(scope="module")
def browser() -> Iterator[Browser]:
    if not Path(CHROMIUM).exists():
        pytest.fail(f"{CHROMIUM} is missing: the README's test command installs Debian's chromium")
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS)
        yield b
        b.close()


def _wait(pred: object, timeout: float = 45.0) -> None:
    """Poll pred until true; the timeout is generous: on a loaded 2-core machine a browser
    round trip through the engine took over 15 s."""
    deadline = time.monotonic() + timeout
    while not pred():  # type: ignore[operator]
        assert time.monotonic() < deadline, "condition not met in time"
        time.sleep(0.1)


@pytest.mark.slow
@pytest.mark.usefixtures("lab")  # the shared server back at its defaults first
def test_dashboard_slider_and_push_reach_the_engine(server: Served, browser: Browser) -> None:
    with server.client() as api:
        api.patch("/api/run", json={"paused": False, "speed": 1.0}).raise_for_status()
        api.put("/api/controller/preset", json={"name": "lab-parallel"}).raise_for_status()
        api.put("/api/grip", json={"default": True}).raise_for_status()
        api.post("/api/run/resets").raise_for_status()  # a fresh grasp of the cup
        before_refs = api.get("/api/grip").json()
        pushes_before = len(api.get("/api/perturbations").json())

        page = browser.new_page(viewport={"width": 1600, "height": 1000})
        page.goto(server.url + "/")
        viewer = page.frame_locator("#viewer")
        viewer.locator("canvas").first.wait_for(state="visible", timeout=60_000)
        label = viewer.locator("label", has_text="Grip strength (N)")
        label.wait_for(timeout=60_000)
        # The force, position and slip charts: in the first viewport beside the 3D view,
        # without scrolling, each at least 400 px wide.
        for title in ("Fingertip force", "Slider position", "Slip signal"):
            chart = viewer.locator(".uplot", has_text=title)
            chart.wait_for(timeout=30_000)
            box = chart.bounding_box()
            assert box is not None, title
            assert box["width"] >= 400, (title, box)
            assert box["x"] >= 0 and box["x"] + box["width"] <= 1600, (title, box)
            assert box["y"] >= 0 and box["y"] + box["height"] <= 1000, (title, box)
            legend = chart.locator(".u-legend")  # uPlot draws the axes' captions on canvas
            assert "t (s)" in legend.inner_text(), title
        canvas = viewer.locator("canvas").first.bounding_box()
        assert canvas is not None and canvas["width"] >= 600  # the 3D view beside them
        ARTIFACTS.mkdir(exist_ok=True)
        page.wait_for_timeout(1500)
        page.screenshot(path=str(ARTIFACTS / "dashboard-1600x1000.png"))
        # ... and a chart of the active law's internal state (the parallel law's x_fs).
        viewer.get_by_role("tab", name="Law state").click()
        viewer.get_by_text("law state: x_fs_m").wait_for(timeout=30_000)
        viewer.get_by_role("tab", name="Live charts").click()

        _wait(lambda: api.get("/api/state").json()["grasp"]["released"], timeout=30.0)
        # Move the grip slider: click at 15 % of its track (range 0-20 N).
        slider = viewer.locator(f'[id="{label.get_attribute("for")}"]')
        box = slider.bounding_box()
        assert box is not None
        page.mouse.click(box["x"] + 0.15 * box["width"], box["y"] + box["height"] / 2)
        _wait(lambda: api.get("/api/grip").json()["thumb_n"] != before_refs["thumb_n"])
        refs = api.get("/api/grip").json()
        assert refs["custom"] is True
        assert 2.0 < refs["thumb_n"] < 4.0  # about 3 N, where the click landed
        assert refs["index_n"] == pytest.approx(refs["thumb_n"] / 2)  # tri: fingers share it

        viewer.get_by_role("button", name="Trigger push", exact=True).click()
        _wait(lambda: len(api.get("/api/perturbations").json()) > pushes_before)
        push = api.get("/api/perturbations").json()[-1]
        assert push["kind"] == "push"

        def probe_moved() -> bool:
            tel = api.get("/api/telemetry", params={"since": push["onset_s"], "every": 10}).json()
            col = tel["columns"].index("probe_travel_m")
            return max((r[col] for r in tel["rows"]), default=0.0) > 0.005

        _wait(probe_moved, timeout=30.0)

        # A gain set over HTTP moves its slider in the browser.
        api.patch("/api/controller/params", json={"kd_ns_per_m": 1500.0}).raise_for_status()
        spec = {i["name"]: i for i in api.get("/api/controller").json()["spec"]}
        kd = viewer.locator("label", has_text=spec["kd_ns_per_m"]["title"])
        thumb = viewer.locator(f'[id="{kd.get_attribute("for")}"] [role=slider]')
        _wait(lambda: thumb.get_attribute("aria-valuenow") == "1500")
        api.put("/api/controller/params", json={}).raise_for_status()

        # The Preset menu: a preset loaded over HTTP shows in it, and picking one loads it.
        api.put("/api/controller/preset", json={"name": "seed001-baseline"}).raise_for_status()
        preset = viewer.locator("label", has_text="Preset")
        menu = viewer.locator(f'[id="{preset.get_attribute("for")}"]')
        _wait(lambda: menu.input_value() == "seed001-baseline")
        menu.click()
        viewer.get_by_role("option", name="seed000", exact=True).click()
        _wait(lambda: api.get("/api/controller").json()["preset"] == "seed000")
        assert api.get("/api/controller").json()["name"] == "parallel"
        api.put("/api/controller/preset", json={"name": "lab-parallel"}).raise_for_status()
        spec = api.get("/api/slip").json()["spec"]
        api.patch("/api/slip/params", json={i["name"]: i["default"] for i in spec})

        page.wait_for_timeout(1500)  # let the charts show the push
        shot = ARTIFACTS / "dashboard.png"
        page.screenshot(path=str(shot))
        _assert_drawn(shot)
        page.close()
        api.put("/api/grip", json={"default": True})


@pytest.mark.slow
def test_viewer_controls_stay_locked_without_the_token(browser: Browser) -> None:
    s = start_server(token="s3cret")
    try:
        page = browser.new_page(viewport={"width": 1600, "height": 1000})
        page.goto(s.viser_url)
        label = page.locator("label", has_text="Grip strength (N)")
        label.wait_for(timeout=60_000)
        thumb = page.locator(f'[id="{label.get_attribute("for")}"] [role=slider]')
        _wait(lambda: thumb.get_attribute("aria-disabled") == "true")
        token_label = page.locator("label", has_text="Access token")
        row = page.locator("div.mantine-Flex-root", has=token_label).last
        row.locator("input").fill("s3cret")
        _wait(lambda: thumb.get_attribute("aria-disabled") == "false")
        page.close()
    finally:
        stop_server(s)


@pytest.mark.slow
def test_a_session_recorded_in_the_dashboard_replays_headless_bit_for_bit(
    browser: Browser,
) -> None:
    """Grip change, gain change, a push and a law switch, all made in the browser; the
    session downloaded over HTTP re-runs headless to the same trajectory, to the last bit."""
    import re

    import numpy as np

    from grasplab.app.live.session import Session, replay
    from grasplab.client import Lab

    s = start_server()
    try:
        with Lab(s.url) as lab:
            page = browser.new_page(viewport={"width": 1600, "height": 1000})
            page.goto(s.viser_url)

            def slider(title: str) -> object:
                label = page.locator("label", has_text=title)
                label.wait_for(timeout=60_000)
                return page.locator(f'[id="{label.get_attribute("for")}"]')

            def click_at(loc: object, frac: float) -> None:
                box = loc.bounding_box()  # type: ignore[attr-defined]
                assert box is not None
                page.mouse.click(box["x"] + frac * box["width"], box["y"] + box["height"] / 2)

            grip = slider("Grip strength (N)")
            _wait(lambda: lab.state()["grasp"]["released"], timeout=30.0)
            click_at(grip, 0.15)  # grip change: about 3 N
            _wait(lambda: lab.grip()["custom"])
            spec = {i["name"]: i for i in lab.controller()["spec"]}
            kd_before = lab.params()["kd_ns_per_m"]
            # A gain change from the keyboard on the slider's thumb: a mouse click at a
            # measured point missed when the panel's layout moved under it (CI, a loaded machine).
            kd_title = re.escape(spec["kd_ns_per_m"]["title"])
            kd_label = page.locator("label").filter(has_text=re.compile(f"^{kd_title}"))
            thumb = page.locator(f'[id="{kd_label.get_attribute("for")}"] [role=slider]')
            thumb.scroll_into_view_if_needed()
            thumb.focus()
            for _ in range(20):
                thumb.press("ArrowRight")
            _wait(lambda: lab.params()["kd_ns_per_m"] > kd_before)
            page.get_by_role("button", name="Trigger push", exact=True).click()  # a push
            _wait(lambda: len(lab.perturbations()) == 1)
            page.wait_for_timeout(800)
            law = page.locator("label").filter(has_text=re.compile(r"^Law$"))
            page.locator(f'[id="{law.get_attribute("for")}"]').click()  # a law switch
            page.get_by_role("option", name="hierarchical", exact=True).click()
            _wait(lambda: lab.controller()["name"] == "hierarchical")
            page.wait_for_timeout(500)
            lab.set_run(paused=True)
            live = lab.telemetry(every=1, max_rows=120_000).rows
            session = Session.from_dict(lab.session())
            page.close()
    finally:
        stop_server(s)
    kinds = [c.kind for _, c in session.commands]
    for k in ("set_grip", "set_params", "perturb", "set_controller"):
        assert k in kinds, kinds
    result = replay(session)
    assert result.errors == []
    assert result.lab.controller_name == "hierarchical"
    # The ring holds this episode's last minute: the replay's rows from its first time on.
    t = result.rows[:, 0]
    first = int(np.flatnonzero(t == live[0, 0])[0])
    assert len(live) > 10_000
    assert np.array_equal(result.rows[first : first + len(live)], live)


def _pick(page: object, label_text: str, option: str) -> None:
    """Choose an option of a viser dropdown found by its label."""
    label = page.locator("label", has_text=label_text)  # type: ignore[attr-defined]
    page.locator(f'[id="{label.get_attribute("for")}"]').click()  # type: ignore[attr-defined]
    page.get_by_role("option", name=option, exact=True).click()  # type: ignore[attr-defined]


@pytest.mark.slow
@pytest.mark.usefixtures("lab")  # the shared server back at its defaults first
def test_references_menu_and_a_learning_run_from_the_dashboard(
    server: Served, browser: Browser
) -> None:
    with server.client() as api:
        page = browser.new_page(viewport={"width": 1600, "height": 1000})
        page.goto(server.viser_url)
        folder = page.get_by_text("References and learning (seed 000)")
        folder.wait_for(timeout=60_000)
        folder.click()  # the folder starts closed
        page.locator("label", has_text="References").wait_for(timeout=15_000)

        # A Table 5 preset picked in the menu drives the live hand.
        _pick(page, "References", "cpg cup-tri")
        _wait(lambda: api.get("/api/references").json()["label"] == "cpg cup-tri")
        assert api.get("/api/references").json()["source"] == "cpg"

        # One learning period started by the button: its job runs off the engine thread, the
        # progress bar fills, the status names it, and its cost shows in the Learning tab.
        periods = page.locator("label", has_text="M (periods)")
        page.locator(f'[id="{periods.get_attribute("for")}"] [role=slider]').press("Home")
        # The server is shared by this file's tests: the new job is the one after those
        # already listed, whatever ran before.
        known = {j["id"] for j in api.get("/api/learning").json()}
        page.get_by_role("button", name="Learn the CPG for this scene").click()
        _wait(lambda: {j["id"] for j in api.get("/api/learning").json()} - known)
        job = next(j for j in api.get("/api/learning").json() if j["id"] not in known)
        assert (job["spec"]["object"], job["spec"]["periods"]) == ("cup", 1)
        _wait(lambda: api.get(f"/api/learning/{job['id']}").json()["status"] == "done", 120.0)
        done = api.get(f"/api/learning/{job['id']}").json()
        page.get_by_text(f"job {job['id']}").first.wait_for(timeout=15_000)
        page.get_by_text("done, 1/1 periods").wait_for(timeout=15_000)
        bar = page.locator("[role=progressbar]").first
        _wait(lambda: float(bar.get_attribute("aria-valuenow") or 0) == 100.0)
        page.get_by_role("tab", name="Learning").click()
        chart = page.locator(".uplot", has_text="Learning: mean cost per period")
        chart.wait_for(timeout=15_000)
        assert chart.bounding_box()["width"] >= 400  # type: ignore[index]

        # The finished job is in the menu, and picking it puts its mean on the hand.
        _pick(page, "References", f"learned: job {job['id']} (cup tri)")
        _wait(lambda: api.get("/api/references").json()["label"] == f"cpg job {job['id']}")
        assert set(done["params"]) == {"f_hz", "phi12", "phi13", "phi14", "phi15"} | {
            f"{p}{i}" for p in "rc" for i in range(1, 6)
        }
        _pick(page, "References", "planner")
        _wait(lambda: api.get("/api/references").json()["source"] == "planner")
        page.close()


@pytest.mark.slow
@pytest.mark.usefixtures("lab")  # the shared server back at its defaults first
def test_the_header_lists_experiments_with_progress_and_their_reports(
    server: Served, browser: Browser
) -> None:
    from tests.test_experiments import SMALL

    with server.client() as api:
        # The server is shared with other files' tests: this experiment has a name of its
        # own, and the one the Run button starts is the one after those already listed.
        spec = {**SMALL, "name": "dashboard-small", "seeds": 1}
        job = api.post("/api/experiments", json={"spec": spec}).json()
        page = browser.new_page(viewport={"width": 1600, "height": 1000})
        page.goto(server.url + "/")
        page.locator("#experiment-count").click()  # the drop-down in the header
        row = page.locator("#experiments tr", has_text="dashboard-small: none")
        row.wait_for(timeout=30_000)
        bar = row.locator("progress")
        assert bar.get_attribute("max") == "2"
        link = row.get_by_role("link", name="report")
        link.wait_for(timeout=300_000)  # shown once the experiment is done
        assert bar.get_attribute("value") == "2"
        with page.context.expect_page() as opened:
            link.click()
        report = opened.value
        report.wait_for_load_state()
        assert report.locator("h1").inner_text() == "dashboard-small"
        assert report.locator("svg").count() == 2
        report.close()

        # The Run button starts the experiment picked in the menu; cancelled here at once.
        page.locator("#experiment-name").select_option("seed000-table6")
        known = {e["id"] for e in api.get("/api/experiments").json()}
        page.get_by_role("button", name="Run").click()
        _wait(lambda: {e["id"] for e in api.get("/api/experiments").json()} - known)
        started = next(e for e in api.get("/api/experiments").json() if e["id"] not in known)
        assert started["name"] == "seed000-table6" and started["id"] > job["id"]
        api.delete(f"/api/experiments/{started['id']}").raise_for_status()
        _wait(
            lambda: api.get(f"/api/experiments/{started['id']}").json()["status"] == "cancelled",
            120.0,
        )
        page.close()


def _assert_drawn(shot: Path) -> None:
    """The screenshot shows a drawn scene, not a blank or single-colour page: the 3D view's
    left half (the hand, the object, the floor grid) holds many colours."""
    from PIL import Image

    with Image.open(shot) as im:
        w, h = im.size
        view = im.convert("RGB").crop((0, 0, w // 2, h))
        colours = view.getcolors(maxcolors=1 << 20) or []
    assert len(colours) > 200, f"the 3D view shows {len(colours)} colours"
