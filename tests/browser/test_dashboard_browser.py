"""The browser dashboard, driven through Debian's chromium with Playwright against the real server.

Each test opens a fresh browser context; numbers shown on the page are compared with what the API
returns for the same inputs (the page keeps raw API values in data-raw attributes and in the
Plotly graph divs' .data).
"""

from __future__ import annotations

import csv
import io
import json
import math
import urllib.request
from typing import Any, Callable

import pytest

sync_api = pytest.importorskip("playwright.sync_api")

pytestmark = pytest.mark.browser

DOFS = ["x1", "y1", "x2", "y2", "phi"]
RENDER_TIMEOUT_MS = 20_000
# the steady-state period is the figure spec "period" (one panel per DOF: trace 0 without, 1 with impact)
WITH_X1, WITHOUT_PHI = "period-0-1", "period-4-0"


def api(base: str, path: str, body: dict | None = None) -> dict:
    data = None if body is None else json.dumps(body).encode()
    req = urllib.request.Request(base + path, data=data, headers={"content-type": "application/json"})
    with urllib.request.urlopen(req, timeout=60) as r:
        return json.loads(r.read())


def close(a: float, b: float, rel: float = 1e-9, abs_: float = 1e-12) -> bool:
    return math.isclose(a, b, rel_tol=rel, abs_tol=abs_)


EXPORT_REL = 5e-6  # exports write 6 significant digits


def note_of(line: str) -> str | None:
    """the text of a '#' line: a table's title (# title), or a context line written as one quoted cell
    ("# link: ..."), so that a comma in it cannot start a cell; None for a data line"""
    if line.startswith("# "):
        return line[2:]
    cells = next(csv.reader([line]))
    return cells[0][2:] if line.startswith('"# ') and len(cells) == 1 else None


def read_csv(path: str) -> tuple[list[str], list[str], list[list[str]]]:
    """an exported CSV: its '#' context lines, the column heads and the rows"""
    lines = open(path, encoding="utf-8").read().splitlines()
    notes = [note_of(line) for line in lines if note_of(line) is not None]
    rows = list(csv.reader(io.StringIO("\n".join(line for line in lines if note_of(line) is None))))
    return notes, rows[0], rows[1:]


CONTEXT_LINES = 4  # preset, changed inputs, link, units


def read_tables(path: str) -> tuple[list[str], dict[str, tuple[list[str], list[list[str]]]]]:
    """an exported table CSV: its context lines, then {title: (head, rows)} of the tables, each after its '# title'"""
    lines = open(path, encoding="utf-8").read().splitlines()
    notes = [note_of(line) for line in lines[:CONTEXT_LINES]]
    assert all(line.startswith('"# ') for line in lines[:CONTEXT_LINES]), "context lines are quoted cells"
    tables: dict[str, list[str]] = {}
    title = None
    for line in lines[CONTEXT_LINES:]:
        if line.startswith("# "):
            title = line[2:]
            tables[title] = []
        else:
            tables[title].append(line)
    parsed = {t: list(csv.reader(io.StringIO("\n".join(body)))) for t, body in tables.items()}
    return notes, {t: (rows[0], rows[1:]) for t, rows in parsed.items()}


def assert_table_export(head: list[str], rows: list[list[str]]) -> None:
    """each column named once; every number written with at most 6 significant digits"""
    assert len(set(head)) == len(head), head
    for row in rows:
        assert len(row) == len(head), row
        for cell in row:
            try:
                v = float(cell)
            except ValueError:
                continue
            assert v == float(f"{v:.6g}"), cell


def busy(message: str) -> bool:
    """The browser logs a 503 (server saturated, Retry-After) as a resource error; the page retries it."""
    return "status of 503" in message


