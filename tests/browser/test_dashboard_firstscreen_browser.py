"""The dashboard's first screen, through Debian's chromium against the real server: at 1280×800 the
verdict row and the first plot of the shown tab are visible without scrolling, no verdict text is cut,
the tabs are one row of five groups that work from first paint, and the page settles after load.
"""

from __future__ import annotations

import pytest

from tests.browser.test_dashboard_browser import RENDER_TIMEOUT_MS, Page

pytestmark = pytest.mark.browser

FIRST_PLOT_TOP_PX = 680
GROUPS = ["analyse", "check", "design", "measure", "3d"]

# every element of the verdict cards whose text is cut (wider or taller than its box, or ellipsised)
CLIPPED_JS = """() => [...document.querySelectorAll('#kpi-row .kpi, #kpi-row .kpi *')].filter((e) => {
  const cs = getComputedStyle(e);
  if (cs.display === 'none' || e.closest('details:not([open]) > div')) return false;
  return e.scrollWidth > e.clientWidth + 1 || e.scrollHeight > e.clientHeight + 1 || cs.textOverflow === 'ellipsis';
}).map((e) => e.className + ': ' + e.textContent)"""

LAYOUT_JS = """() => {
  const box = (e) => e.getBoundingClientRect();
  const panel = document.querySelector('.tab-panel:not([hidden])');
  const nav = document.querySelector('.tabs');
  const tops = [...nav.querySelectorAll('button[data-tab]')].map((b) => Math.round(box(b).top));
  const bar = [...document.querySelectorAll('.topbar > *')].filter((e) => box(e).width > 0);
  return { kpiBottom: box(document.getElementById('kpi-row')).bottom, plotTop: box(panel.querySelector('.plot')).top,
           tabTops: [...new Set(tops)], navOverflow: nav.scrollWidth - nav.clientWidth,
           barRows: new Set(bar.map((e) => Math.round(box(e).top + box(e).height / 2))).size,
           groups: [...nav.querySelectorAll('.tab-group')].map((g) => g.dataset.group),
           kpis: document.querySelectorAll('[data-kpi]').length, statuses: document.querySelectorAll('[data-status]').length };
}"""


def sized_page(browser, base: str, width: int, height: int) -> Page:
    return Page(browser, base, viewport=(width, height))


@pytest.mark.parametrize("width, height", [(1280, 800), (1600, 1000)])
def test_the_first_screen_shows_the_verdicts_and_the_first_plot(browser, live_server, width, height):
    pg = sized_page(browser, live_server, width, height)
    try:
        pg.page.wait_for_function("() => document.getElementById('plot-period').data", timeout=RENDER_TIMEOUT_MS)
        got = pg.page.evaluate(LAYOUT_JS)
        assert got["plotTop"] <= FIRST_PLOT_TOP_PX and got["kpiBottom"] <= got["plotTop"], got
        assert pg.page.evaluate("() => document.querySelector('.main').scrollTop") == 0
        assert len(got["tabTops"]) == 1 and got["navOverflow"] <= 0, got  # one row, nothing scrolled out
        assert got["barRows"] == 1, got  # the top bar's controls on one line (Share did not wrap)
        assert got["groups"] == GROUPS
        assert pg.page.evaluate(CLIPPED_JS) == []
        assert got["kpis"] == got["statuses"] == 6
        assert pg.errors == []
    finally:
        pg.close()


def test_only_the_verdict_cards_carry_data_kpi_and_data_status(browser, live_server):
    pg = Page(browser, live_server)
    try:
        pg.page.click("#pin-a")
        pg.page.wait_for_selector("#compare-panel:not([hidden])")
        for tab in ("checks", "springs", "space", "calibrate", "steady"):
            pg.page.click(f".tabs button[data-tab={tab}]")
            pg.page.wait_for_selector(f".tab-panel[data-tab={tab}]:not([hidden])")
        pg.set_number("gamma_deg", "20")
        pg.wait_current()
        assert pg.page.eval_on_selector_all("[data-kpi]", "els => els.map(e => e.closest('#kpi-row') ? 1 : 0)") == [1] * 6
        assert pg.page.eval_on_selector_all("[data-status]", "els => els.map(e => e.closest('#kpi-row') ? 1 : 0)") == [1] * 6
        assert pg.errors == []
    finally:
        pg.close()


