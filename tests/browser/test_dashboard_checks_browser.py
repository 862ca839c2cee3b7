"""The dashboard's design tools beyond the paper, driven through Debian's chromium against the real server.

Design checks (design_checks of /api/solve), the operating window (/api/window), run-up / run-down
(/api/runup) and the rubber-spring designer (/api/springs): what the page shows is compared with what
the API returns for the same inputs (raw API values sit in data-raw attributes and Plotly's .data).
"""

from __future__ import annotations

import json

import pytest

from flipflow.app.figures.build import figure_dict

from tests.browser.test_dashboard_browser import (DOFS, EXPORT_REL, RENDER_TIMEOUT_MS, Page, api, assert_table_export,
                                                  close, key_of, read_csv, read_tables)

sync_api = pytest.importorskip("playwright.sync_api")

pytestmark = pytest.mark.browser

CHECKS_DEFAULT = {"resonance_margin": 0.1, "rubber_height_m": 0.04, "allowed_shear_strain": 0.5,
                  "allowed_compression_strain": 0.15}
WINDOW_DEFAULT = {"f_min_hz": 5, "f_max_hz": 25, "n_points": 81, "main_amplitude_min_mm": 2, "main_amplitude_max_mm": 6,
                  "relative_amplitude_max_mm": 5, "resonance_margin": 0.1}
RUNUP_DEFAULT = {"ramp_time_s": 8, "settle_time_s": 1, "direction": "up", "with_impact": False, "points": 2000}
SPRINGS_DEFAULT = {"a_mm": 240, "b_mm": 80, "h_mm": 40, "E_MPa": 1.8, "G_MPa": 0.6}  # count: the schema's default


def set_input(pg: Page, selector: str, value: str) -> None:
    box = pg.page.locator(selector)
    box.fill(value)
    box.dispatch_event("change")


def open_tab(pg: Page, tab: str) -> None:
    pg.page.click(f".tabs button[data-tab={tab}]")
    pg.page.wait_for_selector(f".tab-panel[data-tab={tab}]:not([hidden])")


def resonance_rows(pg: Page) -> list[dict]:
    return pg.page.eval_on_selector_all("#resonance-table tbody tr", """rows => rows.map(r => ({
        mode: Number(r.dataset.mode), harmonic: Number(r.dataset.harmonic), flagged: r.dataset.flagged === 'true',
        highlighted: r.classList.contains('flagged'),
        fn: Number(r.querySelector('td[data-q=fn]').dataset.raw),
        exc: Number(r.querySelector('td[data-q=excitation]').dataset.raw),
        d: Number(r.querySelector('td[data-q=distance]').dataset.raw),
        text: r.querySelector('td[data-q=distance]').textContent,
        status: r.querySelector('td.st').textContent}))""")


def indicators(pg: Page) -> dict[str, tuple[float, str]]:
    cells = pg.page.eval_on_selector_all("#indicators-table td[data-key]", "els => els.map(e => [e.dataset.key, e.dataset.raw, e.textContent])")
    return {k: (float(raw), text) for k, raw, text in cells}


def assert_checks_equal(pg: Page, dc: dict) -> None:
    rows = resonance_rows(pg)
    assert len(rows) == len(dc["resonance_margins"]) == 15
    for row, want in zip(rows, dc["resonance_margins"], strict=True):
        assert row["mode"] == want["mode"] and row["harmonic"] == want["harmonic"]
        assert row["flagged"] is want["flagged"] and row["highlighted"] is want["flagged"]
        assert close(row["fn"], want["natural_frequency_hz"]) and close(row["exc"], want["excitation_frequency_hz"])
        assert close(row["d"], want["relative_distance"])
        assert row["text"] == f"{'+' if want['relative_distance'] >= 0 else ''}{want['relative_distance'] * 100:.1f} %"
        assert ("within" in row["status"]) is want["flagged"]
    ind = indicators(pg)
    mi, rs, ss, tf = dc["machine_index"], dc["relative_stroke"], dc["spring_strain"], dc["transmitted_force"]
    for key, want in [("machine_index", mi["K"]), ("amplitude", mi["amplitude_mm"]), ("panel_accel_g", mi["panel_accel_g"]),
                      ("x2_pp", rs["x2_pp_mm"]), ("y2_pp", rs["y2_pp_mm"]), ("shear", ss["shear"]),
                      ("compression", ss["compression"]), ("isolation_ratio", tf["isolation_ratio"]),
                      ("foundation_force", tf["foundation_force_N"]), ("foundation_force_ratio", tf["foundation_force_ratio"])]:
        assert close(ind[key][0], want), key
    for key in ("shear", "compression"):
        badge = pg.page.inner_text(f"#indicators-table tr[data-key={key}] .chk-badge")
        assert badge == ("pass" if ss[f"{key}_ok"] else "fail")  # the strain targets pass or fail
    cells = pg.page.eval_on_selector_all("#transmitted-table td[data-side]", "els => els.map(e => [e.dataset.side, e.dataset.q, Number(e.dataset.raw), e.textContent])")
    shown = {(side, q): (raw, text) for side, q, raw, text in cells}
    assert len(shown) == 6 * len(tf["sides"])
    half_P = tf["foundation_force_N"] / tf["foundation_force_ratio"]  # the API's P/2
    for s in tf["sides"]:
        for q in ("horizontal_amplitude_N", "horizontal_mean_N", "vertical_amplitude_N", "vertical_mean_N"):
            raw, text = shown[(s["side"], q)]
            assert close(raw, s[q]) and text == f"{s[q] / 1000:.2f}"
        raw, text = shown[(s["side"], "isolation_ratio")]  # per side: rocking cannot hide in the total
        assert close(raw, s["isolation_ratio"]) and text == f"{s['isolation_ratio']:.4f}"
        raw, text = shown[(s["side"], "vertical_ratio")]
        assert close(raw, s["vertical_amplitude_N"] / half_P) and text == f"{raw:.4f}"
    larger = max(tf["sides"], key=lambda s: s["vertical_amplitude_N"])
    assert close(shown[(larger["side"], "vertical_ratio")][0], tf["foundation_force_ratio"])
    total = pg.page.get_attribute("#transmitted-table td[data-q=total_isolation_ratio]", "data-raw")
    assert close(float(total), tf["isolation_ratio"])


