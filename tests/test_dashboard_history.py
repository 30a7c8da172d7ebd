"""Scrub and fork in the dashboard, in a real browser (Playwright driving Debian's Chromium):
paused, the History slider shows an earlier moment (the panel says which), and "Continue from
here" forks the run from it (a logged engine command, a new episode)."""

from __future__ import annotations

import re

import pytest
from playwright.sync_api import Browser

from tests.conftest import Served
from tests.test_dashboard import ARTIFACTS, _wait, browser  # noqa: F401  (the fixture)


@pytest.mark.slow
@pytest.mark.usefixtures("lab")  # the shared server back at its defaults first
def test_the_history_slider_scrubs_back_and_the_run_continues_from_there(
    server: Served,
    browser: Browser,  # noqa: F811
) -> None:
    with server.client() as api:
        _wait(lambda: api.get("/api/run/history").json()["frames"] > 150)  # 3 s kept
        api.patch("/api/run", json={"paused": True}).raise_for_status()
        now = api.get("/api/run").json()
        page = browser.new_page(viewport={"width": 1600, "height": 1000})
        try:
            page.goto(server.viser_url)
            label = page.locator("label", has_text="History (s back)")
            label.wait_for(timeout=60_000)
            track = page.locator(f'[id="{label.get_attribute("for")}"] [role=slider]')
            _wait(lambda: track.get_attribute("aria-disabled") != "true")
            number = page.locator(f'[id="{label.get_attribute("for")}"]').locator("xpath=..")
            number.locator("input.mantine-NumberInput-input").fill("1.5")  # 1.5 s back
            number.locator("input.mantine-NumberInput-input").press("Enter")
            shown = page.get_by_text(re.compile(r"[0-9] s back\)"))
            shown.wait_for(timeout=30_000)
            back = float(re.findall(r"\(([0-9.]+) s back\)", shown.inner_text())[0])
            assert back == pytest.approx(1.5, abs=0.03)  # the newest frame 1.5 s back
            ARTIFACTS.mkdir(exist_ok=True)
            page.screenshot(path=str(ARTIFACTS / "dashboard-history.png"))
            page.get_by_role("button", name="Continue from here").click()
            _wait(lambda: api.get("/api/run").json()["episode"] == now["episode"] + 1)
            forks = [c for c in api.get("/api/session").json()["commands"] if c["kind"] == "fork"]
            assert forks and forks[-1]["frame_tick"] is not None
            after = api.get("/api/run").json()
            assert after["time_s"] == pytest.approx(now["time_s"] - back, abs=0.03)
        finally:
            page.close()
            api.patch("/api/run", json={"paused": False}).raise_for_status()
