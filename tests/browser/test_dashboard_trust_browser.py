"""Trust in the model, in Debian's chromium: the dashboard's first screen says how many of the paper's
figures the model reproduces (the report's own counts) and links the report's summary; the report's
citations of the model specification are links to the model page's numbered sections."""

from __future__ import annotations

import pytest

from tests.browser.test_dashboard_browser import RENDER_TIMEOUT_MS, Page, api

sync_api = pytest.importorskip("playwright.sync_api")

pytestmark = pytest.mark.browser

REPORT_TIMEOUT_MS = 300_000


def test_the_first_screen_links_the_reproduction_summary(browser, live_server):
    pg = Page(browser, live_server)
    try:
        pg.page.set_viewport_size({"width": 1280, "height": 800})
        line = pg.page.locator("#trust-line")
        line.wait_for(state="visible", timeout=REPORT_TIMEOUT_MS)
        summary = api(live_server, "/api/report/summary")
        counts = summary["counts"]
        text = line.inner_text()
        assert f"{counts['reproduced']} of the paper's {summary['figures']} figures reproduce" in text
        assert f"{counts['contradicts the model']} contradict the model" in text
        assert "9 of the paper's 71 figures reproduce, 22 contradict the model" in text
        box = line.bounding_box()
        assert box["y"] >= 0 and box["y"] + box["height"] <= 800  # on the first screen
        assert line.get_attribute("href") == "report#summary-section"
        # a field whose provenance cites the model specification links that section of the model page
        cite = pg.page.locator(".field[data-field=c1x_N_s_per_m] a.cite")
        assert "MODEL.md s.7" in pg.page.get_attribute(".field[data-field=c1x_N_s_per_m] .badge", "title")
        assert cite.is_visible() and cite.get_attribute("href") == "model#s7" and cite.inner_text() == "s.7"
        assert pg.page.locator(".field[data-field=speed_rpm] a.cite").is_hidden()  # "paper": nothing cited
        assert pg.errors == []
    finally:
        pg.close()


def test_the_reports_citations_open_the_model_pages_sections(browser, live_server):
    context = browser.new_context()
    page = context.new_page()
    try:
        page.goto(live_server + "/report")
        page.wait_for_selector("body[data-report-ready=true]", timeout=REPORT_TIMEOUT_MS)
        links = page.eval_on_selector_all("a.model-cite", "els => els.map(e => [e.textContent, e.href])")
        assert len(links) >= 5
        text = page.inner_text("main")
        sections = {href.split("#s")[1] for _, href in links if "#s" in href}
        assert sections >= {"0", "6", "7", "8", "9"}
        page.goto(live_server + "/model")
        for s in sorted(sections):
            assert page.locator(f"h2#s{s}").inner_text().startswith(f"{s}. ")
        assert "MODEL.md s." in text  # the citations keep their wording, now as links
    finally:
        context.close()
