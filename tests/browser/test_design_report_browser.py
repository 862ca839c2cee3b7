"""The dashboard's "Design report" button, in Debian's chromium against the real server: it saves a share
link of the page and opens that link's report in the units the page shows, with the page's numbers."""

from __future__ import annotations

import re

import pytest

from tests.browser.test_dashboard_browser import Page
from tests.app.report.test_design_report import Cells

pytest.importorskip("playwright.sync_api")
pytestmark = pytest.mark.browser
REPORT_TIMEOUT_MS = 240_000


def test_the_design_report_button_opens_the_shared_designs_report_in_the_units_shown(browser, live_server):
    pg = Page(browser, live_server)
    try:
        pg.set_number("material_mass_kg", "6500")
        pg.wait_current()
        for unit in ("#unit-len button[data-v=um]", "#unit-freq button[data-v=rpm]"):
            pg.page.click(unit)
        pg.page.wait_for_function("() => document.querySelector('.kpi[data-kpi=\"main_stroke\"] .k-unit').textContent === 'µm'")
        shown = pg.page.inner_text('.kpi[data-kpi="main_stroke"] .k-value')
        with pg.context.expect_page(timeout=REPORT_TIMEOUT_MS) as popup:
            pg.page.click("#design-report")
        report = popup.value
        report.wait_for_load_state("load", timeout=REPORT_TIMEOUT_MS)
        report.wait_for_selector('section[data-section="assumptions"]', state="attached", timeout=REPORT_TIMEOUT_MS)
        url = report.url
        assert re.search(r"/api/scenarios/[0-9a-f]{20}/report\?format=html&units=um&freq=rpm&amplitude=0-pk$", url), url
        page = Cells(report.content())
        assert page.where(kpi="main_stroke") == [shown]  # the verdict row's text, in µm
        assert "speed n [rpm]" in report.content()
        link = pg.page.input_value("#share-link")
        assert link.split("/s/")[1] in url
        assert pg.errors == []
    finally:
        pg.close()


def test_an_optimisation_run_in_the_assistant_is_in_the_design_report(browser, live_server):
    from tests.browser.test_dashboard_studies_browser import set_input

    pg = Page(browser, live_server)
    try:
        page = pg.page
        page.click(".tabs button[data-tab=assistant]")
        page.wait_for_selector(".tab-panel[data-tab=assistant]:not([hidden])")
        set_input(pg, "#opt-pop", "3")
        set_input(pg, "#opt-iter", "2")
        page.click("#opt-run")
        page.wait_for_selector("#assistant-panel[data-opt-status=done]", timeout=REPORT_TIMEOUT_MS)
        with pg.context.expect_page(timeout=REPORT_TIMEOUT_MS) as popup:
            page.click("#design-report")
        report = popup.value
        report.wait_for_selector('section[data-section="assumptions"]', state="attached", timeout=REPORT_TIMEOUT_MS)
        sections = Cells(report.content()).attr_values("data-section")
        assert "optimize" in sections and "sobol" not in sections
        assert page.evaluate("() => window.flipflow.S.state.view.studies.optimize") in report.content()
        assert pg.errors == []
    finally:
        pg.close()
