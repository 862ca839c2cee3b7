"""The dashboard's Targets panel and 'Meet the targets', in Debian's chromium against the real server.

One band changed in the panel re-judges the verdict row and the design-checks table (the server's
statuses for the targets sent), lives in the share link, and an old link's kpi_bands still load; the
assistant's 'Meet the targets' adds every target's pass band to the constraints and plots its history.
"""

from __future__ import annotations

import json
import urllib.request

import pytest

from tests.browser.test_dashboard_assistant_browser import STUDY_TIMEOUT_MS, open_assistant
from tests.browser.test_dashboard_browser import Page
from tests.browser.test_dashboard_studies_browser import set_input

sync_api = pytest.importorskip("playwright.sync_api")

pytestmark = pytest.mark.browser


def post(base: str, path: str, body: dict) -> dict:
    req = urllib.request.Request(base + path, data=json.dumps(body).encode(), headers={"Content-Type": "application/json"})
    with urllib.request.urlopen(req, timeout=60) as r:
        return json.loads(r.read())


def status_of(pg: Page, kpi: str) -> str:
    return pg.page.get_attribute(f"#kpi-row .kpi[data-kpi={kpi}]", "data-status")


def test_a_band_changed_in_the_targets_panel_rejudges_the_page_and_stays_in_the_link(browser, live_server):
    pg = Page(browser, live_server)
    try:
        page = pg.page
        names = page.eval_on_selector_all("#targets-table tbody tr", "els => els.map(e => e.dataset.target)")
        schema = json.loads(urllib.request.urlopen(live_server + "/api/schema", timeout=60).read())
        assert names == [t["name"] for t in schema["targets"]]
        assert status_of(pg, "machine_index") == "pass"
        page.click("#targets-card summary")
        seq = pg.render_seq()
        set_input(pg, "#targets-table tr[data-target=machine_index] input[data-band=pass][data-end='0']", "3.5")
        pg.wait_render(seq)
        pg.wait_current()
        assert status_of(pg, "machine_index") == "warn"  # K = 3.28 below the new pass band, inside warn
        page.click(".tabs button[data-tab=checks]")
        page.wait_for_selector("#indicators-table tr[data-key=machine_index][data-judged=warn]")
        assert page.inner_text("#indicators-table tr[data-key=machine_index] td.lim").startswith("3.5 – 5")
        targets = page.evaluate("() => window.flipflow.S.state.view.targets")
        assert targets == {"machine_index": {"pass": [3.5, 5], "warn": [2.7, 5.5]}}
        want = post(live_server, "/api/solve", {"targets": targets})["design_checks"]["kpis"]["machine_index"]
        assert want["status"] == "warn"
        # the page's link carries the targets: a new page opened from it judges the same way
        page.wait_for_function("() => location.hash.includes('targets')")
        again = Page(browser, live_server, path="/" + page.url.split("/", 3)[3])
        try:
            assert again.page.evaluate("() => window.flipflow.S.state.view.targets") == targets
            assert status_of(again, "machine_index") == "warn"
        finally:
            again.close()
        # an old stored link with kpi_bands (API units) still loads and is judged by them
        saved = post(live_server, "/api/scenarios", {"params": {}, "view": {"kpi_bands": {
            "machine_index": {"pass": [3.5, 5], "warn": [3.4, 5.5]}}}})
        old = Page(browser, live_server, path=saved["url"])
        try:
            assert status_of(old, "machine_index") == "fail"
        finally:
            old.close()
        assert not pg.errors, pg.errors
    finally:
        pg.close()


def test_meet_the_targets_adds_every_target_and_plots_its_history(browser, live_server):
    pg = Page(browser, live_server)
    try:
        open_assistant(pg)
        page = pg.page
        set_input(pg, "#opt-pop", "3")
        set_input(pg, "#opt-iter", "2")
        page.click("#opt-meet")
        page.wait_for_selector("#assistant-panel[data-opt-status=done]", timeout=STUDY_TIMEOUT_MS)
        rows = page.eval_on_selector_all("#opt-cons-table tbody tr", "els => els.map(e => e.textContent)")
        assert len(rows) == 1 + 12  # the tab's margin constraint and every target's pass band (two ends where closed)
        for name in ("machine_index", "main_stroke_m", "floating_accel_m_s2", "foundation_force_ratio", "rubber_shear_strain"):
            assert any(r.startswith(name) for r in rows), (name, rows)
        message = page.inner_text("#opt-message")
        assert message.startswith("Not feasible") and "misses" in message and "(value" in message  # the target and by how much
        page.wait_for_function("() => { const d = document.getElementById('plot-opt-history').data; return d && d.length === 2 && d[0].x.length > 1; }")
        assert not pg.errors, pg.errors
    finally:
        pg.close()
