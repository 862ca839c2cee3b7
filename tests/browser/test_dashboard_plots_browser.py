"""The dashboard's plots at the first-screen size (1280×800): labels that do not overlap, tables that fit
their cards, one unit for an axis and its table, PNG exports that carry their title and context."""

from __future__ import annotations

import pytest

from tests.browser.test_dashboard_browser import RENDER_TIMEOUT_MS, Page, api, close
from tests.browser.test_dashboard_checks_browser import open_tab

sync_api = pytest.importorskip("playwright.sync_api")

pytestmark = pytest.mark.browser

SMALL = {"width": 1280, "height": 800}

# the bounding boxes of the text labels of the Campbell diagram's crossings (Plotly draws them as <text>)
LABEL_BOXES = """() => Array.from(document.querySelectorAll('#plot-campbell .scatterlayer .trace text'))
  .filter(t => t.textContent.trim()).map(t => { const b = t.getBoundingClientRect();
    return {text: t.textContent, left: b.left, right: b.right, top: b.top, bottom: b.bottom}; })"""


def overlapping(boxes: list[dict]) -> list[tuple[str, str]]:
    return [(a["text"], b["text"]) for i, a in enumerate(boxes) for b in boxes[i + 1:]
            if a["left"] < b["right"] and b["left"] < a["right"] and a["top"] < b["bottom"] and b["top"] < a["bottom"]]


def small_page(browser, base: str, path: str = "/") -> Page:
    pg = Page(browser, base, path, accept_downloads=True)
    pg.page.set_viewport_size(SMALL)
    return pg


def open_campbell(pg: Page) -> None:
    open_tab(pg, "campbell")
    pg.page.wait_for_function("() => (document.getElementById('plot-campbell').data || []).some(t => t.name === 'crossings')",
                              timeout=RENDER_TIMEOUT_MS)


def test_campbell_labels_do_not_overlap_and_the_table_fits_its_card(browser, live_server):
    pg = small_page(browser, live_server)
    try:
        open_campbell(pg)
        crossings = api(live_server, "/api/solve", {})["design_checks"]["campbell"]["crossings"]
        boxes = pg.page.evaluate(LABEL_BOXES)
        shown = sorted(c["label"] for c in crossings if c["labelled"])
        assert sorted(b["text"] for b in boxes) == shown and len(shown) >= 4
        assert overlapping(boxes) == []
        # the nearest crossing to the operating speed always carries its label; every one keeps a hover text
        nearest = min(crossings, key=lambda c: abs(c["relative_distance"]))
        assert nearest["labelled"]
        hover = pg.page.evaluate("() => document.getElementById('plot-campbell').data.find(t => t.name === 'crossings').customdata")
        assert hover == [c["label"] for c in crossings]
        # the labels stay inside the plot area
        area = pg.page.evaluate("() => { const b = document.querySelector('#plot-campbell .nsewdrag')"
                                ".getBoundingClientRect(); return {left: b.left, right: b.right}; }")
        assert all(b["left"] >= area["left"] - 1 for b in boxes), (boxes, area)
        # the crossings table is not cut: it fits its column and its card
        fit = pg.page.evaluate("""() => { const t = document.getElementById('campbell-table');
            return {table: t.scrollWidth, column: t.parentElement.clientWidth, card: t.closest('.card').clientWidth}; }""")
        assert fit["table"] <= fit["column"] <= fit["card"], fit
        assert pg.errors == []
    finally:
        pg.close()