def banner_items(pg: Page) -> list[str]:
    return pg.page.eval_on_selector_all("#warnings .warn-item", "els => els.map(e => e.textContent.replace(/^⚠/, ''))")


def merged_warnings(sol: dict) -> list[str]:
    """the solve warnings, then the design-check warnings they do not already say (they add ': resonance risk')"""
    out = list(sol["warnings"])
    out += [w for w in sol["design_checks"]["warnings"] if not any(s == w or s.startswith(w) for s in sol["warnings"])]
    return out


def tool_message(pg: Page, button: str) -> str:
    """what an export button says when it has nothing to export"""
    return pg.page.locator(button).locator("xpath=ancestor::*[contains(@class, 'card-tools')]").locator(".tool-msg").inner_text()


def download_tables(pg: Page, button: str) -> tuple[list[str], dict]:
    with pg.page.expect_download() as info:
        pg.page.click(button)
    notes, tables = read_tables(info.value.path())
    for head, rows in tables.values():
        assert_table_export(head, rows)
    return notes, tables


def test_design_checks_tab_equals_api_for_the_default_preset(browser, live_server):
    pg = Page(browser, live_server, accept_downloads=True)
    try:
        sol = api(live_server, "/api/solve", {"checks": CHECKS_DEFAULT})
        dc = sol["design_checks"]
        assert dc == api(live_server, "/api/solve", {})["design_checks"]  # the page's defaults are the API's
        open_tab(pg, "checks")
        assert_checks_equal(pg, dc)
        # the phi mode lies 4 % above the operating speed: flagged and highlighted
        phi = [r for r in resonance_rows(pg) if r["flagged"] and r["harmonic"] == 1]
        assert len(phi) == 1 and phi[0]["mode"] == 4 and phi[0]["text"] == "+4.3 %"
        assert pg.page.inner_text("#resonance-table tr.flagged[data-mode='4'][data-harmonic='1'] td.dom") == "φ"
        assert pg.page.inner_text("#checks-tab-flag") == str(sum(r["flagged"] for r in dc["resonance_margins"]))
        # design_checks.warnings merged into the banner, each said once
        items = banner_items(pg)
        assert items == merged_warnings(sol)
        for w in dc["warnings"]:
            assert sum(w in i for i in items) == 1, w
        # the length toggle: A and the strokes in µm
        pg.page.click("#unit-len button[data-v=um]")
        pg.page.wait_for_function("() => document.querySelector('#indicators-table tr[data-key=amplitude] td.u').textContent === 'µm'")
        assert indicators(pg)["amplitude"][1] == f"{dc['machine_index']['amplitude_mm'] * 1000:.1f}"
        # the CSV holds the tables as shown: µm, rpm, %, kN; each column named once with its unit
        pg.page.click("#unit-freq button[data-v=rpm]")
        notes, tables = download_tables(pg, "#checks-csv")
        assert "lengths in µm" in notes[3] and "frequencies in rpm" in notes[3]
        head, rows = next(t for title, t in tables.items() if title.startswith("resonance margins"))
        assert head == ["mode", "dominant DOF", "natural frequency f_n [rpm]", "harmonic k", "k·n [rpm]", "(f_n − k·n)/(k·n) [%]", "flagged"]
        for row, want in zip(rows, dc["resonance_margins"], strict=True):
            assert close(float(row[2]), 60 * want["natural_frequency_hz"], rel=EXPORT_REL)
            assert close(float(row[4]), 60 * want["excitation_frequency_hz"], rel=EXPORT_REL)
            assert close(float(row[5]), 100 * want["relative_distance"], rel=EXPORT_REL) and row[6] == str(want["flagged"]).lower()
        head, rows = next(t for title, t in tables.items() if title.startswith("indicators"))
        ind_rows = {r[0]: r for r in rows}
        a = ind_rows["A, main frame along the excitation line (0-pk)"]
        assert a[2] == "µm" and close(float(a[1]), 1000 * dc["machine_index"]["amplitude_mm"], rel=EXPORT_REL)
        ff = ind_rows["foundation force, larger side, vertical (0-pk)"]
        assert ff[2] == "kN" and close(float(ff[1]), dc["transmitted_force"]["foundation_force_N"] / 1000, rel=EXPORT_REL)
        head, rows = next(t for title, t in tables.items() if title.startswith("transmitted force"))
        assert head[1] == "horizontal amplitude [kN]"
        side = dc["transmitted_force"]["sides"][0]
        assert rows[0][0] == side["side"] and close(float(rows[0][3]), side["vertical_amplitude_N"] / 1000, rel=EXPORT_REL)
        pg.page.click("#unit-freq button[data-v=Hz]")
        # a narrower margin goes with the solve: the 3x row of mode 5 (7.3 %) is no longer flagged
        seq = pg.render_seq()
        set_input(pg, "#chk-margin", "5")
        pg.wait_render(seq)
        pg.wait_current()
        sol5 = api(live_server, "/api/solve", {"checks": {**CHECKS_DEFAULT, "resonance_margin": 0.05}})
        dc5 = sol5["design_checks"]
        assert dc5["limits"]["resonance_margin"] == 0.05
        assert_checks_equal(pg, dc5)
        assert [(r["mode"], r["harmonic"]) for r in resonance_rows(pg) if r["flagged"]] == [(4, 1)]
        assert banner_items(pg) == merged_warnings(sol5)
        assert pg.errors == []
    finally:
        pg.close()