class Page:
    """A dashboard page with its console errors collected."""

    def __init__(self, browser, base: str, path: str = "/", accept_downloads: bool = False,
                 timeout_ms: int = RENDER_TIMEOUT_MS, viewport: tuple[int, int] = (1500, 950),
                 watch: Callable[[Any], None] | None = None):
        """`timeout_ms` bounds each wait of the page (Playwright's too): more for pages that also render 3D;
        `watch(page)` runs before the page loads (to record its requests from the first one on)."""
        self.timeout_ms = timeout_ms
        self.context = browser.new_context(viewport={"width": viewport[0], "height": viewport[1]},
                                           accept_downloads=accept_downloads)
        self.context.set_default_timeout(max(timeout_ms, 30_000))
        self.page = self.context.new_page()
        self.errors: list[str] = []
        self.page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" and not busy(m.text) else None)
        self.page.on("pageerror", lambda e: self.errors.append(str(e)))
        if watch is not None:
            watch(self.page)
        self.base = base
        self.page.goto(base + path)
        self.wait_render(0)

    def render_seq(self) -> int:
        return self.page.evaluate("() => (window.__lastRender ? window.__lastRender.seq : 0)")

    def wait_render(self, after: int) -> None:
        self.page.wait_for_function("(n) => window.__lastRender && window.__lastRender.seq > n", arg=after,
                                    timeout=self.timeout_ms)

    def wait_current(self) -> None:
        """until the latest input's solve has been drawn"""
        self.page.wait_for_function(
            "() => window.__lastRender && window.__lastRender.seq === window.flipflow.S.inputSeq", timeout=self.timeout_ms)

    def params(self) -> tuple[str, dict]:
        st = self.page.evaluate("() => ({preset: window.flipflow.S.state.preset, params: window.flipflow.S.state.params})")
        return st["preset"], st["params"]

    def headline(self) -> dict:
        """{(which, case, dof, q): raw} from the headline table."""
        cells = self.page.eval_on_selector_all(
            "#headline-table td[data-q]",
            "els => els.map(e => [e.dataset.which, e.dataset.case || '', e.dataset.dof, e.dataset.q, e.dataset.raw, e.textContent])")
        return {(w, c, d, q): (float(raw) if raw != "" else None, text) for w, c, d, q, raw, text in cells}

    def trace(self, plot_id: str, uid: str) -> dict:
        return self.page.evaluate(
            "([id, uid]) => { const t = document.getElementById(id).data.find(t => t.uid === uid);"
            " return t ? {x: Array.from(t.x), y: Array.from(t.y), name: t.name} : null; }", [plot_id, uid])

    def set_slider(self, name: str, pos: int) -> None:
        self.page.evaluate(
            "([name, pos]) => { const s = document.querySelector(`.field[data-field='${name}'] input[type=range]`);"
            " s.value = String(pos); s.dispatchEvent(new Event('input', {bubbles: true}));"
            " s.dispatchEvent(new Event('change', {bubbles: true})); }", [name, pos])

    def set_number(self, name: str, value: str) -> None:
        box = self.page.locator(f".field[data-field='{name}'] input.num")
        box.fill(value)
        box.press("Enter")

    def close(self) -> None:
        self.context.close()


def unit_disp(dof: str, v: float, factor: float) -> float:
    return v if dof == "phi" else v * factor


def key_of(dof: str, q: str) -> str:
    return f"{q}_{'rad' if dof == 'phi' else 'mm'}"


def test_page_loads_and_headline_equals_api(browser, live_server):
    pg = Page(browser, live_server)
    try:
        sol = api(live_server, "/api/solve", {})
        cells = pg.headline()
        for dof in DOFS:
            for case in ("without_impact", "with_impact"):
                for q in ("amplitude", "offset", "max", "min"):
                    raw, text = cells[("current", case, dof, q)]
                    assert close(raw, sol[case][dof][key_of(dof, q)]), (case, dof, q)
            raw, _ = cells[("current", "", dof, "change")]
            assert close(raw, sol["amplitude_change"][dof])
        # displayed text follows the raw numbers (mm, 3 decimals)
        assert cells[("current", "with_impact", "x1", "amplitude")][1] == f"{sol['with_impact']['x1']['amplitude_mm']:.3f}"
        shown_f = pg.page.eval_on_selector_all("#modes-table td[data-mode]:not([data-which])", "els => els.map(e => Number(e.dataset.raw))")
        assert all(close(a, b) for a, b in zip(shown_f, sol["natural_frequencies_hz"], strict=True))
        p_raw = float(pg.page.get_attribute(".kf[data-key=excitation_force_N]", "data-raw"))
        b_raw = float(pg.page.get_attribute(".kf[data-key=B_m]", "data-raw"))
        assert close(p_raw, sol["excitation_force_N"]) and close(b_raw, sol["B_m"])
        warnings = pg.page.inner_text("#warnings")
        assert sol["warnings"] and all(w in warnings for w in sol["warnings"])
        assert "phi" in warnings
        # every field has a row with its provenance badge
        fields = api(live_server, "/api/presets")["fields"]
        rows = pg.page.eval_on_selector_all(".field", "els => els.map(e => e.dataset.field)")
        assert sorted(rows) == sorted(fields)
        assert pg.page.inner_text(".field[data-field=J1_kg_m2] .badge") == "calibrated"
        assert pg.page.inner_text(".field[data-field=speed_rpm] .badge") == "paper"
        assert "no 3D viewer" in pg.page.inner_text("#viewer-panel") or "not enabled" in pg.page.inner_text("#viewer-panel")
        pg.page.wait_for_function("() => document.getElementById('plot-period').data !== undefined")
        assert pg.errors == []
    finally:
        pg.close()