def test_the_crossings_table_uses_the_axis_unit(browser, live_server):
    pg = small_page(browser, live_server)
    try:
        open_campbell(pg)
        sol = api(live_server, "/api/solve", {})
        by_key = {(c["mode"], c["harmonic"]): c for c in sol["design_checks"]["campbell"]["crossings"]}

        def shown() -> tuple[str, list[tuple[int, int, float]]]:
            head = pg.page.inner_text("#campbell-table thead th:nth-child(5)")
            rows = pg.page.eval_on_selector_all("#campbell-table tbody tr", """rows => rows.map(r =>
                [Number(r.dataset.mode), Number(r.dataset.k), Number(r.querySelector('td[data-q=rpm]').textContent)])""")
            return head, rows

        head, rows = shown()  # Hz, the default: the axis reads speed n/60 [Hz]
        assert "[Hz]" in head and "Hz" in pg.page.evaluate("() => document.getElementById('plot-campbell').layout.xaxis.title.text")
        assert all(close(v, by_key[(m, k)]["speed_hz"], rel=1e-3) for m, k, v in rows)
        pg.page.click("#unit-freq button[data-v=rpm]")
        pg.page.wait_for_function("() => document.querySelector('#campbell-table thead th:nth-child(5)').textContent.includes('rpm')")
        head, rows = shown()
        assert all(close(v, by_key[(m, k)]["speed_rpm"], rel=1e-3) for m, k, v in rows)
        assert pg.errors == []
    finally:
        pg.close()


# wraps Plotly.downloadImage: the boxes of the exported figure's title, context lines and legend, in its div
CAPTURE_PNG = """() => { const original = window.Plotly.downloadImage;
  window.Plotly.downloadImage = (div, opts) => {
    const box = (el) => { if (!el) return null; const b = el.getBoundingClientRect(), d = div.getBoundingClientRect();
      return {left: b.left - d.left, right: b.right - d.left, top: b.top - d.top, bottom: b.bottom - d.top}; };
    const footer = Array.from(div.querySelectorAll('.annotation')).find(a => a.textContent.includes('link:'));
    window.__png = {width: opts.width, height: opts.height, title: div.layout.title.text,
      titleBox: box(div.querySelector('.gtitle')), footer: footer ? footer.textContent : '', footerBox: box(footer),
      legendBox: box(div.querySelector('.legend'))};
    return original(div, opts); }; }"""


def inside(box: dict, width: float, height: float) -> bool:
    return box["left"] >= 0 and box["top"] >= 0 and box["right"] <= width + 1 and box["bottom"] <= height + 1


LONG_LINK = ("/#preset=paper-calibrated&k1x_N_per_m=5000000&material_mass_kg=6500&v.springs.count=8&v.springs.a_mm=250"
             "&v.sweep.n_points=150&v.units.amp=pp")  # a context whose link is wider than the plot


def test_a_png_export_carries_the_card_title_and_the_context(browser, live_server):
    pg = small_page(browser, live_server, LONG_LINK)
    try:
        open_campbell(pg)
        pg.page.evaluate(CAPTURE_PNG)
        with pg.page.expect_download() as info:
            pg.page.click("button[data-png=plot-campbell]")
        assert info.value.suggested_filename.endswith(".png")
        png = pg.page.evaluate("() => window.__png")
        heading = pg.page.inner_text(".tab-panel[data-tab=campbell] .card-title")
        assert png["title"].replace("<br>", " ") == " ".join(heading.split())
        assert inside(png["titleBox"], png["width"], png["height"]), png  # not cut at the right or the top
        assert "link:" in png["footer"] and "preset: paper-calibrated" in png["footer"] and "k1x_N_per_m" in png["footer"]
        assert inside(png["footerBox"], png["width"], png["height"]), png
        assert png["legendBox"]["bottom"] <= png["footerBox"]["top"], png  # the legend sits above the context
        assert pg.errors == []
    finally:
        pg.close()


def sweep_x_range(pg: Page) -> list[float]:
    pg.page.wait_for_function("() => (document.getElementById('plot-sweep').data || []).some(t => t.x && t.x.length)",
                              timeout=4 * RENDER_TIMEOUT_MS)
    return pg.page.evaluate("() => document.getElementById('plot-sweep').layout.xaxis.range")