def test_design_checks_for_the_paper_printed_preset(browser, live_server):
    pg = Page(browser, live_server)
    try:
        seq = pg.render_seq()
        pg.page.select_option("#preset-select", "paper-printed")
        pg.wait_render(seq)
        pg.wait_current()
        open_tab(pg, "checks")
        dc = api(live_server, "/api/solve", {"preset": "paper-printed", "checks": CHECKS_DEFAULT})["design_checks"]
        assert_checks_equal(pg, dc)
        # a natural frequency at the operating speed (y2, +1.2 %) and the compression strain exceeded
        flagged = [r for r in resonance_rows(pg) if r["flagged"]]
        assert [(r["mode"], r["harmonic"], r["text"]) for r in flagged] == [(5, 1, "+1.2 %")]
        assert not dc["spring_strain"]["compression_ok"]
        assert pg.page.inner_text("#indicators-table tr[data-key=compression] .chk-badge") == "fail"
        assert "compression strain exceeded" in pg.page.inner_text("#checks-summary")
        sol = api(live_server, "/api/solve", {"preset": "paper-printed", "checks": CHECKS_DEFAULT})
        assert banner_items(pg) == merged_warnings(sol)
        assert any("compression strain" in i for i in banner_items(pg))
        # a higher allowed compression strain clears it
        seq = pg.render_seq()
        set_input(pg, "#chk-comp", "0.6")
        pg.wait_render(seq)
        pg.wait_current()
        assert pg.page.inner_text("#indicators-table tr[data-key=compression] .chk-badge") == "pass"
        assert not any("compression strain" in i for i in banner_items(pg))
        assert pg.errors == []
    finally:
        pg.close()


