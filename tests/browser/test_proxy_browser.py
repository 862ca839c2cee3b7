"""flipflow behind a real TLS reverse proxy under a path prefix, as a design office runs it.

Debian's nginx (configured with the README's `location /flipflow/` block, see tests/support/proxy.py) terminates
TLS with a self-signed certificate and strips /flipflow before the real server, started with
`--root-path /flipflow` and its 3D viewer on. Through https://127.0.0.1:PORT/flipflow/ only: the dashboard
and its 4.6 MB Plotly bundle, the API, an NDJSON stream line by line, a share link, the 3D view over
wss:// and the offline API docs, in chromium without console errors.
"""

from __future__ import annotations

import json

import httpx
import pytest

from tests.support.proxy import PREFIX, ReverseProxy
from tests.support.servers import RunningServer
from tests.browser.test_dashboard_browser import RENDER_TIMEOUT_MS
from tests.support.waiting import wait_until

pytestmark = [pytest.mark.browser, pytest.mark.proxy]

ROOT_PATH = PREFIX.rstrip("/")


@pytest.fixture(scope="module")
def proxied(tmp_path_factory):
    """(proxy base URL https://127.0.0.1:PORT/flipflow/, the server behind it)"""
    server = RunningServer(tmp_path_factory.mktemp("proxied-server"), {
        "FLIPFLOW_ROOT_PATH": ROOT_PATH, "FLIPFLOW_VIEWER_ENABLED": "true", "FLIPFLOW_VIEWER_PORT": "0",
        "FLIPFLOW_FORWARDED_ALLOW_IPS": "127.0.0.1"}).start()  # the deployment guide's: the proxy is trusted
    proxy = ReverseProxy(tmp_path_factory.mktemp("nginx"), server.port)
    try:
        proxy.start()
        yield proxy.base, server
    finally:
        proxy.stop()
        server.stop()


@pytest.fixture()
def client(proxied):
    with httpx.Client(base_url=proxied[0], verify=False, timeout=60) as c:  # the test's own certificate
        yield c


def test_pages_assets_and_api_pass_the_proxy(client, proxied):
    server = proxied[1]
    page = client.get("")
    assert page.status_code == 200 and "text/html" in page.headers["content-type"]
    plotly_direct = httpx.get(server.base + "/vendor/plotly.min.js", timeout=60)
    plotly_proxied = client.get("vendor/plotly.min.js")
    assert plotly_proxied.status_code == 200 and len(plotly_proxied.content) == len(plotly_direct.content) > 4_000_000
    solve = client.post("api/solve", json={"params": {"speed_rpm": 800}})
    assert solve.status_code == 200, solve.text
    assert solve.json() == httpx.post(server.base + "/api/solve", json={"params": {"speed_rpm": 800}}, timeout=60).json()
    assert client.get("healthz").status_code == 200


def test_an_ndjson_stream_arrives_line_by_line(client, proxied):
    with httpx.stream("POST", proxied[1].base + "/api/sweep", json={"n_points": 2}, timeout=60) as direct:
        assert direct.headers["x-accel-buffering"] == "no"  # nginx then never buffers it (and drops the header)
    lines = []
    with client.stream("POST", "api/sweep", json={"n_points": 40, "block": 5}) as r:
        assert r.status_code == 200
        for line in r.iter_lines():
            if line:
                lines.append(json.loads(line))
    assert len(lines) == 9  # one line per block of 5 frequencies, then the closing line
    assert sum(len(b.get("f_hz", [])) for b in lines[:-1]) == 40 and lines[-1]["done"]


def test_stream_lines_pass_while_the_work_goes_on(client):
    """A study's first progress line arrives while the study still runs (NDJSON streams carry
    X-Accel-Buffering: no beside the config's proxy_buffering off), then it is cancelled through the proxy."""
    started = client.post("api/studies", json={"kind": "monte_carlo", "monte_carlo": {
        "n": 20000, "fields": [{"field": "material_mass_kg", "low": 4000, "high": 8000}]}})
    assert started.status_code == 200, started.text
    sid = started.json()["id"]
    try:
        with client.stream("GET", f"api/studies/{sid}/stream") as r:
            first = json.loads(next(line for line in r.iter_lines() if line))
            assert client.get(f"api/studies/{sid}").json()["status"] == "running", first
    finally:
        assert client.post(f"api/studies/{sid}/cancel", headers={"X-Flipflow": "1"}).status_code == 200


def test_share_links_carry_the_prefix(client):
    saved = client.post("api/scenarios", json={"params": {"speed_rpm": 820}})
    assert saved.status_code in (200, 201), saved.text
    url = saved.json()["url"]
    assert url.startswith("/s/")  # root-relative as before: the page resolves it against its own base
    opened = client.get(url.lstrip("/"))
    assert opened.status_code == 200 and "text/html" in opened.headers["content-type"]


def open_page(browser, url: str):
    context = browser.new_context(ignore_https_errors=True, viewport={"width": 1500, "height": 950})
    page = context.new_page()
    errors: list[str] = []
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(url)
    return context, page, errors


def own_errors(errors: list[str]) -> list[str]:
    """the viewer frame logs its own WebGL notes under SwiftShader"""
    return [e for e in errors if "swiftshader" not in e.lower() and "webgl" not in e.lower()]


def connected_at_current_revision(scene: dict) -> bool:
    return len(scene["clients"]) == 1 and scene["clients"][0]["revision"] == scene["revision"]


def test_the_dashboard_3d_view_and_share_link_work_through_the_proxy(browser, proxied):
    base = proxied[0]
    context, page, errors = open_page(browser, base)
    try:
        page.wait_for_function("() => window.__lastRender && window.__lastRender.seq > 0", timeout=RENDER_TIMEOUT_MS)
        page.click(".tabs button[data-tab=viewer]")
        frame = page.frame_locator("#viewer-panel iframe")
        frame.locator("canvas").first.wait_for(timeout=30_000)
        src = page.get_attribute("#viewer-panel iframe", "src")
        assert page.evaluate("(s) => new URL(s, document.baseURI).href", src).startswith(base)
        token = page.get_attribute("#viewer-panel", "data-token")
        with httpx.Client(base_url=base, verify=False, timeout=30) as c:  # the client's wss:// session is live
            wait_until(lambda: connected_at_current_revision(c.get(f"api/viewer/scene/{token}").json()),
                       timeout=30, what="the 3D view's client to connect through the proxy")
        page.click("#share-btn")
        page.wait_for_function("() => document.getElementById('share-link').value.includes('/s/')",
                               timeout=RENDER_TIMEOUT_MS)
        link = page.input_value("#share-link")
        assert link.startswith(base + "s/"), link
        assert own_errors(errors) == []
    finally:
        context.close()
    context, page, errors = open_page(browser, link)
    try:
        page.wait_for_function("() => window.__lastRender && window.__lastRender.seq > 0", timeout=RENDER_TIMEOUT_MS)
        assert own_errors(errors) == []
    finally:
        context.close()


def test_the_api_docs_render_offline_through_the_proxy(browser, proxied):
    context, page, errors = open_page(browser, proxied[0] + "docs")
    try:
        page.locator(".swagger-ui .opblock").first.wait_for(timeout=RENDER_TIMEOUT_MS)
        assert page.locator(".swagger-ui .opblock").count() > 10
        assert errors == []
    finally:
        context.close()