def test_slider_moves_plot_to_the_api_values(browser, live_server):
    pg = Page(browser, live_server)
    try:
        before = pg.trace("plot-period", WITH_X1)
        pg.set_slider("speed_rpm", 300)
        pg.wait_current()
        preset, params = pg.params()
        assert params["speed_rpm"] != 813
        shown = pg.page.input_value(".field[data-field=speed_rpm] input.num")
        assert float(shown) == params["speed_rpm"]
        assert pg.page.inner_text(".field[data-field=speed_rpm] .badge") == "user"
        # the slider's release moved the same machine: T and t1 as the amplitude-frequency curve scales them
        moved = api(live_server, "/api/same-machine", {"preset": preset, "speed_rpm": params["speed_rpm"]})["params"]
        assert params == moved and params["panel_accel_g"] != api(live_server, "/api/solve", {})["params"]["panel_accel_g"]
        changed = {k: v for k, v in params.items() if v != api(live_server, "/api/solve", {"preset": preset})["params"][k]}
        sol = api(live_server, "/api/solve", {"preset": preset, "params": changed})
        after = pg.trace("plot-period", WITH_X1)
        assert after["y"] != before["y"]
        assert len(after["y"]) == len(sol["period"]["t_s"])
        assert all(close(a, b) for a, b in zip(after["y"], sol["period"]["with_impact"]["x1_mm"]))
        assert all(close(a, b * 1000) for a, b in zip(after["x"], sol["period"]["t_s"]))
        force = pg.trace("plot-force", "fig9-0-0")
        assert all(close(a, b / 1000) for a, b in zip(force["y"], sol["period"]["Fx_N"]))
        raw, _ = pg.headline()[("current", "with_impact", "y1", "amplitude")]
        assert close(raw, sol["with_impact"]["y1"]["amplitude_mm"])
        # "n only": T and t1 keep their values
        pg.page.select_option("#speed-mode", "fixed")
        pg.set_number("speed_rpm", "700")
        pg.wait_current()
        fixed = pg.params()[1]
        assert fixed["speed_rpm"] == 700 and all(fixed[k] == params[k] for k in ("panel_accel_g", "panel_work_time_s"))
        assert pg.errors == []
    finally:
        pg.close()


def test_invalid_input_is_reported_next_to_the_field(browser, live_server):
    pg = Page(browser, live_server)
    try:
        pg.set_number("centroid_angle_deg", "80")  # above arc_angle_deg = 60: a cross-field rule
        err = pg.page.locator(".field[data-field=centroid_angle_deg] .f-err")
        err.wait_for(state="visible", timeout=RENDER_TIMEOUT_MS)
        assert "arc_angle_deg" in err.inner_text()
        assert pg.page.is_visible("#global-error")
        # the last valid results stay on the page
        assert pg.page.locator("#headline-table td[data-q]").count() > 0
        pg.page.click(".field[data-field=centroid_angle_deg] .reset")
        pg.wait_current()
        assert not pg.page.is_visible(".field[data-field=centroid_angle_deg] .f-err")
    finally:
        pg.close()