def test_operating_window_and_use_this_speed(browser, live_server):
    pg = Page(browser, live_server, accept_downloads=True)
    try:
        open_tab(pg, "window")
        pg.page.click("#window-csv-table")  # nothing computed yet: it says why
        assert "compute the window first" in tool_message(pg, "#window-csv-table")
        # empty limits come from the design targets (the stroke bands halved: 3-5 mm, 8 mm); these are given
        assert [pg.page.input_value(s) for s in ("#win-amin", "#win-amax", "#win-rel", "#win-margin")] == ["", "", "", ""]
        for sel, value in (("#win-amin", "2"), ("#win-amax", "6"), ("#win-rel", "5"), ("#win-margin", "10")):
            set_input(pg, sel, value)
        pg.page.click("#win-run")
        pg.page.wait_for_function("() => window.flipflow.S.window && document.getElementById('plot-window').data[0].x.length > 0",
                                  timeout=RENDER_TIMEOUT_MS)
        win = api(live_server, "/api/window", WINDOW_DEFAULT)
        main = pg.trace("plot-window", "window-main")
        rel = pg.trace("plot-window", "window-rel")
        assert all(close(a, b) for a, b in zip(main["x"], win["f_hz"], strict=True))
        assert all(close(a, b) for a, b in zip(main["y"], win["main_amplitude_mm"], strict=True))
        assert all(close(a, b) for a, b in zip(rel["y"], win["relative_amplitude_mm"], strict=True))
        layout = pg.page.evaluate("() => document.getElementById('plot-window').layout")
        shapes = layout["shapes"]
        runs = sum(1 for i, v in enumerate(win["inside"]) if v and (i == 0 or not win["inside"][i - 1]))
        assert runs >= 1 and sum(s.get("name") == "window" for s in shapes) == 2 * runs  # both subplots
        assert any(s.get("name") == "resonance" for s in shapes)
        limits = sorted(s["y0"] for s in shapes if s.get("name") == "limit")
        assert limits == sorted([2, 6, 5])
        assert win["recommended_rpm"] == pytest.approx(1080)
        # the Hz/rpm toggle: x in rpm, the recommended speed stated in rpm
        pg.page.click("#unit-freq button[data-v=rpm]")
        pg.page.wait_for_function("() => document.getElementById('plot-window').data[0].x[0] === 300")
        assert pg.page.inner_text("#window-recommended") == "recommended: 1080 rpm"
        assert float(pg.page.get_attribute("#window-recommended", "data-raw-rpm")) == win["recommended_rpm"]
        assert pg.page.input_value("#win-fmin") == "300"
        with pg.page.expect_download() as info:
            pg.page.click("button[data-csv=plot-window]")
        _, head, body = read_csv(info.value.path())
        assert head[0] == "n [rpm]"
        assert all(close(float(r[0]), f * 60, rel=EXPORT_REL) for r, f in zip(body, win["f_hz"], strict=True))
        col = head.index("main frame A · A 0-pk [mm]")
        assert all(close(float(r[col]), v, rel=EXPORT_REL) for r, v in zip(body, win["main_amplitude_mm"], strict=True))
        pg.page.click("#unit-len button[data-v=um]")
        pg.page.click("#unit-amp button[data-v=pp]")
        notes, tables = download_tables(pg, "#window-csv-table")
        assert tool_message(pg, "#window-csv-table") == ""
        (title, (head, body)), = tables.items()
        assert title == "operating window: recommended speed 1080 rpm"
        assert head == ["speed n [rpm]", "main frame amplitude along the excitation line [µm p-p]", "relative amplitude max(x2, y2) [µm p-p]",
                        "resonance clear", "inside the window"]
        for r, f, a, rel, inside in zip(body, win["f_hz"], win["main_amplitude_mm"], win["relative_amplitude_mm"], win["inside"], strict=True):
            assert close(float(r[0]), 60 * f, rel=EXPORT_REL) and close(float(r[1]), 2000 * a, rel=EXPORT_REL)
            assert close(float(r[2]), 2000 * rel, rel=EXPORT_REL) and r[4] == str(inside).lower()
        pg.page.click("#unit-len button[data-v=mm]")
        pg.page.click("#unit-amp button[data-v='0pk']")
        # "use this speed" moves the same machine there: the headline is what the window showed at that speed
        seq = pg.render_seq()
        pg.page.click("#window-use")
        pg.wait_render(seq)
        pg.wait_current()
        _, params = pg.params()
        moved = api(live_server, "/api/same-machine", {"speed_rpm": win["recommended_rpm"]})["params"]
        assert params == moved and params["speed_rpm"] == win["recommended_rpm"]
        assert pg.page.input_value(".field[data-field=speed_rpm] input.num") == "1080"
        assert pg.page.inner_text(".field[data-field=speed_rpm] .badge") == "user"
        assert float(pg.page.get_attribute(".kf[data-key=speed_rpm]", "data-raw")) == win["recommended_rpm"]
        i = min(range(len(win["f_hz"])), key=lambda j: abs(win["f_hz"][j] * 60 - win["recommended_rpm"]))
        dc = pg.page.evaluate("() => window.flipflow.S.res.design_checks")
        res = pg.page.evaluate("() => window.flipflow.S.res.with_impact")
        assert close(dc["machine_index"]["amplitude_mm"], win["main_amplitude_mm"][i], rel=1e-6)
        assert close(max(res["x2"]["amplitude_mm"], res["y2"]["amplitude_mm"]), win["relative_amplitude_mm"][i], rel=1e-6)
        changed = {k: v for k, v in params.items() if v != api(live_server, "/api/solve", {})["params"][k]}
        sol = api(live_server, "/api/solve", {"params": changed})
        cells = pg.headline()
        for dof in DOFS:
            assert close(cells[("current", "with_impact", dof, "amplitude")][0], sol["with_impact"][dof][key_of(dof, "amplitude")])
        # the window is recomputed for the new n and shaded on the amplitude-frequency plot
        pg.page.wait_for_function("() => document.getElementById('window-use').textContent === 'Operating at this speed'",
                                  timeout=RENDER_TIMEOUT_MS)
        open_tab(pg, "sweep")
        pg.page.wait_for_function(
            "() => { const gd = document.getElementById('plot-sweep'); return gd.layout && (gd.layout.shapes || []).some(s => s.name === 'window'); }",
            timeout=RENDER_TIMEOUT_MS)
        assert pg.errors == []
    finally:
        pg.close()


