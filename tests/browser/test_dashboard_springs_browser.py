"""The rubber-spring designer starts from the scenario's springs, in Debian's chromium: the count and
block length that reproduce k2x (POST /api/springs with match_k2x_N_per_m), the k2y mismatch stated,
both kept in the view and its share link."""

from __future__ import annotations

import pytest

from tests.browser.test_dashboard_browser import RENDER_TIMEOUT_MS, Page, api
from tests.browser.test_dashboard_checks_browser import open_tab

sync_api = pytest.importorskip("playwright.sync_api")

pytestmark = pytest.mark.browser


def test_the_designer_starts_from_the_scenarios_springs_and_a_link_keeps_them(browser, live_server):
    params = api(live_server, "/api/solve", {})["params"]
    want = api(live_server, "/api/springs", {"match_k2x_N_per_m": params["k2x_N_per_m"]})
    assert want["count"] == 12 and want["a_mm"] == 246.0
    pg = Page(browser, live_server)
    try:
        open_tab(pg, "springs")
        pg.page.wait_for_function("() => window.flipflow.S.springs && window.flipflow.S.springs.body.count > 1"
                                  " && document.getElementById('springs-preview').dataset.margin !== undefined",
                                  timeout=RENDER_TIMEOUT_MS)
        assert pg.page.input_value("#sp-count") == "12" and pg.page.input_value("#sp-a") == "246"
        text = pg.page.inner_text("#springs-preview")
        assert "Started from the scenario: 12 springs of 246 × 80 × 40 mm reproduce its k₂x" in text
        assert pg.page.get_attribute("#springs-preview", "data-mismatch") == "k2y_N_per_m"  # k2x matched, k2y stated
        assert "k₂y" in text and "−91 %" in text.replace("-", "−")
        assert abs(want["k2x_N_per_m"] / params["k2x_N_per_m"] - 1) < 1e-3
        pg.page.wait_for_function("() => location.hash.includes('v.springs.count=12') && location.hash.includes('v.springs.a_mm=246')")
        link = pg.page.evaluate("() => location.hash")
        # Apply (k2y ticked, the calibrated value replaced after the question): the preview follows
        pg.page.check("#sp-pick-k2y")
        pg.page.once("dialog", lambda d: d.accept())
        pg.page.click("#springs-apply")
        pg.page.wait_for_function("() => document.getElementById('springs-preview').dataset.mismatch === ''"
                                  " && document.getElementById('springs-preview').dataset.margin !== undefined",
                                  timeout=RENDER_TIMEOUT_MS)
        assert "Within ±20 % of the scenario's k₂x and k₂y" in pg.page.inner_text("#springs-preview")
        assert pg.params()[1]["k2y_N_per_m"] == want["k2y_N_per_m"]
        assert pg.errors == []
    finally:
        pg.close()
    # a link with the user's springs keeps them (no matching over them)
    again = Page(browser, live_server, "/" + link.replace("v.springs.count=12", "v.springs.count=8"))
    try:
        open_tab(again, "springs")
        again.page.wait_for_function("() => window.flipflow.S.springs && window.flipflow.S.springs.body.count === 8",
                                     timeout=RENDER_TIMEOUT_MS)
        assert again.page.input_value("#sp-count") == "8" and again.page.input_value("#sp-a") == "246"
        assert again.errors == []
    finally:
        again.close()