def test_the_default_sweep_range_follows_the_speed_and_an_old_link_keeps_its_range(browser, live_server):
    n_hz = api(live_server, "/api/solve", {})["operating_frequency_hz"]
    pg = small_page(browser, live_server)
    try:
        open_tab(pg, "sweep")
        assert sweep_x_range(pg) == pytest.approx([1.0, 3.3 * n_hz], rel=1e-9)
        box = pg.page.locator("#sweep-fmax")
        assert box.input_value() == "" and float(box.get_attribute("placeholder")) == pytest.approx(3.3 * n_hz, rel=1e-3)
        assert api(live_server, "/api/schema")["requests"]["sweep"]["f_max_hz"]["help"] in box.get_attribute("title")
        # a typed range is kept (and is in the share link); emptied, the box is the speed's default again
        box.fill("20")
        box.dispatch_event("change")
        pg.page.wait_for_function("() => location.hash.includes('v.sweep.f_max_hz=20')")
        pg.page.wait_for_function("() => document.getElementById('plot-sweep').layout.xaxis.range[1] === 20")
        box.fill("")
        box.dispatch_event("change")
        pg.page.wait_for_function("() => !location.hash.includes('f_max_hz')")
        assert pg.page.evaluate("() => window.flipflow.S.state.view.sweep.f_max_hz") is None
        assert pg.errors == []
    finally:
        pg.close()
    old = small_page(browser, live_server, "/#preset=paper-calibrated&v.tab=sweep&v.sweep.f_max_hz=30")
    try:
        assert sweep_x_range(old) == pytest.approx([1.0, 30.0])
        assert old.page.input_value("#sweep-fmax") == "30"
        assert old.errors == []
    finally:
        old.close()


STUDY_TIMEOUT_MS = 120_000
# the bounding boxes of the tornado's bars (Plotly's <path> of each bar point), per trace
BAR_BOXES = """(id) => Array.from(document.querySelectorAll(`#${id} .barlayer .trace`)).map(t =>
  Array.from(t.querySelectorAll('.point path')).map(p => { const b = p.getBoundingClientRect();
    return {left: b.left, right: b.right, top: b.top, bottom: b.bottom, text: ''}; }))"""


def test_tornado_bars_do_not_hide_each_other_and_a_negative_s1_is_called_noise(browser, live_server):
    pg = small_page(browser, live_server)
    try:
        page = pg.page
        open_tab(pg, "assistant")
        page.locator("#sob-n").fill("8")
        page.locator("#sob-n").dispatch_event("change")
        page.click("#sob-run")
        page.wait_for_selector("#assistant-panel[data-sob-status=done]", timeout=STUDY_TIMEOUT_MS)
        posted = page.evaluate("() => performance.getEntriesByType('resource').map(e => e.name)"
                               ".filter(n => /\\/api\\/studies\\/st[0-9a-f]+$/.test(n))")
        result = api(live_server, posted[-1].replace(live_server, ""))
        # a metric that a field's low and high values both raise (or both lower): its two bars share a side
        tornado = result["tornado"]["metrics"]
        same_side = [k for k, m in tornado.items() if any(b["low"] is not None and b["high"] is not None
                                                          and (b["low"] - m["base"]) * (b["high"] - m["base"]) > 0
                                                          for b in m["bars"].values())]
        assert same_side, "some metric moves the same way at both ends of a field"
        before = page.evaluate("() => document.getElementById('plot-tornado').layout.xaxis.title.text")
        if page.input_value("#sob-metric") != same_side[0]:
            page.select_option("#sob-metric", same_side[0])
            page.wait_for_function("(t) => document.getElementById('plot-tornado').layout.xaxis.title.text !== t", arg=before)
        low, high = page.evaluate(BAR_BOXES, "plot-tornado")
        drawn = [b for b in low + high if b["right"] - b["left"] > 0.5]
        assert len(drawn) >= 2 and overlapping(drawn) == []
        # a metric with a negative first-order estimate: the plot and the summary say it is noise
        metrics = result["sobol"]["metrics"]
        negative = [(k, f) for k, m in metrics.items() for f, v in m["S1"].items() if v is not None and v < 0]
        assert negative, "N = 8 gives negative S1 estimates on some metric"
        metric, field = negative[0]
        page.select_option("#sob-metric", metric)
        page.wait_for_function("() => document.getElementById('sob-summary').textContent.includes('sampling noise')")
        assert "≈ 0, sampling noise; raise N" in page.inner_text("#sob-summary")
        notes = page.evaluate("() => document.getElementById('plot-sobol').layout.annotations.map(a => a.text)")
        assert any("sampling noise; raise N" in n for n in notes)
        assert pg.errors == []
    finally:
        pg.close()


