"""A gain on a log scale set from the dashboard in a real browser (Playwright, Debian's
Chromium): the value typed in its number field reaches the engine exactly."""

from __future__ import annotations

import re

import pytest
from playwright.sync_api import Browser

from grasplab.controllers.presets import PRESETS
from tests.conftest import Served
from tests.test_dashboard import ARTIFACTS, _wait, browser  # noqa: F401 (the fixture)


@pytest.mark.slow
@pytest.mark.usefixtures("lab")  # the shared server back at its defaults first
def test_seed000_k_fi_typed_in_its_number_field_reaches_the_engine_exactly(
    server: Served,
    browser: Browser,  # noqa: F811
) -> None:
    with server.client() as api:
        spec = {i["name"]: i for i in api.get("/api/controller").json()["spec"]}
        page = browser.new_page(viewport={"width": 1600, "height": 1000})
        page.goto(server.viser_url)

        def field(name: str) -> object:
            title = re.escape(spec[name]["title"])
            label = page.locator("label").filter(has_text=re.compile(f"^{title}$"))
            label.wait_for(timeout=60_000)
            return page.locator(f'[id="{label.get_attribute("for")}"]')

        def typed(name: str, text: str) -> None:
            field(name).fill(text)  # type: ignore[attr-defined]
            _wait(lambda: api.get("/api/controller/params").json()[name] == float(text))

        # Seed 000's k_fi = 1,000 x 1e-8 m/N: 1e-5 lay between the old linear slider's steps
        # (2e-4); then the seed000 preset's value (per second), and seed 001's identified k_fp.
        typed("kfi_m_per_ns", "0.00001")
        assert api.get("/api/controller/params").json()["kfi_m_per_ns"] == 1e-5
        log_slider = page.locator("label", has_text="force integral gain k_fi, log scale")
        thumb = page.locator(f'[id="{log_slider.get_attribute("for")}"] [role=slider]')
        _wait(lambda: thumb.get_attribute("aria-valuenow") == "-5")  # the slider follows
        seed000 = PRESETS["seed000"].params["kfi_m_per_ns"]
        typed("kfi_m_per_ns", repr(seed000))
        assert api.get("/api/controller/params").json()["kfi_m_per_ns"] == seed000
        kfp = PRESETS["seed001-identified"].params["kfp_m_per_n"]  # off the old slider's grid
        typed("kfp_m_per_n", repr(kfp))
        assert api.get("/api/controller/params").json()["kfp_m_per_n"] == kfp
        typed("kfi_m_per_ns", "0.00001")
        ARTIFACTS.mkdir(exist_ok=True)
        page.screenshot(path=str(ARTIFACTS / "gains-log.png"))
        page.close()
        api.put("/api/controller/params", json={}).raise_for_status()
