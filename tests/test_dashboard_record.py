"""The Record folder in a real browser (Playwright driving Debian's Chromium): a recording
made from the panel downloads as CSV and as MCAP, and the MCAP file reads back with the
format's own reader."""

from __future__ import annotations

from pathlib import Path

import pytest
from mcap.reader import make_reader
from playwright.sync_api import Browser

from tests.conftest import Served
from tests.test_dashboard import _wait, browser  # noqa: F401  (the fixture)


@pytest.mark.slow
@pytest.mark.usefixtures("lab")  # the shared server back at its defaults first
def test_the_record_folder_downloads_the_recording_as_csv_and_mcap(
    server: Served,
    browser: Browser,  # noqa: F811
    tmp_path: Path,
) -> None:
    page = browser.new_page(viewport={"width": 1600, "height": 1000}, accept_downloads=True)
    try:
        page.goto(server.viser_url)
        box = page.locator("label", has_text="Recording")
        box.first.wait_for(timeout=60_000)
        page.locator(f'[id="{box.first.get_attribute("for")}"]').click()  # start
        with server.client() as api:
            _wait(lambda: api.get("/api/recording").json()["rows"] > 2000)  # a second
        page.locator(f'[id="{box.first.get_attribute("for")}"]').click()  # stop
        with server.client() as api:
            _wait(lambda: not api.get("/api/recording").json()["active"])
            rows = api.get("/api/recording").json()["rows"]
        page.get_by_role("button", name="Download CSV").click()
        with page.expect_download(timeout=60_000) as csv:  # the notification's link
            page.locator("a", has_text="grasplab-recording.csv").click(timeout=60_000)
        text = Path(csv.value.path()).read_text()
        assert text.startswith("time_s,") and len(text.splitlines()) == rows + 1
        page.get_by_role("button", name="Download MCAP (Foxglove)").click()
        with page.expect_download(timeout=120_000) as got:
            page.locator("a", has_text="grasplab-recording.mcap").click(timeout=120_000)
        out = tmp_path / got.value.suggested_filename
        got.value.save_as(out)
        with open(out, "rb") as fh:
            summary = make_reader(fh).get_summary()
        assert summary is not None and summary.statistics is not None
        counts = {
            summary.channels[c].topic: n
            for c, n in summary.statistics.channel_message_counts.items()
        }
        assert counts["/hand/fingertip_force"] == rows and counts["/tf"] > 0
        # (Re-running it to its hash: tests/test_export.py, on a fresh server's short session;
        # the shared server's is as long as the suite has run.)
    finally:
        page.close()
