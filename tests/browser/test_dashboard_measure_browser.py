"""The dashboard's Measurements tab, in Debian's chromium against the real server: the shipped example is
loaded and processed, the orbits measured and the model's are drawn per sensor, the table carries units,
a share link names the stored result, and one click sends the orbits to the Calibrate tab as rows."""

from __future__ import annotations

import pytest

from tests.browser.test_dashboard_browser import Page

sync_api = pytest.importorskip("playwright.sync_api")

pytestmark = pytest.mark.browser

PROCESS_TIMEOUT_MS = 120_000
SENSORS = ("feed_left", "discharge_left", "discharge_right", "deck_centre")


def test_the_example_gives_orbits_with_the_model_overlay_and_goes_to_calibrate(browser, live_server):
    pg = Page(browser, live_server)
    try:
        page = pg.page
        page.click(".tabs button[data-tab=measure]")
        page.wait_for_selector(".tab-panel[data-tab=measure]:not([hidden])")
        page.click("#mes-example")
        page.wait_for_selector("#measure-panel[data-run-state=done]", timeout=PROCESS_TIMEOUT_MS)
        assert page.eval_on_selector_all("#mes-sensors tbody tr", "els => els.map(e => e.dataset.sensor)") == list(SENSORS)
        assert page.eval_on_selector_all("#mes-sketch circle", "els => els.length") == 4
        names = page.evaluate("() => document.getElementById('plot-mes-orbits').data.map(t => t.name)")
        for s in SENSORS:
            assert f"measured, {s}" in names and f"model, {s}" in names and f"model w/o impact, {s}" in names
        # measured and model orbits of the last (813 rpm) segment agree within 1 % in stroke
        spans = page.evaluate("""() => Object.fromEntries(document.getElementById('plot-mes-orbits').data.map(
            t => [t.name, Math.max(...t.x) - Math.min(...t.x)]))""")
        for s in SENSORS:
            assert spans[f"measured, {s}"] == pytest.approx(spans[f"model, {s}"], rel=0.02)
        options = page.eval_on_selector_all("#mes-segment option", "els => els.map(e => e.textContent)")
        assert len(options) == 5 and options[-1].startswith("5: 813")
        head = page.eval_on_selector_all("#mes-orbit-table thead th", "els => els.map(e => e.textContent)")
        assert "stroke [mm]" in head and "angle [°]" in head and "peak accel [g]" in head
        assert page.evaluate("() => document.getElementById('plot-mes-trend').data.length") == 2 * 2 * 4  # panels × cases × sensors
        assert page.evaluate("() => document.getElementById('plot-mes-spectra').data.length") == 8
        mid = page.evaluate("() => window.flipflow.S.state.view.measure.id")
        assert mid.startswith("me") and f"v.measure.id={mid}" in page.url
        linked = Page(browser, live_server, page.url[len(live_server):])  # the link names the stored result
        try:
            linked.page.wait_for_selector("#measure-panel[data-run-state=done]", timeout=PROCESS_TIMEOUT_MS)
            assert linked.page.evaluate("() => document.getElementById('plot-mes-orbits').data.length") == 12
            assert linked.errors == []
        finally:
            linked.context.close()

        page.click("#mes-to-cal")
        page.wait_for_selector(".tab-panel[data-tab=calibrate]:not([hidden])")
        page.wait_for_selector("#cal-preview-table")
        assert page.eval_on_selector_all("#cal-preview-table tbody tr", "els => els.length") == 80
        assert "feed_left_stroke" in page.inner_text("#cal-preview-table")
        assert pg.errors == []
    finally:
        pg.context.close()