def test_share_link_restores_state_in_a_fresh_browser(browser, live_server):
    pg = Page(browser, live_server)
    try:
        pg.set_number("k1x_N_per_m", "5e6")
        pg.page.select_option(".field[data-field=mass_placement] select", "split")
        pg.wait_current()
        for unit in ("#unit-len button[data-v=um]", "#unit-freq button[data-v=rpm]", "#unit-amp button[data-v=pp]"):
            pg.page.click(unit)
        pg.page.click(".tabs button[data-tab=sweep]")
        pg.page.check("#sweep-logy") if not pg.page.is_checked("#sweep-logy") else pg.page.uncheck("#sweep-logy")
        logy = pg.page.is_checked("#sweep-logy")
        pg.page.click("#share-btn")
        link_box = pg.page.locator("#share-link")
        pg.page.wait_for_function("() => document.getElementById('share-link').value.includes('/s/')")
        link = link_box.input_value()
        cells_a = pg.headline()
        _, params_a = pg.params()
        assert pg.errors == []
    finally:
        pg.close()

    fresh = Page(browser, live_server, path=link.removeprefix(live_server))
    try:
        _, params_b = fresh.params()
        assert params_b == params_a
        assert float(fresh.page.input_value(".field[data-field=k1x_N_per_m] input.num")) == 5e6
        assert fresh.page.input_value(".field[data-field=mass_placement] select") == "split"
        assert fresh.page.inner_text(".field[data-field=k1x_N_per_m] .badge") == "user"
        for sel in ("#unit-len button[data-v=um]", "#unit-freq button[data-v=rpm]", "#unit-amp button[data-v=pp]"):
            assert "on" in fresh.page.get_attribute(sel, "class")
        assert "on" in fresh.page.get_attribute(".tabs button[data-tab=sweep]", "class")
        assert fresh.page.is_visible("#plot-sweep")
        assert fresh.page.is_checked("#sweep-logy") == logy
        cells_b = fresh.headline()
        assert cells_b == cells_a  # same raw numbers and the same text (µm, peak-to-peak)
        raw, text = cells_b[("current", "with_impact", "x1", "amplitude")]
        assert text == f"{raw * 1000 * 2:.1f}"
        # the restored page's URL follows its state: a reload keeps it
        fresh.page.reload()
        fresh.wait_render(0)
        assert fresh.params()[1] == params_a
        assert fresh.errors == []
    finally:
        fresh.close()


def test_compare_shows_both_cases(browser, live_server):
    pg = Page(browser, live_server)
    try:
        pg.page.click("#pin-a")
        pg.page.wait_for_selector("#compare-panel:not([hidden])")
        pg.set_number("material_mass_kg", "7000")
        pg.wait_current()
        pg.page.wait_for_function("() => [...document.querySelectorAll('#compare-bar code')].some(e => e.textContent === 'material_mass_kg')")
        a = api(live_server, "/api/solve", {})
        b = api(live_server, "/api/solve", {"params": {"material_mass_kg": 7000}})
        cells = pg.headline()
        assert {w for w, *_ in cells} == {"current"}  # one headline (B); A sits in the comparison
        diff = pg.page.eval_on_selector_all("#diff-table td[data-dof]", "els => els.map(e => [e.dataset.dof, e.dataset.q, e.dataset.which, Number(e.dataset.raw)])")
        shown = {(d, q, w): v for d, q, w, v in diff}
        for dof in DOFS:
            assert close(cells[("current", "with_impact", dof, "amplitude")][0], b["with_impact"][dof][key_of(dof, "amplitude")])
            for q, case in (("amplitude_with", "with_impact"), ("amplitude_without", "without_impact")):
                assert close(shown[(dof, q, "A")], a[case][dof][key_of(dof, "amplitude")])
                assert close(shown[(dof, q, "B")], b[case][dof][key_of(dof, "amplitude")])
        fa = pg.page.eval_on_selector("#diff-table td[data-q=f4][data-which=A]", "e => Number(e.dataset.raw)")
        assert close(fa, a["natural_frequencies_hz"][3])
        trace_a = pg.trace("plot-period", "A-" + WITH_X1)
        trace_b = pg.trace("plot-period", WITH_X1)
        assert all(close(v, w) for v, w in zip(trace_a["y"], a["period"]["with_impact"]["x1_mm"]))
        assert all(close(v, w) for v, w in zip(trace_b["y"], b["period"]["with_impact"]["x1_mm"]))
        assert pg.page.locator("#plot-period").bounding_box()["y"] < 950  # the plots stay in view
        # the sweep overlays both cases once the streams are in
        pg.page.click(".tabs button[data-tab=sweep]")
        n_sweep = api(live_server, "/api/schema")["requests"]["sweep"]["n_points"]["default"]
        pg.page.wait_for_function(
            "(n) => { const d = document.getElementById('plot-sweep').data || [];"
            " const a = d.find(t => t.uid === 'A-sweep-0-1'), b = d.find(t => t.uid === 'sweep-0-1');"
            " return a && b && a.x.length === n && b.x.length === n; }", arg=n_sweep, timeout=RENDER_TIMEOUT_MS)
        assert pg.errors == []
    finally:
        pg.close()


