"""The viewer's own port (viser's websocket server, on loopback) under the limits of app.viewer.guard:
Host and Origin, the page key, session and message caps, undecodable messages, its CSP, and the scene
routes' rate limit and per-client quota. The same limits through the main port's bridge:
tests/app/viewer/test_viewer_bridge.py."""

from __future__ import annotations

import logging
import time

import httpx
import pytest
from fastapi import FastAPI
from fastapi.testclient import TestClient
from websockets.exceptions import InvalidStatus

import flipflow.app.viewer.viewer  # noqa: F401  (installs its warning filter outside pytest's per-test capture)
import flipflow.app.viewer.guard
from flipflow.app.api.errors import ApiError, error_response
from flipflow.app.api.security import RateLimitedLog, events
from flipflow.app.api.settings import Settings
from tests.support.viewer_client import HeadlessClient
from flipflow.app.web.routes.viewer import viewer_router
from flipflow.app.viewer.viewer import Viewer
from flipflow.app.viewer.guard import page_key

TOKEN = "viewer-api-token-for-tests"


@pytest.fixture()
def make_viewer():
    started: list[Viewer] = []

    def start(**settings) -> Viewer:
        v = Viewer("127.0.0.1", 0, settings=Settings(viewer_port=0, **settings))
        v.start()
        started.append(v)
        return v

    yield start
    for v in started:
        v.stop()


def ws_url(viewer: Viewer, token: str = "pagetoken-0001", key: str = "") -> str:
    return viewer.origin().replace("http://", "ws://") + f"/page/{token}{key}"


def refused_status(url: str, headers: dict[str, str] | None = None) -> int:
    with pytest.raises(InvalidStatus) as info:
        HeadlessClient(url, headers=headers).start()
    return info.value.response.status_code


