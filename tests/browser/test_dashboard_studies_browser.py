"""The dashboard's design-space studies (/api/studies), in Debian's chromium against the real server.

A grid map and a Monte Carlo study run from the "Design space" tab; what the page shows (Plotly's .data of
the map, data-raw of the percentile table) is compared with GET /api/studies/{id}. A map cell opens its
scenario in the parameter panel (a normal solve); Cancel stops a large study; the study id in the URL
reopens the stored study without a new POST.
"""

from __future__ import annotations

import json
import urllib.request

import pytest

from tests.browser.test_dashboard_browser import (EXPORT_REL, DOFS, RENDER_TIMEOUT_MS, Page, api,
                                                  assert_table_export, close, key_of, read_tables)
from tests.support.waiting import wait_until

sync_api = pytest.importorskip("playwright.sync_api")

pytestmark = pytest.mark.browser

STUDY_TIMEOUT_MS = 60_000
PCTS = ["p1", "p5", "p50", "p95", "p99"]


class WatchedPage(Page):
    """a dashboard page that records its POSTs to /api/studies from the first request on"""

    def __init__(self, browser, base: str, path: str = "/"):
        self.posts: list[str] = []
        record = lambda r: self.posts.append(r.url) if r.method == "POST" and "/api/studies" in r.url else None  # noqa: E731
        super().__init__(browser, base, path, watch=lambda page: page.on("request", record))


def get(base: str, path: str) -> dict:
    with urllib.request.urlopen(base + path, timeout=30) as r:
        return json.loads(r.read())


def open_space(pg: Page) -> None:
    pg.page.click(".tabs button[data-tab=space]")
    pg.page.wait_for_selector(".tab-panel[data-tab=space]:not([hidden])")


def set_input(pg: Page, selector: str, value: str) -> None:
    box = pg.page.locator(selector)
    box.fill(value)
    box.dispatch_event("change")


def set_axis(pg: Page, axis: int, field: str, lo: float, hi: float, n: int) -> None:
    row = f"#space-axes tr[data-axis='{axis}']"
    if pg.page.input_value(f"{row} .ax-field") != field:
        pg.page.select_option(f"{row} .ax-field", field)
    set_input(pg, f"{row} .ax-min", str(lo))
    set_input(pg, f"{row} .ax-max", str(hi))
    set_input(pg, f"{row} .ax-n", str(n))


def run_and_wait(pg: Page) -> str:
    """click Run; the id of the study once the page shows its stored result"""
    before = pg.page.evaluate("() => window.flipflow.S.space ? window.flipflow.S.space.id + ':' + window.flipflow.S.space.final : ''")
    pg.page.click("#space-run")
    pg.page.wait_for_function(
        "(b) => { const p = document.getElementById('space-panel'); const s = window.flipflow.S.space;"
        " return s && p.dataset.final === '1' && (s.id + ':' + s.final) !== b; }", arg=before, timeout=STUDY_TIMEOUT_MS)
    return pg.page.get_attribute("#space-panel", "data-study-id")


def heatmap(pg: Page) -> dict:
    return pg.page.evaluate("""() => { const gd = document.getElementById('plot-space-map');
        const t = gd.data.find(t => t.uid === 'space-map'); const lim = gd.data.find(t => t.uid === 'space-limit');
        return {x: Array.from(t.x), y: Array.from(t.y), z: t.z.map(r => Array.from(r)),
                limit: lim ? lim.contours.start : null}; }""")


def click_cell(pg: Page, i: int, j: int) -> None:
    pg.page.locator("#plot-space-map").scroll_into_view_if_needed()
    xy = pg.page.evaluate("""([i, j]) => { const gd = document.getElementById('plot-space-map'); const fl = gd._fullLayout;
        const t = gd.data.find(t => t.uid === 'space-map'); const r = gd.getBoundingClientRect();
        return {x: r.left + fl.xaxis._offset + fl.xaxis.l2p(t.x[i]), y: r.top + fl.yaxis._offset + fl.yaxis.l2p(t.y[j])}; }""", [i, j])
    pg.page.mouse.move(xy["x"], xy["y"])
    pg.page.mouse.click(xy["x"], xy["y"])


def assert_map_equals(hm: dict, study: dict, fx: str, fy: str, nx: int, ny: int, metric: str = "amplitude_with_y2_m",
                      factor: float = 1000.0) -> None:
    """the heatmap's z[j][i] (display units) is the API's metric of sample i·ny + j"""
    col = study["metrics"][metric]
    assert len(hm["x"]) == nx and len(hm["y"]) == ny and len(hm["z"]) == ny
    for i in range(nx):
        for j in range(ny):
            k = i * ny + j  # the first field varies slowest
            assert hm["x"][i] == study["samples"][k][fx] and hm["y"][j] == study["samples"][k][fy]
            want = col[k]
            got = hm["z"][j][i]
            assert (got is None) if want is None else close(got, want * factor, rel=1e-12), (i, j, got, want)


