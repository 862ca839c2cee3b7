"""The dashboard's Design assistant tab, in Debian's chromium against the real server.

A tiny Sobol study (two fields, N = 8) draws S1 and ST bars for both fields with the numbers of
GET /api/studies/{id}; a tiny optimisation (one field, population 3, 2 iterations) shows its message,
the best design as a diff, and "Apply" puts the best value of the field into the scenario.
"""

from __future__ import annotations

import pytest

from tests.browser.test_dashboard_browser import Page
from tests.browser.test_dashboard_studies_browser import get, set_input

sync_api = pytest.importorskip("playwright.sync_api")

pytestmark = pytest.mark.browser

STUDY_TIMEOUT_MS = 120_000


def open_assistant(pg: Page) -> None:
    pg.page.click(".tabs button[data-tab=assistant]")
    pg.page.wait_for_selector(".tab-panel[data-tab=assistant]:not([hidden])")


def test_a_tiny_sobol_study_shows_bars_for_both_fields(browser, live_server):
    pg = Page(browser, live_server)
    try:
        open_assistant(pg)
        page = pg.page
        fields = page.eval_on_selector_all("#sob-fields tbody .fld", "els => els.map(e => e.value)")
        assert len(fields) == 2
        set_input(pg, "#sob-n", "6")
        assert page.is_disabled("#sob-run") and "power of 2" in page.inner_text("#sob-fields ~ .controls")
        set_input(pg, "#sob-n", "8")
        assert page.is_enabled("#sob-run")
        page.click("#sob-run")
        page.wait_for_selector("#assistant-panel[data-sob-status=done]", timeout=STUDY_TIMEOUT_MS)
        page.wait_for_function("() => { const d = document.getElementById('plot-sobol').data; return d && d.length === 2; }")
        metric = page.input_value("#sob-metric")
        bars = page.evaluate("() => document.getElementById('plot-sobol').data.map(t => ({uid: t.uid, x: t.customdata, y: Array.from(t.y)}))")
        assert [b["uid"] for b in bars] == ["sobol-S1", "sobol-ST"]
        for b in bars:
            assert sorted(b["x"]) == sorted(fields)
        tornado = page.evaluate("() => document.getElementById('plot-tornado').data.map(t => t.y.length)")
        assert tornado == [2, 2]
        posted = pg.page.evaluate("() => performance.getEntriesByType('resource').map(e => e.name).filter(n => /\\/api\\/studies\\/st[0-9a-f]+$/.test(n))")
        result = get(live_server, posted[-1].replace(live_server, ""))
        st = next(b for b in bars if b["uid"] == "sobol-ST")
        for f, y in zip(st["x"], st["y"]):
            assert y == pytest.approx(result["sobol"]["metrics"][metric]["ST"][f], rel=1e-12)
        assert not pg.errors, pg.errors
    finally:
        pg.close()


def test_a_tiny_optimisation_applies_its_best_design(browser, live_server):
    pg = Page(browser, live_server)
    try:
        open_assistant(pg)
        page = pg.page
        page.select_option("#opt-vary tbody tr .fld", "m0e_kg_m")
        row = "#opt-vary tbody tr"
        before = pg.params()[1]["m0e_kg_m"]
        set_input(pg, f"{row} .lo", str(before * 0.8))
        set_input(pg, f"{row} .hi", str(before * 1.2))
        set_input(pg, "#opt-pop", "3")
        set_input(pg, "#opt-iter", "2")
        page.click("#opt-run")
        page.wait_for_selector("#assistant-panel[data-opt-status=done]", timeout=STUDY_TIMEOUT_MS)
        assert "feasible" in page.inner_text("#opt-message").lower()
        best = float(page.get_attribute("#opt-diff-table tr[data-field=m0e_kg_m] td[data-raw]", "data-raw"))
        assert before * 0.8 <= best <= before * 1.2 and best != before
        assert page.locator("#opt-cons-table tbody tr").count() >= 1
        assert page.get_attribute("#opt-link", "href").startswith(live_server + "/s/")  # resolved against the page
        page.evaluate("() => { document.querySelector('#opt-vary tbody tr').dataset.mark = 'kept'; }")
        page.click("#opt-apply")
        page.wait_for_function("(v) => window.flipflow.S.state.params.m0e_kg_m === v", arg=best)
        pg.wait_current()
        assert float(page.input_value(".field[data-field='m0e_kg_m'] input.num")) == pytest.approx(best, rel=1e-4)
        # the nominal value next to the varied field follows, in place: a change of the scenario rebuilds no row
        assert page.get_attribute(row, "data-mark") == "kept"
        assert float(page.inner_text(f"{row} .nom")) == pytest.approx(best, rel=1e-5)
        assert not pg.errors, pg.errors
    finally:
        pg.close()