def csv_head(pg: Page, plot_id: str, uid: str) -> str:
    """the CSV column of a trace: its series and its y axis as the plot names them"""
    meta = pg.page.evaluate("([id, uid]) => document.getElementById(id).data.find(t => t.uid === uid).meta", [plot_id, uid])
    return f"{meta['series']} · {meta['y']}"


def test_export_csv_holds_the_plotted_numbers(browser, live_server):
    pg = Page(browser, live_server, accept_downloads=True)
    try:
        with pg.page.expect_download() as info:
            pg.page.click("button[data-csv=plot-period]")
        notes, head, body = read_csv(info.value.path())
        assert notes[0] == "preset: paper-calibrated" and notes[1] == "changed inputs: none" and notes[2].startswith("link: http")
        sol = api(live_server, "/api/solve", {})
        assert head[0] == "time t [ms]"
        t = [float(r[0]) for r in body]
        assert all(close(a, b * 1000, rel=EXPORT_REL) for a, b in zip(t, sol["period"]["t_s"], strict=True))
        col = head.index(csv_head(pg, "plot-period", WITH_X1))
        assert all(close(float(r[col]), v, rel=EXPORT_REL) for r, v in zip(body, sol["period"]["with_impact"]["x1_mm"], strict=True))
        col = head.index(csv_head(pg, "plot-period", WITHOUT_PHI))
        assert all(close(float(r[col]), v, rel=EXPORT_REL) for r, v in zip(body, sol["period"]["without_impact"]["phi_rad"], strict=True))
        assert all(len(v.replace("-", "").replace(".", "").split("e")[0].lstrip("0")) <= 6 for r in body for v in r if v)
        # the trajectories: one x column per trace, each named with its series (every head once)
        with pg.page.expect_download() as info:
            pg.page.click("button[data-csv=plot-traj]")
        _, head, body = read_csv(info.value.path())
        assert_table_export(head, body)
        traces = pg.page.evaluate("() => document.getElementById('plot-traj').data.map(t => t.meta.series)")
        assert f"{traces[0]} · displacement x₁ [mm]" in head
        with pg.page.expect_download() as info:
            pg.page.click("#export-json")
        doc = json.loads(open(info.value.path(), encoding="utf-8").read())
        assert doc["scenario"]["preset"] == sol["preset"]
        assert close(doc["results"]["solve"]["B_m"], sol["B_m"])
        with pg.page.expect_download() as info:
            pg.page.click("button[data-png=plot-force]")
        assert open(info.value.path(), "rb").read(8) == b"\x89PNG\r\n\x1a\n"
        assert pg.errors == []
    finally:
        pg.close()