def test_runup_peaks_equal_api_and_busy_is_retried(browser, live_server):
    pg = Page(browser, live_server, accept_downloads=True)
    calls = []

    def handle(route):
        calls.append(route.request.post_data)
        if len(calls) == 1:  # the first answer: busy
            route.fulfill(status=503, headers={"Retry-After": "1", "content-type": "application/json"},
                          body=json.dumps({"message": "the server is busy with other computations; retry shortly", "detail": []}))
        else:
            route.continue_()

    try:
        pg.page.route("**/api/runup", handle)
        open_tab(pg, "runup")
        pg.page.click("#runup-csv-peaks")  # nothing run yet: it says why
        assert "run first" in tool_message(pg, "#runup-csv-peaks")
        pg.page.click("#ru-run")
        assert "busy" in pg.page.get_attribute("#runup-progress", "class")  # the spinner while waiting
        pg.page.wait_for_function("() => window.flipflow.S.runup", timeout=RENDER_TIMEOUT_MS * 2)
        assert len(calls) == 2 and json.loads(calls[0]) == json.loads(calls[1])
        body = json.loads(calls[1])
        assert {k: body[k] for k in RUNUP_DEFAULT} == RUNUP_DEFAULT
        ru = api(live_server, "/api/runup", RUNUP_DEFAULT)
        cells = pg.page.eval_on_selector_all("#runup-peaks td[data-q]", "els => els.map(e => [e.dataset.dof || '', e.dataset.q, Number(e.dataset.raw)])")
        shown = {(d, q): v for d, q, v in cells}
        for dof in DOFS:
            assert close(shown[(dof, "peak")], ru["peak_amplitude"][dof], rel=1e-9), dof
            assert close(shown[(dof, "speed")], ru["peak_speed_rpm"][dof], rel=1e-9), dof
        assert close(shown[("", "peak_force")], ru["peak_transmitted_vertical_N"], rel=1e-9)
        x1 = pg.trace("plot-runup", "runup-x1")
        speed = pg.trace("plot-runup", "runup-speed")
        assert len(x1["x"]) == len(ru["t_s"]) == 2000
        assert all(close(a, b, rel=1e-9) for a, b in zip(x1["y"], ru["series"]["x1_mm"]))
        assert all(close(a, b / 60, rel=1e-12) for a, b in zip(speed["y"], ru["speed_rpm"]))  # Hz by default
        assert not pg.page.is_visible("#runup-stale")
        pg.page.click("#unit-len button[data-v=um]")
        pg.page.click("#unit-freq button[data-v=rpm]")
        _, tables = download_tables(pg, "#runup-csv-peaks")
        (head, rows), = tables.values()
        assert head == ["DOF", "unit", "max |q|", "at speed [rpm]"]
        peaks = {r[0]: r for r in rows}
        for dof in DOFS:
            factor = 1 if dof == "phi" else 1000
            assert peaks[dof][1] == ("rad" if dof == "phi" else "µm")
            assert close(float(peaks[dof][2]), factor * ru["peak_amplitude"][dof], rel=EXPORT_REL), dof
            assert close(float(peaks[dof][3]), ru["peak_speed_rpm"][dof], rel=EXPORT_REL), dof
        # a changed input marks the result stale until it is run again
        pg.page.select_option("#ru-direction", "down")
        assert pg.page.is_visible("#runup-stale")
        assert pg.errors == [] or all("503" in e for e in pg.errors)  # the browser logs the refused first request
    finally:
        pg.close()


def test_spring_designer_apply_sets_k2_and_resolves(browser, live_server):
    pg = Page(browser, live_server, accept_downloads=True)
    try:
        open_tab(pg, "springs")
        # the designer starts from the scenario's springs: the count and length a that reproduce its k2x
        k2x = pg.params()[1]["k2x_N_per_m"]
        sp = api(live_server, "/api/springs", {**SPRINGS_DEFAULT, "match_k2x_N_per_m": k2x})
        count, a_mm = sp["count"], sp["a_mm"]
        pg.page.wait_for_function("(n) => window.flipflow.S.springs && window.flipflow.S.springs.body.count === n"
                                  " && !document.getElementById('springs-apply').disabled", arg=count, timeout=RENDER_TIMEOUT_MS)
        cells = pg.page.eval_on_selector_all("#springs-table td[data-key]", "els => els.map(e => [e.dataset.key, e.dataset.q || 'value', Number(e.dataset.raw)])")
        shown = {(k, q): v for k, q, v in cells}
        for k in ("E_MPa", "G_MPa", "shape_coefficient_q", "area_ratio_phi", "compression_factor_K", "kx_one_kN_per_m",
                  "ky_one_kN_per_m", "ratio_ky_over_kx", "count", "k2x_N_per_m", "k2y_N_per_m"):
            assert close(shown[(k, "value")], sp[k]), k
        assert shown[("kx_one_kN_per_m", "paper")] == 296.68
        assert shown[("ky_one_kN_per_m", "paper")] == 2529.2
        assert shown[("ratio_ky_over_kx", "paper")] == 8.525
        _, tables = download_tables(pg, "#springs-csv")
        (head, rows), = tables.values()
        assert head == ["quantity", "eqs 1–9", "unit", "paper prints", "scenario now"]
        by = {r[0]: r for r in rows}
        assert by["Kx, one spring, shear (eq 4)"][2] == "kN/m" and close(float(by["Kx, one spring, shear (eq 4)"][1]), sp["kx_one_kN_per_m"], rel=EXPORT_REL)
        assert float(by["Kx, one spring, shear (eq 4)"][3]) == 296.68
        assert close(float(by["k2y = n·Ky"][1]), sp["k2y_N_per_m"], rel=EXPORT_REL)
        before = pg.headline()
        assert not pg.page.is_checked("#sp-pick-k2y")  # k2y is calibrated: not replaced unless ticked
        pg.page.check("#sp-pick-k2y")
        asked: list[str] = []
        pg.page.once("dialog", lambda d: (asked.append(d.message), d.accept()))
        seq = pg.render_seq()
        pg.page.click("#springs-apply")
        assert asked and "calibrated k2y_N_per_m" in asked[0]  # asked before replacing it
        pg.wait_render(seq)
        pg.wait_current()
        _, params = pg.params()
        assert params["k2x_N_per_m"] == sp["k2x_N_per_m"] and params["k2y_N_per_m"] == sp["k2y_N_per_m"]
        for f in ("k2x_N_per_m", "k2y_N_per_m"):
            assert pg.page.inner_text(f".field[data-field={f}] .badge") == "user"
        sol = api(live_server, "/api/solve", {"params": {"k2x_N_per_m": sp["k2x_N_per_m"], "k2y_N_per_m": sp["k2y_N_per_m"]}})
        after = pg.headline()
        assert after != before
        for dof in DOFS:
            assert close(after[("current", "with_impact", dof, "amplitude")][0], sol["with_impact"][dof][key_of(dof, "amplitude")])
        assert pg.page.is_disabled("#springs-apply")
        # Shore hardness instead of E, G; and h of the designer for the strain check
        pg.page.select_option("#sp-material", "shore")
        set_input(pg, "#sp-hs", "55")
        set_input(pg, "#sp-h", "50")
        sp55 = api(live_server, "/api/springs", {"a_mm": a_mm, "b_mm": 80, "h_mm": 50, "count": count, "shore_hs": 55})
        pg.page.wait_for_function("(e) => Math.abs(Number(document.querySelector('#springs-table td[data-key=E_MPa]').dataset.raw) - e) < 1e-9 * e",
                                  arg=sp55["E_MPa"], timeout=RENDER_TIMEOUT_MS)
        seq = pg.render_seq()
        pg.page.check("#sp-use-h")
        pg.wait_render(seq)
        pg.wait_current()
        limits = pg.page.evaluate("() => window.flipflow.S.res.design_checks.limits")
        assert limits["rubber_height_m"] == 0.05
        want = api(live_server, "/api/solve", {"params": {"k2x_N_per_m": sp["k2x_N_per_m"], "k2y_N_per_m": sp["k2y_N_per_m"]},
                                               "checks": {**CHECKS_DEFAULT, "rubber_height_m": 0.05}})["design_checks"]
        open_tab(pg, "checks")  # hidden tabs are drawn when shown
        assert close(indicators(pg)["shear"][0], want["spring_strain"]["shear"])
        assert pg.page.is_checked("#chk-use-h") and pg.page.is_disabled("#chk-h")
        assert pg.page.input_value("#chk-h") == "50"
        assert pg.errors == []
    finally:
        pg.close()