def test_grid_map_equals_the_api_and_a_cell_opens_its_scenario(browser, live_server):
    pg = WatchedPage(browser, live_server)
    posts = pg.posts
    try:
        open_space(pg)
        set_axis(pg, 0, "speed_rpm", 600, 1000, 5)
        set_axis(pg, 1, "binding_coefficient", 0.1, 0.4, 4)
        assert "5 × 4 = 20 samples" in pg.page.inner_text("#space-total")
        sid = run_and_wait(pg)
        assert len(posts) == 1
        study = get(live_server, f"/api/studies/{sid}")
        assert study["status"] == "done" and study["total"] == 20
        assert [a["field"] for a in study["spec"]["grid"]] == ["speed_rpm", "binding_coefficient"]
        hm = heatmap(pg)
        assert_map_equals(hm, study, "speed_rpm", "binding_coefficient", 5, 4)
        assert hm["limit"] == pytest.approx(1.0)  # y2 ≤ 1 mm, in mm
        met = sum(v is not None and v <= 1e-3 for v in study["metrics"]["amplitude_with_y2_m"])
        assert int(pg.page.get_attribute("#space-met", "data-met")) == met
        # the study id is in the URL
        pg.page.wait_for_function("(id) => location.hash.includes('v.space.id=' + id)", arg=sid)

        # the units toggle redraws the map in µm
        pg.page.click("#unit-len button[data-v=um]")
        pg.page.wait_for_function("() => document.getElementById('plot-space-map').data[0].colorbar.title.text.includes('µm')")
        assert_map_equals(heatmap(pg), study, "speed_rpm", "binding_coefficient", 5, 4, factor=1e6)
        pg.page.click("#unit-len button[data-v=mm]")
        pg.page.wait_for_function("() => document.getElementById('plot-space-map').data[0].colorbar.title.text.includes('mm')")

        # a cell opens its scenario: the fields in the parameter panel, a normal solve
        seq = pg.render_seq()
        click_cell(pg, 2, 2)
        pg.wait_render(seq)
        pg.wait_current()
        preset, params = pg.params()
        cell = study["samples"][2 * 4 + 2]
        assert params["speed_rpm"] == cell["speed_rpm"] == 800
        assert params["binding_coefficient"] == cell["binding_coefficient"] == pytest.approx(0.3)
        assert float(pg.page.input_value(".field[data-field=speed_rpm] input.num")) == 800
        assert pg.page.inner_text(".field[data-field=binding_coefficient] .badge") == "user"
        # a sample at another speed is the same machine moved there (T, t1 scaled), as the study computed it
        moved = api(live_server, "/api/same-machine", {"preset": preset, "params": {"binding_coefficient": params["binding_coefficient"]}, "speed_rpm": 800})
        assert params == moved["params"]
        changed = {k: v for k, v in params.items() if v != api(live_server, "/api/solve", {"preset": preset})["params"][k]}
        sol = api(live_server, "/api/solve", {"preset": preset, "params": changed})
        cells = pg.headline()
        for dof in DOFS:
            assert close(cells[("current", "with_impact", dof, "amplitude")][0], sol["with_impact"][dof][key_of(dof, "amplitude")])
        # ... and the study's metric of that cell is the same steady state
        assert sol["with_impact"]["y2"]["amplitude_mm"] == pytest.approx(study["metrics"]["amplitude_with_y2_m"][10] * 1000, rel=1e-4)
        assert pg.page.evaluate("() => window.flipflow.S.space.selected") == {"i": 2, "j": 2, "k": 0}
        assert "speed_rpm" in pg.page.evaluate("() => location.hash")  # the opened scenario is the page's state
        assert len(posts) == 1
        assert pg.errors == []
    finally:
        pg.close()


