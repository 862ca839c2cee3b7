"""One speed, design ranges and plausibility in the dashboard, through Debian's chromium against the real server.

A speed change moves the same machine (T·(n/n0)², t1·n0/n) while the slider is dragged and on its
release alike, is solved once whichever tab is shown, and is refused before it is sent where the
machine cannot run (T > 100 g); sliders span the preset's design range of GET /api/schema; inputs and
key figures outside their plausible range are marked on the field and under the verdicts.
"""

from __future__ import annotations

import math

import pytest

from tests.browser.test_dashboard_browser import (RENDER_TIMEOUT_MS, Page, api, operating_point_solves,
                                                  settled_speed_change)
from tests.browser.test_dashboard_viewer_browser import VIEWER_ENV, VIEWER_TIMEOUT_MS

pytestmark = pytest.mark.browser

PRESET = "paper-calibrated"


def show_tab(pg: Page, tab: str) -> None:
    pg.page.click(f".tabs button[data-tab={tab}]")
    pg.page.wait_for_selector(f".tab-panel[data-tab={tab}]:not([hidden])")


def state(pg: Page) -> dict:
    """the page's inputs and the params of the solve on screen"""
    return pg.page.evaluate("() => { const S = window.flipflow.S; return {params: {...S.state.params}, solved: {...S.res.params}}; }")


def drag(pg: Page, name: str, positions: list[int], release: bool) -> None:
    """input events at each slider position (a drag), then its change event when released"""
    pg.page.evaluate(
        "([name, positions, release]) => { const s = document.querySelector(`.field[data-field='${name}'] input[type=range]`);"
        " for (const p of positions) { s.value = String(p); s.dispatchEvent(new Event('input', {bubbles: true})); }"
        " if (release) s.dispatchEvent(new Event('change', {bubbles: true})); }", [name, positions, release])


def wait_speed(pg: Page, rpm: float) -> None:
    """until the inputs are at `rpm` and their solve is on screen"""
    pg.page.wait_for_function(
        "(rpm) => { const S = window.flipflow.S; return Math.abs(S.state.params.speed_rpm - rpm) < 1e-9 && S.res"
        " && S.res.params.speed_rpm === S.state.params.speed_rpm && window.__lastRender.seq === S.inputSeq; }",
        arg=rpm, timeout=RENDER_TIMEOUT_MS)


def slider_value(pg: Page, name: str, pos: int) -> float:
    """the value a slider position stands for (the page's own scale)"""
    drag(pg, name, [pos], release=True)
    pg.wait_current()
    return pg.params()[1][name]


def assert_same_machine(params: dict, base: dict) -> None:
    r = params["speed_rpm"] / base["speed_rpm"]
    assert math.isclose(params["panel_accel_g"], base["panel_accel_g"] * r * r, rel_tol=1e-12)
    assert math.isclose(params["panel_work_time_s"], base["panel_work_time_s"] / r, rel_tol=1e-12)


# a tab of each group, and a speed no other test solves (the server's cache would answer it)
@pytest.mark.parametrize("tab, rpm", [("steady", 771), ("checks", 772), ("springs", 773), ("calibrate", 774)])
def test_a_typed_speed_change_is_solved_once_whichever_tab_is_shown(browser, live_server, tab, rpm):
    pg = Page(browser, live_server)
    try:
        show_tab(pg, tab)
        assert settled_speed_change(pg, live_server, rpm) == 1
        st = state(pg)
        assert st["params"] == st["solved"]
        assert_same_machine(st["params"], api(live_server, "/api/schema")["presets"][PRESET]["values"])
        assert pg.errors == []
    finally:
        pg.close()


def test_a_typed_speed_change_is_solved_once_with_the_3d_tab_open(browser, live_server_factory):
    base = live_server_factory(VIEWER_ENV)
    pg = Page(browser, base, timeout_ms=VIEWER_TIMEOUT_MS)  # the 3D page shares the dashboard's thread
    try:
        show_tab(pg, "viewer")
        revision = "() => Number(document.getElementById('viewer-panel').dataset.revision)"
        pg.page.wait_for_function(f"() => ({revision})() >= 1", timeout=pg.timeout_ms)
        first = pg.page.evaluate(revision)
        assert settled_speed_change(pg, base, 776) == 1
        pg.page.wait_for_function(f"() => ({revision})() > {first}", timeout=pg.timeout_ms)  # the new speed's scene
        st = state(pg)
        assert st["params"] == st["solved"] and st["params"]["speed_rpm"] == 776
    finally:
        pg.close()


def test_a_speed_drag_moves_the_same_machine_as_its_release(browser, live_server):
    pg = Page(browser, live_server)
    try:
        _, base = pg.params()
        start = pg.page.evaluate("() => Number(document.querySelector(\".field[data-field='speed_rpm'] input[type=range]\").value)")
        drag(pg, "speed_rpm", [start + 40, start + 80, start + 120], release=False)
        pg.page.wait_for_function("() => window.flipflow.S.res.params.speed_rpm !== %r && window.__lastRender.seq === window.flipflow.S.inputSeq"
                                  % base["speed_rpm"], timeout=RENDER_TIMEOUT_MS)
        wait_speed(pg, pg.params()[1]["speed_rpm"])
        dragged = state(pg)
        assert dragged["params"] == dragged["solved"]  # the page shows one state while dragging
        assert_same_machine(dragged["params"], base)
        before = operating_point_solves(live_server)
        drag(pg, "speed_rpm", [start + 120], release=True)
        pg.wait_current()
        released = state(pg)
        assert released == dragged  # the release changes nothing: the same rule
        assert operating_point_solves(live_server) == before
        assert pg.errors == []
    finally:
        pg.close()