def test_share_link_restores_the_checks_inputs_and_tab(browser, live_server):
    pg = Page(browser, live_server)
    try:
        open_tab(pg, "window")
        set_input(pg, "#win-fmin", "6")
        set_input(pg, "#win-rel", "4.5")
        pg.page.click("#win-run")
        pg.page.wait_for_function("() => window.flipflow.S.window", timeout=RENDER_TIMEOUT_MS)
        open_tab(pg, "runup")
        pg.page.select_option("#ru-direction", "down")
        set_input(pg, "#ru-ramp", "5")
        open_tab(pg, "springs")
        set_input(pg, "#sp-count", "10")
        open_tab(pg, "checks")
        for sel, v in (("#chk-margin", "7"), ("#chk-h", "35"), ("#chk-shear", "0.4"), ("#chk-comp", "0.2")):
            seq = pg.render_seq()
            set_input(pg, sel, v)
            pg.wait_render(seq)
        pg.wait_current()
        pg.page.click("#unit-len button[data-v=um]")
        view_a = pg.page.evaluate("() => window.flipflow.S.state.view")
        assert view_a["checks"] == {"resonance_margin": 0.07, "rubber_height_m": 0.035, "allowed_shear_strain": 0.4,
                                    "allowed_compression_strain": 0.2, "use_spring_h": False}
        assert view_a["window"]["f_min_hz"] == 6 and view_a["window"]["relative_amplitude_max_mm"] == 4.5 and view_a["window"]["ran"]
        limits_a = pg.page.evaluate("() => window.flipflow.S.res.design_checks.limits")
        pg.page.click("#share-btn")
        pg.page.wait_for_function("() => document.getElementById('share-link').value.includes('/s/')")
        link = pg.page.input_value("#share-link")
        assert pg.errors == []
    finally:
        pg.close()

    fresh = Page(browser, live_server, path=link.removeprefix(live_server))
    try:
        view_b = fresh.page.evaluate("() => window.flipflow.S.state.view")
        for k in ("checks", "window", "runup", "springs", "units", "tab"):
            assert view_b[k] == view_a[k], k
        assert "on" in fresh.page.get_attribute(".tabs button[data-tab=checks]", "class")
        assert fresh.page.is_visible("#resonance-table")
        assert fresh.page.input_value("#chk-margin") == "7"
        assert fresh.page.input_value("#chk-h") == "35"
        assert fresh.page.input_value("#chk-shear") == "0.4"
        assert fresh.page.input_value("#chk-comp") == "0.2"
        assert fresh.page.evaluate("() => window.flipflow.S.res.design_checks.limits") == limits_a
        assert fresh.page.input_value("#ru-direction") == "down" and fresh.page.input_value("#ru-ramp") == "5"
        assert fresh.page.input_value("#sp-count") == "10"
        # the window inputs in the display unit (µm, 0-peak), and the window recomputed as it was computed
        assert fresh.page.input_value("#win-rel") == "4500"
        assert fresh.page.input_value("#win-fmin") == "6"
        fresh.page.wait_for_function("() => window.flipflow.S.window && window.flipflow.S.window.body.f_min_hz === 6",
                                     timeout=RENDER_TIMEOUT_MS)
        assert fresh.errors == []
    finally:
        fresh.close()