def test_paper_study_fills_table_and_curves(browser, live_server):
    pg = Page(browser, live_server, accept_downloads=True)
    try:
        pg.page.click(".tabs button[data-tab=study]")
        pg.page.click("#study-csv-table")  # nothing run yet: it says why
        assert "run the study first" in pg.page.inner_text("#study-csv-table ~ .tool-msg, .card-tools:has(#study-csv-table) .tool-msg")
        # the paper's studies come from the schema: one button each, values as the paper gives them
        studies = api(live_server, "/api/schema")["paper_studies"]
        assert pg.page.eval_on_selector_all("#study-quick button.quick", "els => els.map(e => e.dataset.study)") == [p["field"] for p in studies]
        assert "5000 / 6000 / 7000 kg" in pg.page.inner_text("button.quick[data-study=material_mass_kg]")
        assert "0.8 / 1 / 1.2 × current" in pg.page.inner_text("button.quick[data-study=panel_accel_g]")
        pg.page.click("button.quick[data-study=binding_coefficient]")
        pg.page.wait_for_function("() => document.querySelectorAll('#study-results tbody tr').length === 3",
                                  timeout=RENDER_TIMEOUT_MS)
        raw = pg.page.eval_on_selector_all("#study-results td[data-dof=x1][data-q=change]", "els => els.map(e => Number(e.dataset.raw))")
        want = [api(live_server, "/api/solve", {"params": {"binding_coefficient": v}})["amplitude_change"]["x1"] for v in (0.2, 0.3, 0.4)]
        assert all(close(a, b, rel=1e-9, abs_=1e-12) for a, b in zip(raw, want, strict=True))
        n = pg.page.evaluate("() => document.getElementById('plot-study').data.length")
        assert n == 3 * 4 * 2
        # the table CSV: what the table shows, in the units shown
        pg.page.click("#unit-len button[data-v=um]")
        pg.page.click("#unit-amp button[data-v=pp]")
        with pg.page.expect_download() as info:
            pg.page.click("#study-csv-table")
        _, tables = read_tables(info.value.path())
        (head, rows), = tables.values()
        assert_table_export(head, rows)
        assert head[0] == "η (binding_coefficient)" and head[1] == "amplitude change with impact at n, x1 [%]"
        assert head[6] == "amplitude with impact, x1 [µm p-p]" and head[-1] == "natural frequency f2 [Hz]"
        sols = [api(live_server, "/api/solve", {"params": {"binding_coefficient": v}}) for v in (0.2, 0.3, 0.4)]
        for row, sol in zip(rows, sols, strict=True):
            assert close(float(row[1]), 100 * sol["amplitude_change"]["x1"], rel=EXPORT_REL)
            assert close(float(row[6]), 2000 * sol["with_impact"]["x1"]["amplitude_mm"], rel=EXPORT_REL)
            assert close(float(row[-1]), sol["natural_frequencies_hz"][1], rel=EXPORT_REL)
        assert pg.errors == []
    finally:
        pg.close()


def test_viewer_panel_embeds_the_viewer_when_enabled(browser, live_server):
    """/api/viewer mocked: the iframe loads its url as given when the tab opens, and every solve carries the
    page's token (the server updates that page's scene from the same result: the answer names its revision),
    so no scene is posted after a solve (the real viewer: test_dashboard_viewer_browser.py)."""
    ctx = browser.new_context()
    solves: list[dict] = []
    scenes: list[dict] = []
    token = "TestToken_0123456789"

    def solve(route):
        solves.append(json.loads(route.request.post_data))
        resp = route.fetch()
        body = resp.json()
        body["viewer"] = {"token": token, "revision": len(solves)}
        route.fulfill(response=resp, body=json.dumps(body))

    try:
        page = ctx.new_page()
        page.route("**/api/viewer", lambda route: route.fulfill(
            status=200, content_type="application/json",
            body=json.dumps({"enabled": True, "url": "/healthz", "token": token})))
        page.route("**/api/viewer/scene", lambda route: (scenes.append(route.request.post_data), route.abort()))
        page.route("**/api/solve", solve)
        page.goto(live_server + "/")
        page.wait_for_function("() => window.__lastRender !== undefined", timeout=RENDER_TIMEOUT_MS)
        assert page.locator("#viewer-panel iframe").count() == 0  # created when the tab is first shown
        page.click(".tabs button[data-tab=viewer]")
        frame = page.locator("#viewer-panel iframe")
        assert frame.get_attribute("src") == live_server + "/healthz"  # the root-relative url, resolved against the page
        assert frame.is_visible()
        assert page.get_attribute("#viewer-panel", "data-token") == token
        assert frame.bounding_box()["height"] >= 500
        page.wait_for_function("() => document.getElementById('viewer-panel').dataset.revision === '1'", timeout=RENDER_TIMEOUT_MS)
        assert solves[0]["viewer_token"] == token and solves[0]["params"] == {}
        box = page.locator(".field[data-field=speed_rpm] input.num")
        box.fill("700")
        box.press("Enter")
        page.wait_for_function("() => document.getElementById('viewer-panel').dataset.revision === '2'", timeout=RENDER_TIMEOUT_MS)
        # a new speed moves the same machine in the solve itself: the machine as it was, and the speed
        assert solves[1]["same_machine_speed_rpm"] == 700 and solves[1]["params"] == {} and solves[1]["viewer_token"] == token
        assert scenes == []
    finally:
        ctx.close()


def operating_point_solves(base: str) -> float:
    with urllib.request.urlopen(base + "/metrics", timeout=30) as r:
        text = r.read().decode()
    return sum(float(line.split()[-1]) for line in text.splitlines() if line.startswith("flipflow_operating_point_solves_total"))