PLACEHOLDER = """(id) => { const l = document.getElementById(id).layout;
  const axes = Object.keys(l).filter(k => /^[xy]axis\\d*$/.test(k));
  return {hidden: axes.length > 0 && axes.every(k => l[k].visible === false),
          note: (l.annotations || []).filter(a => a.name === 'placeholder').map(a => a.text).join(' ')}; }"""


@pytest.mark.parametrize("tab, plot, button, word", [("window", "plot-window", "#win-run", "Compute"),
                                                      ("runup", "plot-runup", "#ru-run", "Run")])
def test_window_and_run_up_say_what_their_run_does_before_the_first_run(browser, live_server, tab, plot, button, word):
    pg = small_page(browser, live_server)
    try:
        open_tab(pg, tab)
        pg.page.wait_for_function("(id) => document.getElementById(id).layout !== undefined", arg=plot, timeout=RENDER_TIMEOUT_MS)
        before = pg.page.evaluate(PLACEHOLDER, plot)
        assert before["hidden"] and before["note"].startswith(word + " "), before  # no empty axes: what the button does
        pg.page.click(button)
        pg.page.wait_for_function("(id) => (document.getElementById(id).data || []).some(t => t.x && t.x.length)", arg=plot,
                                  timeout=6 * RENDER_TIMEOUT_MS)
        after = pg.page.evaluate(PLACEHOLDER, plot)
        assert not after["hidden"] and after["note"] == ""
        # in µm the ticks are plain numbers (15,000 µm, never 15k µm)
        pg.page.click("#unit-len button[data-v=um]")
        pg.page.wait_for_function("(id) => Object.values(document.getElementById(id).layout).some(a => a && a.title"
                                  " && String(a.title.text || '').includes('µm'))", arg=plot, timeout=RENDER_TIMEOUT_MS)
        ticks = pg.page.eval_on_selector_all(f"#{plot} .ytick text", "els => els.map(e => e.textContent)")
        assert ticks and not any(t.rstrip().endswith("k") for t in ticks), ticks
        assert pg.errors == []
    finally:
        pg.close()


# the boxes of a plot's axis titles and tick labels
AXIS_TEXT_BOXES = """(id) => [...document.querySelectorAll(`#${id} .g-xtitle text, #${id} .g-ytitle text,
  #${id} .xtick text, #${id} .ytick text`)].filter(t => t.textContent.trim()).map(t => { const b = t.getBoundingClientRect();
  return {text: t.textContent, title: !!t.closest('.g-xtitle, .g-ytitle'), left: b.left, right: b.right, top: b.top,
          bottom: b.bottom}; })"""


@pytest.mark.parametrize("plot", ["plot-traj", "plot-force", "plot-period"])
def test_axis_titles_clear_the_tick_labels_at_1280(browser, live_server, plot):
    pg = Page(browser, live_server, viewport=(SMALL["width"], SMALL["height"]))
    try:
        pg.page.wait_for_function(f"() => (document.getElementById('{plot}').data || []).length > 0",
                                  timeout=RENDER_TIMEOUT_MS)
        boxes = pg.page.evaluate(AXIS_TEXT_BOXES, plot)
        titles, ticks = [b for b in boxes if b["title"]], [b for b in boxes if not b["title"]]
        assert titles and ticks
        assert [(t["text"], k["text"]) for t in titles for k in ticks if overlapping([t, k])] == []
    finally:
        pg.close()