def kpi_row(pg: Page) -> dict[str, tuple[str, float]]:
    cells = pg.page.eval_on_selector_all("#kpi-row .kpi", "els => els.map(e => [e.dataset.kpi, e.dataset.status, Number(e.dataset.value)])")
    return {k: (status, value) for k, status, value in cells}


def shown_kpi(k: dict, name: str) -> float:
    """a key figure as the row shows it: ratios in %, the rest in the API's unit (mm, g, -), 4 significant digits"""
    factor = 100 if k["unit"] == "-" and name != "machine_index" else 1
    return float(f"{k['value'] * factor:.4g}")


def test_kpi_row_equals_the_solve_and_follows_its_bands(browser, live_server):
    pg = Page(browser, live_server)
    try:
        kpis = api(live_server, "/api/solve", {})["design_checks"]["kpis"]
        row = kpi_row(pg)
        names = [k["name"] for k in api(live_server, "/api/schema")["kpis"]]
        assert list(row) == names
        for name in names:
            assert row[name] == (kpis[name]["status"], shown_kpi(kpis[name], name)), name
        assert row["resonance_margin"][0] == "fail" and row["machine_index"][0] == "pass"
        assert pg.page.locator("#kpi-row").bounding_box()["y"] < 300  # on the first screen
        # a wider band for the foundation force: the server's status follows it, the band is part of the state
        box = "#kpi-row .kpi[data-kpi=foundation_force]"
        pg.page.click(f"{box} summary")
        seq = pg.render_seq()
        for end, value in ((1, "100"),):
            field = pg.page.locator(f"{box} input[data-band=pass][data-end='{end}']")
            field.fill(value)
            field.dispatch_event("change")
        pg.wait_render(seq)
        pg.wait_current()
        assert kpi_row(pg)["foundation_force"][0] == "pass"
        # the verdict row edits the design targets (SI): the Targets panel and every tab read the same band
        targets = pg.page.evaluate("() => window.flipflow.S.state.view.targets")
        assert targets["foundation_force_ratio"]["pass"] == [None, 1]
        want = api(live_server, "/api/solve", {"targets": targets})["design_checks"]["kpis"]["foundation_force"]
        assert want["status"] == "pass"
        assert pg.page.input_value("#targets-table tr[data-target=foundation_force_ratio] input[data-band=pass][data-end='1']") == "1"
        pg.page.wait_for_function("() => location.hash.includes('targets')")
        # the paper-printed preset: y2 at the operating speed fails the resonance margin
        seq = pg.render_seq()
        pg.page.select_option("#preset-select", "paper-printed")
        pg.wait_render(seq)
        pg.wait_current()
        printed = api(live_server, "/api/solve", {"preset": "paper-printed", "targets": targets})["design_checks"]["kpis"]
        row = kpi_row(pg)
        assert row["resonance_margin"] == ("fail", shown_kpi(printed["resonance_margin"], "resonance_margin"))
        assert printed["resonance_margin"]["dominant_dof"] == "y2"
        assert pg.errors == []
    finally:
        pg.close()


def campbell_crossings(pg: Page) -> dict:
    return pg.page.evaluate("() => { const t = document.getElementById('plot-campbell').data.find(t => t.name === 'crossings');"
                            " return {x: Array.from(t.x), y: Array.from(t.y), text: Array.from(t.text)}; }")


def test_campbell_crossings_sit_at_60_fn_over_k(browser, live_server):
    pg = Page(browser, live_server, accept_downloads=True)
    try:
        open_tab(pg, "campbell")
        pg.page.wait_for_function("() => (document.getElementById('plot-campbell').data || []).some(t => t.name === 'crossings')",
                                  timeout=RENDER_TIMEOUT_MS)
        sol = api(live_server, "/api/solve", {})
        n = sol["params"]["speed_rpm"]
        want = sorted((i + 1, k, 60 * f / k) for i, f in enumerate(sol["natural_frequencies_hz"]) for k in (1, 2, 3) if 60 * f / k <= 2 * n)
        rows = pg.page.eval_on_selector_all("#campbell-table tbody tr", """rows => rows.map(r => [Number(r.dataset.mode), Number(r.dataset.k),
            Number(r.querySelector('td[data-q=rpm]').dataset.raw), Number(r.querySelector('td[data-q=distance]').dataset.raw)])""")
        got = sorted((m, k, rpm) for m, k, rpm, _ in rows)
        assert [(m, k) for m, k, _ in got] == [(m, k) for m, k, _ in want]
        assert all(close(a[2], b[2], rel=1e-12) for a, b in zip(got, want))
        for m, k, rpm, d in rows:
            assert close(d, (rpm - n) / n)
        # the plotted crossings, in Hz of the shaft by default and in rpm with the toggle
        pts = campbell_crossings(pg)
        assert sorted(pts["x"]) == pytest.approx(sorted(rpm / 60 for _, _, rpm in want), rel=1e-12)
        # the figure is the "campbell" spec, drawn as the Python builder draws it from the same block
        py = figure_dict("campbell", {"campbell": sol["design_checks"]["campbell"]}, title=False)
        assert pg.page.evaluate("() => document.getElementById('plot-campbell').data.map(t => t.name)") == \
            [t["name"] for t in py["data"]]
        pg.page.click("#unit-freq button[data-v=rpm]")
        pg.page.wait_for_function("() => document.getElementById('plot-campbell').layout.xaxis.title.text.includes('rpm')")
        pts = campbell_crossings(pg)
        assert sorted(pts["x"]) == pytest.approx(sorted(rpm for _, _, rpm in want), rel=1e-12)
        # the closest crossing is the phi mode at 1x, inside the margin
        assert rows[0][:2] == [4, 1] and pg.page.locator("#campbell-table tbody tr").first.get_attribute("class") == "flagged"
        # the table CSV: the crossings as listed, f_n in the unit shown
        _, tables = download_tables(pg, "#campbell-csv-table")
        (head, body), = tables.values()
        assert head == ["mode", "dominant DOF", "natural frequency f_n [rpm]", "harmonic k", "crossing n [rpm]", "from the operating speed [%]"]
        assert [(int(r[0]), int(r[3])) for r in body] == [(m, k) for m, k, _, _ in rows]
        for r, (m, k, rpm, d) in zip(body, rows, strict=True):
            assert close(float(r[4]), rpm, rel=EXPORT_REL) and close(float(r[2]), k * rpm, rel=EXPORT_REL)
            assert close(float(r[5]), 100 * d, rel=EXPORT_REL, abs_=1e-9)
        assert pg.errors == []
    finally:
        pg.close()