def settled_speed_change(pg: Page, base: str, rpm: int) -> float:
    """the operating-point solves the server computed for one settled speed change typed in its box"""
    pg.page.wait_for_function("() => { const S = window.flipflow.S; return S.sweep && S.sweep.complete && S.time && S.time.complete; }",
                              timeout=pg.timeout_ms)
    before = operating_point_solves(base)
    pg.set_number("speed_rpm", str(rpm))
    pg.wait_current()
    pg.page.wait_for_function(
        "(rpm) => { const S = window.flipflow.S; return S.sweep && S.sweep.complete && Math.abs(S.sweep.operating_frequency_hz - rpm / 60) < 1e-9"
        " && S.time && S.time.complete && Math.abs(S.time.period_s - 60 / rpm) < 1e-9; }", arg=rpm, timeout=pg.timeout_ms)
    return operating_point_solves(base) - before


def test_one_speed_change_solves_the_operating_point_once(browser, live_server):
    pg = Page(browser, live_server)
    try:
        assert settled_speed_change(pg, live_server, 777) == 1
        assert pg.errors == []
    finally:
        pg.close()


def test_headline_csv_follows_the_unit_toggles(browser, live_server):
    pg = Page(browser, live_server, accept_downloads=True)
    try:
        pg.page.click("#unit-len button[data-v=um]")
        pg.page.click("#unit-amp button[data-v=pp]")
        pg.page.click("#unit-freq button[data-v=rpm]")
        with pg.page.expect_download() as info:
            pg.page.click("#headline-csv")
        notes, tables = read_tables(info.value.path())
        assert "lengths in µm, amplitudes peak-to-peak (p-p)" in notes[3] and "frequencies in rpm" in notes[3]
        assert "#preset=paper-calibrated" in notes[2] and "v.units.len=um" in notes[2]
        head, body = tables["steady state at the operating speed, one period"]
        assert_table_export(head, body)
        assert head == ["dof", "case", "amplitude p-p", "offset (mean)", "max", "min", "unit", "amplitude change with/without impact [%]"]
        sol = api(live_server, "/api/solve", {})
        row = next(r for r in body if r[0] == "x1" and r[1] == "with_impact")
        assert row[6] == "µm" and close(float(row[2]), 2 * 1000 * sol["with_impact"]["x1"]["amplitude_mm"], rel=EXPORT_REL)
        assert close(float(row[7]), 100 * sol["amplitude_change"]["x1"], rel=EXPORT_REL)
        phi = next(r for r in body if r[0] == "phi" and r[1] == "with_impact")
        assert phi[6] == "rad" and close(float(phi[2]), 2 * sol["with_impact"]["phi"]["amplitude_rad"], rel=EXPORT_REL)
        head, body = tables["operating point and natural frequencies"]
        assert_table_export(head, body)
        point = {r[0]: r for r in body}
        assert point["natural frequency f1"][2] == "rpm"
        assert close(float(point["natural frequency f1"][1]), 60 * sol["natural_frequencies_hz"][0], rel=EXPORT_REL)
        assert point["excitation force P"][2] == "kN" and close(float(point["excitation force P"][1]), sol["excitation_force_N"] / 1000, rel=EXPORT_REL)
        with pg.page.expect_download() as info:
            pg.page.click("button[data-png=plot-period]")
        assert open(info.value.path(), "rb").read(8) == b"\x89PNG\r\n\x1a\n"
        assert pg.errors == []
    finally:
        pg.close()


def test_a_linked_view_with_wrong_types_opens_with_the_defaults(browser, live_server):
    """stored views are checked by the server; a link's hash reaches the page as it is"""
    hostile = ("v.units=null&v.study.values=x&v.study.field=no_such_field&v.sweep.n_points=-5&v.sweep.logy=yes"
               "&v.space.axes=3&v.tab=7&v.kpi_bands.machine_index={\"pass\":\"wide\"}&v.future_key=1")
    pg = Page(browser, live_server, path=f"/#preset=paper-calibrated&{hostile}")
    try:
        got = pg.page.evaluate("() => window.flipflow.S.state.view")
        want = pg.page.evaluate("() => window.flipflow.S.defaults")
        for key in ("units", "study", "sweep", "space", "tab", "kpi_bands"):
            assert got[key] == want[key], key
        assert "future_key" not in got
        assert pg.headline()[("current", "with_impact", "x1", "amplitude")][0] > 0
        assert pg.errors == []
    finally:
        pg.close()