def test_a_tab_clicked_before_the_modules_run_is_shown(browser, live_server):
    """main.js is held back until the click is made: the click must not be lost"""
    ctx = browser.new_context(viewport={"width": 1280, "height": 800})
    page = ctx.new_page()
    held = []
    page.route("**/static/js/main.js", lambda route: held.append(route))
    try:
        page.goto(live_server + "/", wait_until="commit")  # the module script holds DOMContentLoaded back
        page.click(".tabs button[data-tab=sweep]")
        assert page.locator(".tab-panel[data-tab=sweep]").is_visible()
        assert page.evaluate("() => window.flipflow === undefined")  # the modules have not run
        page.wait_for_function("() => document.readyState === 'interactive' || document.readyState === 'loading'")
        for _ in range(200):  # each call lets Playwright run the route handler
            if held:
                break
            page.evaluate("() => 1")
        assert held, "main.js was not requested"
        held[0].continue_()
        page.wait_for_function("() => window.flipflow && window.flipflow.ready", timeout=RENDER_TIMEOUT_MS)
        assert page.evaluate("() => window.flipflow.S.state.view.tab") == "sweep"
        assert page.locator(".tab-panel[data-tab=sweep]").is_visible()
        assert "on" in page.get_attribute(".tabs button[data-tab=sweep]", "class")
        page.wait_for_function("() => document.getElementById('plot-sweep').data", timeout=RENDER_TIMEOUT_MS)
        assert "v.tab=sweep" in page.evaluate("() => location.hash")
    finally:
        ctx.close()


# counts the page's timers, streams and requests that stay open
WATCH_JS = """(() => {
  const w = window.__watch = { intervals: new Set(), sockets: 0, fetches: 0 };
  const si = window.setInterval, ci = window.clearInterval;
  window.setInterval = (...a) => { const id = si(...a); w.intervals.add(id); return id; };
  window.clearInterval = (id) => { w.intervals.delete(id); ci(id); };
  const f = window.fetch;
  window.fetch = (...a) => { w.fetches++; return f(...a).then((r) => r, (e) => { throw e; }).finally(() => { w.fetches--; }); };
  const ES = window.EventSource;
  if (ES) window.EventSource = function (...a) { w.sockets++; return new ES(...a); };
})();"""


def test_the_page_settles_after_load(browser, live_server):
    ctx = browser.new_context(viewport={"width": 1280, "height": 800})
    ctx.add_init_script(WATCH_JS)
    page = ctx.new_page()
    try:
        page.goto(live_server + "/")
        page.wait_for_function("() => window.flipflow && window.flipflow.ready", timeout=RENDER_TIMEOUT_MS)
        page.wait_for_function("() => { const S = window.flipflow.S; return S.sweep && S.sweep.complete && S.time && S.time.complete; }",
                               timeout=RENDER_TIMEOUT_MS)
        page.wait_for_function("() => window.__watch.fetches === 0", timeout=RENDER_TIMEOUT_MS)
        watch = page.evaluate("() => ({intervals: window.__watch.intervals.size, sockets: window.__watch.sockets})")
        assert watch == {"intervals": 0, "sockets": 0}  # nothing polls, no stream stays open
    finally:
        ctx.close()


# the rectangles of a plot's elements matching `sel`
RECTS_JS = """([id, sel]) => [...document.querySelectorAll(`#${id} ${sel}`)].map((e) => { const b = e.getBoundingClientRect();
  return {text: e.textContent, l: b.left, r: b.right, t: b.top, b: b.bottom}; })"""


def overlap(a: dict, b: dict) -> bool:
    return a["l"] < b["r"] and b["l"] < a["r"] and a["t"] < b["b"] and b["t"] < a["b"]


def test_micrometre_ticks_are_plain_numbers_and_fig9_titles_sit_inside_their_panels(browser, live_server):
    pg = Page(browser, live_server)
    try:
        seq = pg.render_seq()
        pg.page.click("#unit-len button[data-v=um]")
        pg.page.wait_for_function("() => document.querySelector('#plot-period').layout.yaxis.title.text.includes('µm')",
                                  timeout=RENDER_TIMEOUT_MS)
        ticks = [t["text"] for t in pg.page.evaluate(RECTS_JS, ["plot-period", ".ytick text"])]
        assert ticks and not any(t.rstrip().endswith("k") for t in ticks), ticks  # 15,000 µm, not 15k
        assert any(len(t.replace("−", "").replace(",", "")) >= 5 for t in ticks), ticks  # thousands of µm shown in full
        titles = pg.page.evaluate(RECTS_JS, ["plot-force", ".annotation"])
        labels = pg.page.evaluate(RECTS_JS, ["plot-force", ".xtick text"])
        assert len([t for t in titles if t["text"].startswith("(")]) == 3
        assert [(t["text"], x["text"]) for t in titles for x in labels if overlap(t, x)] == []
        assert seq <= pg.render_seq() and pg.errors == []
    finally:
        pg.close()