def test_monte_carlo_percentiles_equal_the_api(browser, live_server):
    pg = Page(browser, live_server, accept_downloads=True)
    try:
        open_space(pg)
        pg.page.click("#space-csv")  # no study yet: it says why
        assert "run a study first" in pg.page.inner_text(".card-tools:has(#space-csv) .tool-msg")
        pg.page.click("#space-kind button[data-v=monte_carlo]")
        set_input(pg, "#space-mc-n", "60")
        set_input(pg, "#space-mc-seed", "7")
        sid = run_and_wait(pg)
        study = get(live_server, f"/api/studies/{sid}")
        assert study["status"] == "done" and len(study["samples"]) == 60
        mc = study["spec"]["monte_carlo"]
        assert [f["field"] for f in mc["fields"]] == ["k2x_N_per_m", "material_mass_kg"]
        _, params = pg.params()
        k2x, mass = mc["fields"]
        assert k2x["dist"] == "normal" and close(k2x["mean"], params["k2x_N_per_m"]) and close(k2x["std"], 0.1 * params["k2x_N_per_m"])
        assert mass["dist"] == "uniform" and close(mass["low"], 0.8 * params["material_mass_kg"]) and close(mass["high"], 1.2 * params["material_mass_kg"])
        assert all(0.8 * 6000 - 1e-9 <= s["material_mass_kg"] <= 1.2 * 6000 + 1e-9 for s in study["samples"])
        table = pg.page.eval_on_selector_all(
            "#space-pct-table tbody tr", "rows => rows.map(r => [r.dataset.metric, [...r.querySelectorAll('td[data-p]')].map(td => [td.dataset.p, td.dataset.raw])])")
        assert pg.page.get_attribute("#space-pct-table", "data-provisional") == "false"
        assert [m for m, _ in table] == [m["name"] for m in api(live_server, "/api/schema")["metrics"]]
        for metric, cells in table:
            assert [p for p, _ in cells] == PCTS
            for p, raw in cells:
                want = study["percentiles"][metric][p]
                assert (raw == "") if want is None else close(float(raw), want, rel=1e-12), (metric, p, raw, want)
        # shown text: amplitudes in mm, changes in %
        y2 = pg.page.inner_text("#space-pct-table tr[data-metric=amplitude_with_y2_m] td[data-p=p50]")
        assert y2 == f"{study['percentiles']['amplitude_with_y2_m']['p50'] * 1000:.3f}"
        ch = pg.page.inner_text("#space-pct-table tr[data-metric=change_y2] td[data-p=p95]")
        assert ch == f"{study['percentiles']['change_y2']['p95'] * 100:.2f}"
        # the histograms hold every valid sample, in display units
        hist = pg.page.evaluate("() => { const t = document.getElementById('plot-space-hist').data.find(t => t.uid === 'space-hist-amplitude_with_y2_m');"
                                " return Array.from(t.x); }")
        want = [v * 1000 for v in study["metrics"]["amplitude_with_y2_m"] if v is not None]
        assert len(hist) == len(want) and all(close(a, b, rel=1e-12) for a, b in zip(hist, want))
        # the CSV: samples and metrics in the units shown (µm p-p, %), then the percentile table
        pg.page.click("#unit-len button[data-v=um]")
        pg.page.click("#unit-amp button[data-v=pp]")
        with pg.page.expect_download() as info:
            pg.page.click("#space-csv")
        notes, tables = read_tables(info.value.path())
        assert "amplitudes peak-to-peak (p-p)" in notes[3]
        (t1, (head, rows)), (t2, (phead, prows)) = tables.items()
        assert t1.startswith(f"study {sid}: Monte Carlo") and t2.startswith("percentiles")
        assert_table_export(head, rows)
        assert_table_export(phead, prows)
        assert head[:2] == ["k2x_N_per_m [N/m]", "material_mass_kg [kg]"]
        col = head.index("y₂ amplitude with impact [µm p-p]")
        for row, v in zip(rows, study["metrics"]["amplitude_with_y2_m"], strict=True):
            assert (row[col] == "") if v is None else close(float(row[col]), 2e6 * v, rel=EXPORT_REL)
        pct = {r[0]: r for r in prows}
        assert phead == ["metric", "unit", "P1", "P5", "P50", "P95", "P99"]
        assert pct["y₂ amplitude with impact"][1] == "µm p-p"
        assert close(float(pct["y₂ amplitude with impact"][4]), 2e6 * study["percentiles"]["amplitude_with_y2_m"]["p50"], rel=EXPORT_REL)
        assert close(float(pct[next(k for k in pct if k.startswith("y₂ amplitude change"))][5]), 100 * study["percentiles"]["change_y2"]["p95"], rel=EXPORT_REL)
        assert pg.errors == []
    finally:
        pg.close()


