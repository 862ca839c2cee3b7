"""The 3D viewer beside the app's other clients and requests (an in-process server on a free port).

- Per-client share of the viewer's sessions: the pages' websockets reach viser through the main port's
  bridge (app.viewer.bridge), where each page's client address is known; viser itself sees every page
  as one loopback client. One client cannot hold all FLIPFLOW_VIEWER_MAX_SESSIONS sessions.
- A solve with a page's token answers without waiting for its 3D scene, and a 3D failure never
  fails the solve."""

from __future__ import annotations

import logging

import httpx
import pytest
from websockets.exceptions import InvalidStatus

from flipflow.app.api.settings import Settings
from tests.app.viewer.test_viewer_bridge import InProcessServer, wait_for
from tests.support.viewer_client import HeadlessClient

SECOND_CLIENT = "127.0.0.2"  # another loopback address: another client to the server


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    s = InProcessServer(tmp_path_factory.mktemp("shares")).start()  # the default limits
    yield s
    s.stop()


def socket(server: InProcessServer, token: str) -> str:
    return f"ws://127.0.0.1:{server.settings.port}/viewer/page/{token}"


def test_one_client_cannot_hold_every_viewer_session(server):
    total = Settings().viewer_max_sessions
    share = Settings().viewer_sessions_per_client
    assert share < total
    held: list[HeadlessClient] = []
    refusal = None
    try:
        for i in range(total):  # one client opens as many sessions as the viewer has
            c = HeadlessClient(socket(server, f"greedy-{i:04d}"))
            try:
                c.start()
            except InvalidStatus as exc:
                refusal = exc.response
                break
            held.append(c)
        assert len(held) == share
        assert refusal is not None and refusal.status_code == 503
        assert b"FLIPFLOW_VIEWER_SESSIONS_PER_CLIENT" in refusal.body
        with HeadlessClient(socket(server, "another-client-0001"), source=SECOND_CLIENT) as other:
            wait_for(lambda: other.messages > 0, 120)  # the second client gets its scene
            assert not other.closed.is_set()
    finally:
        for c in held:
            c.close()
    wait_for(lambda: not server.viewer.sessions(), 60)
    with HeadlessClient(socket(server, "greedy-again-0001")) as again:  # its places are given back
        wait_for(lambda: again.messages > 0, 120)


def solve(server: InProcessServer, body: dict) -> httpx.Response:
    return httpx.post(server.base + "/api/solve", json=body, timeout=120)


def test_a_solve_names_the_revision_its_scene_gets(server):
    token = "solve-scene-0001"
    r = solve(server, {"preset": "paper-calibrated", "params": {"speed_rpm": 790}, "viewer_token": token})
    assert r.status_code == 200
    revision = r.json()["viewer"]["revision"]
    state = wait_for(lambda: (s := httpx.get(f"{server.base}/api/viewer/scene/{token}", timeout=30)).status_code == 200
                     and s.json()["revision"] == revision and s.json(), 120)
    assert state["summary"]["speed_rpm"] == 790


def test_a_failing_3d_scene_never_fails_the_solve(server, monkeypatch, caplog):
    def broken(*args, **kwargs):
        raise RuntimeError("scene push broken for the test")

    monkeypatch.setattr(server.viewer, "set_scenario", broken)
    caplog.set_level(logging.ERROR, logger="flipflow.viewer")
    body = {"preset": "paper-calibrated", "params": {"speed_rpm": 800}}
    r = solve(server, {**body, "viewer_token": "broken-scene-0001"})
    assert r.status_code == 200
    plain = solve(server, body).json()
    got = r.json()
    assert got["B_m"] == plain["B_m"] and got["with_impact"] == plain["with_impact"]  # the 2D result, whole
    wait_for(lambda: any("could not be shown" in rec.getMessage() for rec in caplog.records), 60)