def test_spring_designer_flags_a_mismatch_and_previews_the_margin(browser, live_server):
    pg = Page(browser, live_server)
    try:
        open_tab(pg, "springs")
        pg.page.wait_for_function("() => window.flipflow.S.springs && window.flipflow.S.state.view.springs.count > 1",
                                  timeout=RENDER_TIMEOUT_MS)  # the designer's start from the scenario has answered
        set_input(pg, "#sp-count", "12")
        set_input(pg, "#sp-a", "240")
        pg.page.wait_for_function("() => document.getElementById('springs-preview').dataset.margin !== undefined"
                                  " && window.flipflow.S.springs && window.flipflow.S.springs.body.count === 12"
                                  " && window.flipflow.S.springs.body.a_mm === 240", timeout=RENDER_TIMEOUT_MS)
        sp = api(live_server, "/api/springs", {**SPRINGS_DEFAULT, "count": 12})
        _, params = pg.params()
        off = [k for k in ("k2x_N_per_m", "k2y_N_per_m") if abs(sp[k] / params[k] - 1) > 0.2]
        assert off == ["k2y_N_per_m"]  # 2.8e7 against the calibrated 3.05e8
        box = "#springs-preview"
        assert pg.page.get_attribute(box, "data-mismatch") == ",".join(off)
        assert "k₂y" in pg.page.inner_text(box) and "−91 %" in pg.page.inner_text(box).replace("-", "−")
        want = api(live_server, "/api/solve", {"params": {"k2x_N_per_m": sp["k2x_N_per_m"], "k2y_N_per_m": sp["k2y_N_per_m"]}})
        m = want["design_checks"]["kpis"]["resonance_margin"]
        assert close(float(pg.page.get_attribute(box, "data-margin")), m["value"])
        assert pg.page.get_attribute(box, "data-verdict") == m["status"] == "fail"
        assert pg.params()[1] == params  # nothing applied yet
        assert pg.errors == []
    finally:
        pg.close()


def test_an_invalid_tab_input_says_why_and_disables_its_run(browser, live_server):
    pg = Page(browser, live_server)
    try:
        schema = api(live_server, "/api/schema")["requests"]
        open_tab(pg, "window")
        set_input(pg, "#win-amax", "6")  # given (empty: from the design targets)
        set_input(pg, "#win-amin", "7")  # above "to" (6 mm)
        assert pg.page.is_disabled("#win-run") and pg.page.is_disabled("#window-use")
        assert "must not be below" in pg.page.inner_text("label:has(#win-amax) .in-err")
        set_input(pg, "#win-amin", "2")
        assert pg.page.is_enabled("#win-run") and pg.page.locator("label:has(#win-amax) .in-err").count() == 0
        open_tab(pg, "sweep")
        set_input(pg, "#sweep-n", "100000")
        assert pg.page.is_disabled("#sweep-run")
        assert f"{schema['sweep']['n_points']['max']:g}" in pg.page.inner_text("label:has(#sweep-n) .in-err")
        open_tab(pg, "runup")
        set_input(pg, "#ru-ramp", "1000")
        assert pg.page.is_disabled("#ru-run") and "30" in pg.page.inner_text("label:has(#ru-ramp) .in-err")
        open_tab(pg, "transient")
        set_input(pg, "#time-duration", "1000")
        assert pg.page.is_disabled("#time-run") and "60" in pg.page.inner_text("label:has(#time-duration) .in-err")
        open_tab(pg, "springs")
        pg.page.wait_for_function("() => window.flipflow.S.springs", timeout=RENDER_TIMEOUT_MS)
        set_input(pg, "#sp-h", "-4")
        assert pg.page.is_disabled("#springs-apply") and "1" in pg.page.inner_text("label:has(#sp-h) .in-err")
        assert pg.errors == []
    finally:
        pg.close()