def test_cancel_stops_a_large_study(browser, live_server):
    pg = Page(browser, live_server)
    try:
        open_space(pg)
        set_axis(pg, 0, "speed_rpm", 600, 1000, 200)
        set_axis(pg, 1, "binding_coefficient", 0.1, 0.4, 100)
        assert "= 20000 samples" in pg.page.inner_text("#space-total")
        pg.page.click("#space-run")
        pg.page.wait_for_function("() => document.getElementById('space-panel').dataset.runState === 'running'", timeout=RENDER_TIMEOUT_MS)
        # partial results fill the map while the study streams
        pg.page.wait_for_function("""() => { const gd = document.getElementById('plot-space-map');
            const t = (gd.data || []).find(t => t.uid === 'space-map');
            return t && t.z.some(r => r.some(v => v !== null)); }""", timeout=STUDY_TIMEOUT_MS)
        sid = pg.page.get_attribute("#space-panel", "data-study-id")
        assert get(live_server, f"/api/studies/{sid}")["status"] == "running"
        assert pg.page.is_enabled("#space-cancel")
        pg.page.click("#space-cancel")
        pg.page.wait_for_function("() => document.getElementById('space-panel').dataset.runState === 'cancelled'", timeout=STUDY_TIMEOUT_MS)
        st = get(live_server, f"/api/studies/{sid}")
        assert st["status"] == "cancelled" and st["done"] < st["total"] == 20000
        assert "cancelled" in pg.page.inner_text("#space-progress")
        assert not pg.page.is_enabled("#space-cancel") and pg.page.is_enabled("#space-run")
        hm = heatmap(pg)
        filled = sum(v is not None for r in hm["z"] for v in r)
        assert 0 < filled < 20000
        assert pg.errors == []
    finally:
        pg.close()


def test_study_link_reopens_the_stored_study_without_recomputing(browser, live_server):
    pg = Page(browser, live_server)
    try:
        open_space(pg)
        set_axis(pg, 0, "k2x_N_per_m", 3e6, 4e6, 3)
        set_axis(pg, 1, "material_mass_kg", 5000, 7000, 4)
        pg.page.check("#space-use3")
        set_axis(pg, 2, "speed_rpm", 700, 900, 3)
        pg.page.select_option("#space-metric", "amplitude_with_x2_m")
        sid = run_and_wait(pg)
        study = get(live_server, f"/api/studies/{sid}")
        url = pg.page.evaluate("() => location.pathname + location.hash")
        assert f"v.space.id={sid}" in url
    finally:
        pg.close()

    def stored_only(path: str) -> WatchedPage:
        """a fresh page at path, showing the stored study"""
        fresh = WatchedPage(browser, live_server, path=path)
        fresh.page.wait_for_function("(id) => { const p = document.getElementById('space-panel');"
                                     " return p.dataset.final === '1' && p.dataset.studyId === id; }", arg=sid, timeout=STUDY_TIMEOUT_MS)
        return fresh

    for path in (url, f"/?study={sid}"):
        fresh = stored_only(path)
        try:
            assert "on" in fresh.page.get_attribute(".tabs button[data-tab=space]", "class")
            fresh.page.wait_for_function("() => (document.getElementById('plot-space-map').data || []).some(t => t.uid === 'space-map')")
            # the inputs are the study's, the slice slider picks the third field's value
            assert fresh.page.input_value("#space-axes tr[data-axis='0'] .ax-field") == "k2x_N_per_m"
            assert fresh.page.input_value("#space-axes tr[data-axis='2'] .ax-n") == "3"
            assert fresh.page.is_checked("#space-use3")
            metric = "amplitude_with_x2_m" if path == url else "amplitude_with_y2_m"  # ?study= alone keeps the default metric
            for k in (0, 2):
                fresh.page.evaluate("(k) => { const s = document.getElementById('space-slice'); s.value = String(k);"
                                    " s.dispatchEvent(new Event('input', {bubbles: true})); }", k)
                fresh.page.wait_for_function("(v) => document.getElementById('space-slice-label').textContent.includes(v)", arg=f"({k + 1} / 3)")
                col = study["metrics"][metric]

                def slice_drawn(k: int = k) -> bool:  # the heatmap redrawn with slice k's values
                    z = heatmap(fresh)["z"]
                    return all(z[j][i] is not None and close(z[j][i], col[(i * 4 + j) * 3 + k] * 1000, rel=1e-12)
                               for i in range(3) for j in range(4))

                wait_until(slice_drawn, timeout=RENDER_TIMEOUT_MS / 1000, what=f"slice {k + 1}'s heatmap")
            assert fresh.page.evaluate("() => window.flipflow.S.space.final") is True
            if path != url:  # the address bar keeps ?study= when the page writes its state into the hash
                fresh.page.wait_for_function("() => location.hash.length > 1")
                assert f"?study={sid}" in fresh.page.url
            assert fresh.posts == []  # reopened by GET /api/studies/{id}, not recomputed
            assert fresh.errors == []
        finally:
            fresh.close()
