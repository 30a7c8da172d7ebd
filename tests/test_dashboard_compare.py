"""An A/B comparison started from the dashboard's header, in a real browser (Playwright
driving Debian's Chromium): A is the lab's configuration, B a preset; its row shows both
runs' slip figures and links the report, which shows both."""

from __future__ import annotations

import pytest
from playwright.sync_api import Browser

from tests.conftest import Served
from tests.test_dashboard import ARTIFACTS, _wait, browser  # noqa: F401  (the fixture)


@pytest.mark.slow
@pytest.mark.usefixtures("lab")  # the shared server back at its defaults first
def test_an_ab_comparison_runs_from_the_dashboard_and_its_report_shows_both(
    server: Served,
    browser: Browser,  # noqa: F811
) -> None:
    with server.client() as api:
        api.put("/api/controller/preset", json={"name": "seed000"}).raise_for_status()
        page = browser.new_page(viewport={"width": 1600, "height": 1000})
        page.goto(server.url + "/")
        page.locator("#comparison-count").click()  # the drop-down in the header
        page.locator("#comparison-preset").select_option("lab-parallel")
        known = {c["id"] for c in api.get("/api/comparisons").json()}
        page.get_by_role("button", name="Compare").click()
        _wait(lambda: {c["id"] for c in api.get("/api/comparisons").json()} - known)
        job = next(c for c in api.get("/api/comparisons").json() if c["id"] not in known)
        assert job["labels"] == ["seed000, slip on", "lab-parallel, slip on"]
        # The server is shared: other comparisons of the same configurations may be listed;
        # this one's row is the one whose first cell is its id.
        row = page.locator(f"#comparisons tr:has(td:text-is('{job['id']}'))")
        link = row.get_by_role("link", name="report")
        link.wait_for(timeout=300_000)  # shown once both trials are done
        done = api.get(f"/api/comparisons/{job['id']}").json()
        assert done["status"] == "done", done.get("error")
        a, b = (done["result"][side]["metrics"] for side in ("a", "b"))
        shown = f"{a['slip_distance_m'] * 1000:.1f} / {b['slip_distance_m'] * 1000:.1f}"
        assert shown in row.inner_text()  # the row shows both runs' slip
        spec = done["result"]["spec"]
        assert (spec["a"]["object"], spec["a"]["pushes"], spec["b"]["preset"]) == (
            "cup",
            1,
            "lab-parallel",
        )
        ARTIFACTS.mkdir(exist_ok=True)
        page.screenshot(path=str(ARTIFACTS / "dashboard-ab.png"))
        with page.context.expect_page() as opened:
            link.click()
        report = opened.value
        report.wait_for_load_state()
        text = report.locator("body").inner_text()
        assert "seed000, slip on" in text and "lab-parallel, slip on" in text
        assert report.locator("svg").count() == 1
        report.close()
        page.close()