def test_no_speed_slider_position_is_refused(browser, live_server):
    pg = Page(browser, live_server)
    try:
        schema = api(live_server, "/api/schema")
        lo, hi = schema["presets"][PRESET]["design_ranges"]["speed_rpm"]
        _, base = pg.params()
        for pos in (1000, 800, 0):
            drag(pg, "speed_rpm", [pos], release=True)
            pg.wait_current()
            st = state(pg)
            assert st["params"] == st["solved"]
            assert lo <= st["params"]["speed_rpm"] <= hi and st["params"]["panel_accel_g"] <= 100
            assert_same_machine(st["params"], base)
        assert math.isclose(slider_value(pg, "speed_rpm", 1000), hi, rel_tol=1e-6)  # T reaches 100 g there
        assert pg.page.locator(".field[data-field=speed_rpm].has-error").count() == 0
        assert pg.errors == []  # no 422 in the console
    finally:
        pg.close()


def test_a_refused_speed_marks_its_field_and_the_page_keeps_its_state(browser, live_server):
    pg = Page(browser, live_server)
    try:
        before = state(pg)
        moves: list[str] = []
        pg.page.on("request", lambda r: moves.append(r.url) if "/api/same-machine" in r.url else None)
        pg.set_number("speed_rpm", "2000")  # the panels would need 50·(2000/813)² = 303 g
        row = pg.page.locator(".field[data-field=speed_rpm]")
        row.locator(".f-err").wait_for(state="visible")
        assert "2000 rpm refused" in row.locator(".f-err").inner_text() and "T ≤ 100 g" in row.locator(".f-err").inner_text()
        assert row.locator("input.num").input_value() == "813"
        assert state(pg) == before and moves == []
        pg.set_number("speed_rpm", "900")  # a speed it can run at clears the mark
        wait_speed(pg, 900)
        assert row.locator(".f-err").is_hidden()
        assert pg.errors == []
    finally:
        pg.close()


def test_sliders_span_the_design_range_and_widen_to_the_valid_range(browser, live_server):
    pg = Page(browser, live_server)
    try:
        schema = api(live_server, "/api/schema")
        design = schema["presets"][PRESET]["design_ranges"]
        valid = {f["name"]: (f["min"], f["max"]) for f in schema["fields"]}
        assert design["material_mass_kg"] == [3000.0, 12000.0]  # ÷2 … ×2 of 6000 kg
        assert design["k1y_N_per_m"] == [8.6e5, 8.6e7]  # a decade each side of 8.6e6 N/m
        for name in ("material_mass_kg", "k1y_N_per_m"):
            assert math.isclose(slider_value(pg, name, 1000), design[name][1], rel_tol=1e-2)
            assert math.isclose(slider_value(pg, name, 0), design[name][0], rel_tol=1e-2)
        assert slider_value(pg, "material_mass_kg", 300) == pytest.approx(5700, rel=1e-2)  # 30 %: not 30 000 kg
        pg.page.click(".field[data-field=material_mass_kg] button.widen")
        assert slider_value(pg, "material_mass_kg", 1000) == valid["material_mass_kg"][1]
        pg.page.click(".field[data-field=k1y_N_per_m] button.reset")
        pg.set_number("k1y_N_per_m", "2e9")  # typed: anywhere valid; its slider widens to show it
        pg.wait_current()
        assert pg.params()[1]["k1y_N_per_m"] == 2e9
        assert "on" in pg.page.get_attribute(".field[data-field=k1y_N_per_m] button.widen", "class")
        assert pg.errors == []
    finally:
        pg.close()


def test_implausible_inputs_and_key_figures_are_marked(browser, live_server):
    pg = Page(browser, live_server)
    try:
        assert pg.page.locator("#plausibility").is_hidden()
        pg.set_number("m1_kg", "1")
        pg.wait_current()
        row = pg.page.locator(".field[data-field=m1_kg]")
        row.locator(".f-warn").wait_for(state="visible")
        assert "implausible" in row.locator(".f-warn").inner_text() and "1 … 100 t" not in row.locator(".f-warn").inner_text()
        line = pg.page.locator("#plausibility")
        assert line.is_visible() and "m1 (main frame mass) = 1 kg" in line.inner_text()
        want = api(live_server, "/api/solve", {"params": {"m1_kg": 1}})["plausibility"]
        assert {x["name"] for x in want} >= {"m1_kg"}
        for x in want:
            if x["kind"] == "key_figure":
                assert "implausible" in pg.page.get_attribute(f".kpi[data-kpi={x['name']}]", "class")
        pg.page.click(".field[data-field=m1_kg] button.reset")
        pg.wait_current()
        line.wait_for(state="hidden")
        assert row.locator(".f-warn").is_hidden()
        assert pg.errors == []
    finally:
        pg.close()