def wait_for(condition, timeout_s: float = 30.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        if condition():
            return
        time.sleep(0.02)
    raise AssertionError("timed out")


def test_a_websocket_from_a_foreign_origin_is_refused(make_viewer):
    """Finding 2: a page served from another local origin opened 200 viewer sessions."""
    viewer = make_viewer()
    assert refused_status(ws_url(viewer), {"Origin": "http://localhost:9999"}) == 403
    assert refused_status(ws_url(viewer), {"Origin": "null"}) == 403
    # the dashboard's pages connect through the main port now: on this port only viser's own page
    assert refused_status(ws_url(viewer), {"Origin": "http://127.0.0.1:8000"}) == 403
    with HeadlessClient(ws_url(viewer), headers={"Origin": viewer.origin()}) as c:
        wait_for(lambda: c.messages > 0)


def test_a_foreign_host_is_refused_on_the_viewer_port(make_viewer):
    viewer = make_viewer(allowed_hosts="flipflow.example")
    assert httpx.get(viewer.origin() + "/", headers={"host": "evil.example"}).status_code == 400
    assert httpx.get(viewer.origin() + "/", headers={"host": "flipflow.example"}).status_code == 200
    assert httpx.get(viewer.origin() + "/").status_code == 200  # loopback: the main port's bridge connects so


def test_sessions_are_capped(make_viewer):
    viewer = make_viewer(viewer_max_sessions=3)
    clients = [HeadlessClient(ws_url(viewer, f"pagetoken-{i:04d}")) for i in range(3)]
    try:
        for c in clients:
            c.start()
        wait_for(lambda: len(viewer.sessions()) == 3)
        assert refused_status(ws_url(viewer, "pagetoken-9999")) == 503
    finally:
        for c in clients:
            c.close()
    wait_for(lambda: not viewer.sessions())
    with HeadlessClient(ws_url(viewer)) as c:  # a place is free again
        wait_for(lambda: c.messages > 0)


def test_a_big_message_closes_only_its_socket(make_viewer):
    """Finding 2: 40 clients sending 3 × 49 MB GuiUpdates took the server from 1.5 GB to 8.2 GB."""
    viewer = make_viewer(viewer_max_message_bytes=1024 * 1024)
    with HeadlessClient(ws_url(viewer, "pagetoken-good")) as good, HeadlessClient(ws_url(viewer)) as big:
        big.send_bytes(b"\x00" * (2 * 1024 * 1024))
        assert big.closed.wait(30) and big.close_code == 1009
        seen = good.messages
        wait_for(lambda: good.messages > seen + 10)  # the other page keeps its animation
        assert not good.closed.is_set()


def test_malformed_messages_close_their_socket_with_one_log_line(make_viewer, caplog, monkeypatch):
    """Finding 2: each malformed frame logged a 13-line traceback (100 frames -> 1302 lines)."""
    viewer = make_viewer()
    # a log of its own: no line of an earlier test within the interval holds this one back
    monkeypatch.setattr(flipflow.app.viewer.guard, "events", RateLimitedLog(events.logger, 600.0))
    with caplog.at_level(logging.WARNING):
        for i in range(5):
            with HeadlessClient(ws_url(viewer, f"pagetoken-bad{i}")) as c:
                c.send_bytes(b"\xc1 not msgpack")
                assert c.closed.wait(30) and c.close_code == 1007
    lines = [r for r in caplog.records if "undecodable" in r.getMessage()]
    assert len(lines) == 1 and not [r for r in caplog.records if r.exc_info]


def test_the_viewer_page_has_its_own_csp(make_viewer):
    viewer = make_viewer()
    r = httpx.get(viewer.origin() + "/")
    csp = r.headers["content-security-policy"]
    assert r.status_code == 200 and csp.count("'sha256-") == 2 and "'wasm-unsafe-eval'" in csp
    assert "frame-ancestors 'self';" in csp and "object-src 'none'" in csp


def test_with_an_api_token_the_websocket_needs_the_page_key(make_viewer):
    viewer = make_viewer(api_token=TOKEN)
    assert refused_status(ws_url(viewer)) == 401
    info = viewer.info(f"Bearer {TOKEN}")
    assert page_key(TOKEN, info["token"]) in info["url"]
    assert page_key(TOKEN, info["token"]) not in viewer.info()["url"]
    url = ws_url(viewer, info["token"], "/" + page_key(TOKEN, info["token"]))
    with HeadlessClient(url) as c:
        wait_for(lambda: c.messages > 0)
    with HeadlessClient(ws_url(viewer), headers={"Authorization": f"Bearer {TOKEN}"}) as c:
        wait_for(lambda: c.messages > 0)


def scene_api(viewer: Viewer) -> TestClient:
    api = FastAPI()
    api.include_router(viewer_router(viewer))
    api.add_exception_handler(ApiError, lambda request, exc: error_response(exc))
    return TestClient(api)


def test_scene_posts_are_rate_limited_per_client(make_viewer):
    viewer = make_viewer(viewer_scene_burst=3, viewer_scene_per_s=0.01)
    with scene_api(viewer) as http:
        codes = [http.post("/api/viewer/scene", json={"token": f"ratetoken-{i}"}) for i in range(5)]
    assert [r.status_code for r in codes] == [200, 200, 200, 429, 429]
    assert int(codes[-1].headers["retry-after"]) >= 1


def test_another_clients_flood_does_not_evict_a_pages_scene(make_viewer):
    """Finding 8: 512 scene posts with other tokens evicted a page's scene (its GET then 404)."""
    viewer = make_viewer(viewer_tokens_per_client=8)
    scenario = viewer.default_scene().scenario
    viewer.set_scenario("victim-unseen", scenario, "paper-calibrated", client="10.0.0.1")
    with HeadlessClient(ws_url(viewer, "victim-open")):
        wait_for(lambda: any(s["token"] == "victim-open" for s in viewer.sessions()))
        viewer.set_scenario("victim-open", scenario, "paper-calibrated", client="127.0.0.1")
        for i in range(600):  # the flood, from the same address as the open page
            viewer.set_scenario(f"flood-{i:05d}", scenario, "paper-calibrated", client="127.0.0.1")
        assert viewer.scene_state("victim-open")["revision"] is not None
    assert viewer.scene_state("victim-unseen") is not None  # another client's scene: its own quota
    assert viewer.scene_state("flood-00000") is None and viewer.scene_state("flood-00599") is not None

