"""The interactive API documentation and the model page render offline, under the app's own CSP."""

from __future__ import annotations

from urllib.parse import urlparse

import pytest

pytestmark = pytest.mark.browser


def open_page(browser, url: str):
    page = browser.new_page()
    errors, hosts = [], set()
    page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.on("request", lambda r: hosts.add(urlparse(r.url).hostname))
    page.goto(url)
    return page, errors, hosts


def test_api_docs_render_offline_without_console_errors(browser, live_server):
    page, errors, hosts = open_page(browser, live_server + "/docs")
    try:
        page.wait_for_selector(".swagger-ui .info .title", timeout=30_000)
        assert "flipflow" in page.inner_text(".swagger-ui .info .title")
        page.wait_for_selector("#operations-default-solve_api_solve_post, .opblock", timeout=30_000)
        assert errors == [] and hosts == {"127.0.0.1"}
    finally:
        page.close()


def test_the_model_page_renders_the_assumptions(browser, live_server):
    page, errors, hosts = open_page(browser, live_server + "/model")
    try:
        assert page.inner_text("h1") == "The model and its assumptions"
        assert errors == [] and hosts == {"127.0.0.1"}
    finally:
        page.close()
