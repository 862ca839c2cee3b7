"""The dashboard's 3D tab against the real server, in Debian's chromium: the viser viewer runs on a free
loopback port, and the page reaches it through the main port only (its iframe and websocket are same-origin).

The page asks GET /api/viewer once (a fresh page token), embeds the viewer's iframe for that token when the
3D tab is shown, and posts every accepted scenario to POST /api/viewer/scene; GET /api/viewer/scene/{token}
is what the viewer holds for the page. A share link opens a page with its own token and the same scene.
"""

from __future__ import annotations

import json
import urllib.error
import urllib.request

import pytest

from tests.browser.test_dashboard_browser import Page, settled_speed_change, api, close
from tests.support.waiting import wait_until

sync_api = pytest.importorskip("playwright.sync_api")

pytestmark = pytest.mark.browser

VIEWER_ENV = {"FLIPFLOW_VIEWER_ENABLED": "true", "FLIPFLOW_VIEWER_PORT": "0"}
# generous limits on conditions: chromium renders the 3D view on the CPU (SwiftShader) beside the
# dashboard, and a machine busy with another job slows both several-fold
VIEWER_TIMEOUT_S = 120.0
VIEWER_TIMEOUT_MS = int(VIEWER_TIMEOUT_S * 1000)


@pytest.fixture()
def viewer_server(live_server_factory) -> str:
    return live_server_factory(VIEWER_ENV)


def get(base: str, path: str) -> tuple[int, dict]:
    try:
        with urllib.request.urlopen(base + path, timeout=30) as r:
            return r.status, json.loads(r.read())
    except urllib.error.HTTPError as e:
        return e.code, json.loads(e.read())


def wait_scene(base: str, token: str, pred, timeout: float = VIEWER_TIMEOUT_S) -> dict:
    """poll GET /api/viewer/scene/{token} until pred(state) holds"""
    def matched():
        status, body = get(base, f"/api/viewer/scene/{token}")
        return body if status == 200 and pred(body) else None
    return wait_until(matched, timeout=timeout, interval=0.1, what="the viewer scene's state")


def page_token(pg: Page) -> str:
    pg.page.wait_for_function("() => !!document.getElementById('viewer-panel').dataset.token", timeout=pg.timeout_ms)
    return pg.page.get_attribute("#viewer-panel", "data-token")


def own_errors(pg: Page) -> list[str]:
    """console errors of the dashboard page itself (the viewer frame logs its own WebGL notes; a refused
    invalid input is the browser's 422 network note)"""
    return [e for e in pg.errors if "swiftshader" not in e.lower() and "webgl" not in e.lower()
            and "status of 422" not in e]


def test_3d_tab_shows_the_viewer_and_follows_the_parameters(browser, viewer_server):
    info = get(viewer_server, "/api/viewer")[1]
    assert info["enabled"]
    pg = Page(browser, viewer_server, timeout_ms=VIEWER_TIMEOUT_MS)
    try:
        token = page_token(pg)
        assert token != info["token"]  # one fresh token per page load
        # the first accepted solve is posted for the token before the tab is opened
        first = wait_scene(viewer_server, token, lambda s: s["summary"] is not None)
        assert first["summary"]["preset"] == "paper-calibrated" and first["summary"]["speed_rpm"] == 813

        pg.page.click(".tabs button[data-tab=viewer]")
        iframe = pg.page.locator("#viewer-panel iframe")
        iframe.wait_for(state="visible")
        src = iframe.get_attribute("src")
        assert src == f"{viewer_server}/viewer/page/{token}"  # same origin: the page's own host, port and base
        box = iframe.bounding_box()
        assert box["width"] >= 900 and box["height"] >= 520
        frame = pg.page.frame_locator("#viewer-panel iframe")
        frame.locator("canvas").first.wait_for(timeout=VIEWER_TIMEOUT_MS)
        frame.get_by_text("paper-calibrated").first.wait_for(timeout=VIEWER_TIMEOUT_MS)  # the viewer's own panel: this scene
        # the frame is same-origin: the dashboard can read its location (the websocket went to the same port)
        assert pg.page.evaluate("() => document.querySelector('#viewer-panel iframe').contentWindow.location.origin") \
            == viewer_server
        # the viewer has a client for this token
        wait_scene(viewer_server, token, lambda s: len(s["clients"]) == 1)

        # a parameter change reaches the scene of this page's token
        rev = first["revision"]
        pg.set_number("speed_rpm", "700")
        pg.wait_current()
        after = wait_scene(viewer_server, token, lambda s: s["summary"]["speed_rpm"] == 700)
        assert after["revision"] > rev
        assert all(c["revision"] == after["revision"] for c in after["clients"])
        pg.page.wait_for_function("(r) => document.getElementById('viewer-panel').dataset.revision === String(r)",
                                  arg=after["revision"], timeout=VIEWER_TIMEOUT_MS)
        # an option change is posted too
        pg.page.select_option(".field[data-field=mass_placement] select", "split")
        pg.wait_current()
        wait_scene(viewer_server, token, lambda s: s["revision"] > after["revision"])

        # invalid input is never posted: the scene keeps the last valid scenario
        settled = wait_scene(viewer_server, token, lambda s: True)
        pg.set_number("centroid_angle_deg", "80")  # above arc_angle_deg: refused by /api/solve
        pg.page.locator(".field[data-field=centroid_angle_deg] .f-err").wait_for(state="visible", timeout=VIEWER_TIMEOUT_MS)
        # then a valid value: the scene's next revision is that one, and the only one since the invalid input
        # (the page handles inputs in order, so a post of the invalid one would have come first)
        pg.set_number("centroid_angle_deg", "30")
        pg.wait_current()
        preset, params = pg.params()
        assert params["centroid_angle_deg"] == 30
        x1 = api(viewer_server, "/api/solve", {"preset": preset, "params": params})["with_impact"]["x1"]["amplitude_mm"]
        fixed = wait_scene(viewer_server, token,
                           lambda s: close(s["summary"]["amplitude"]["with_impact"]["x1_mm"], x1, rel=1e-9))
        assert fixed["revision"] == settled["revision"] + 1
        assert own_errors(pg) == []
    finally:
        pg.close()


def test_the_viewer_loads_with_its_tab_and_pauses_while_hidden(browser, viewer_server):
    """no viewer iframe or websocket before the 3D tab is opened; once it is, the motion is drawn with
    the automatic exaggeration; on another tab the server sends the page no frames"""
    pg = Page(browser, viewer_server, timeout_ms=VIEWER_TIMEOUT_MS)
    try:
        token = page_token(pg)
        wait_scene(viewer_server, token, lambda s: s["summary"] is not None)  # the first solve's scene is set
        assert pg.page.locator("#viewer-panel iframe").count() == 0
        assert get(viewer_server, f"/api/viewer/scene/{token}")[1]["clients"] == []

        pg.page.click(".tabs button[data-tab=viewer]")
        pg.page.frame_locator("#viewer-panel iframe").locator("canvas").first.wait_for(timeout=VIEWER_TIMEOUT_MS)
        shown = wait_scene(viewer_server, token, lambda s: len(s["clients"]) == 1 and s["clients"][0]["shown"]
                           and s["clients"][0]["frames_sent"] > 0)
        client = shown["clients"][0]
        # the automatic exaggeration (largest drawn motion a few percent of the deck: app.viewer.scene), said on screen
        assert client["exaggeration"] == shown["summary"]["auto_exaggeration"] and client["settings"] == {}
        pg.page.frame_locator("#viewer-panel iframe").get_by_text(
            f"motion drawn ×{client['exaggeration']:g} (automatic").first.wait_for(timeout=VIEWER_TIMEOUT_MS)

        # the viewer's frames are paced (static/js/viewer-pacing.js, allowed by the viewer page's CSP):
        # it shares the dashboard's thread and takes at most about half of it
        pg.page.wait_for_function("() => { const p = document.querySelector('#viewer-panel iframe')"
                                  ".contentWindow.__flipflowFramePacing; return p && p.batches > 0; }")

        pg.page.click(".tabs button[data-tab=steady]")
        hidden = wait_scene(viewer_server, token, lambda s: not s["clients"][0]["shown"])
        frames = hidden["clients"][0]["frames_sent"]
        # a second of the viewer's ticks later, still no frame was sent to the hidden page
        later = wait_scene(viewer_server, token, lambda s: s["clients"][0]["ticks_hidden"] >= 30,
                           timeout=VIEWER_TIMEOUT_S)
        assert later["clients"][0]["frames_sent"] == frames

        pg.page.click(".tabs button[data-tab=viewer]")
        wait_scene(viewer_server, token, lambda s: s["clients"][0]["shown"]
                   and s["clients"][0]["frames_sent"] > frames)
        assert own_errors(pg) == []
    finally:
        pg.close()


def shows_750_rpm_and_6_5_m(scene: dict) -> bool:
    summary = scene["summary"]
    return summary is not None and summary["speed_rpm"] == 750 and abs(summary["dimensions"]["arc_radius_m"] - 6.5) < 1e-12


def test_share_link_opens_the_same_3d_scene(browser, viewer_server):
    pg = Page(browser, viewer_server, timeout_ms=VIEWER_TIMEOUT_MS)
    try:
        token_a = page_token(pg)
        pg.set_number("speed_rpm", "750")
        pg.set_number("arc_radius_m", "6.5")
        pg.wait_current()
        scene_a = wait_scene(viewer_server, token_a, shows_750_rpm_and_6_5_m)
        pg.page.click("#share-btn")
        pg.page.wait_for_function("() => document.getElementById('share-link').value.includes('/s/')")
        link = pg.page.input_value("#share-link")
    finally:
        pg.close()

    fresh = Page(browser, viewer_server, path=link.removeprefix(viewer_server), timeout_ms=VIEWER_TIMEOUT_MS)
    try:
        token_b = page_token(fresh)
        assert token_b != token_a
        scene_b = wait_scene(viewer_server, token_b, shows_750_rpm_and_6_5_m)  # not the preset drawn first
        for key in ("preset", "speed_rpm", "B_m", "amplitude", "dimensions"):
            assert scene_b["summary"][key] == scene_a["summary"][key], key
        fresh.page.click(".tabs button[data-tab=viewer]")
        fresh.page.frame_locator("#viewer-panel iframe").locator("canvas").first.wait_for(timeout=VIEWER_TIMEOUT_MS)
        wait_scene(viewer_server, token_b, lambda s: len(s["clients"]) == 1 and s["clients"][0]["revision"] == s["revision"]
                   and shows_750_rpm_and_6_5_m(s))
        assert own_errors(fresh) == []
    finally:
        fresh.close()


def test_one_speed_change_solves_once_with_the_3d_tab_open(browser, viewer_server):
    """the solve carries the page's token: the 3D scene is updated from the same operating point"""
    pg = Page(browser, viewer_server, timeout_ms=VIEWER_TIMEOUT_MS)
    try:
        token = page_token(pg)
        pg.page.click(".tabs button[data-tab=viewer]")
        pg.page.frame_locator("#viewer-panel iframe").locator("canvas").first.wait_for(timeout=VIEWER_TIMEOUT_MS)
        assert settled_speed_change(pg, viewer_server, 777) == 1
        wait_scene(viewer_server, token, lambda s: s["summary"]["speed_rpm"] == 777)
        assert own_errors(pg) == []
    finally:
        pg.close()


def test_share_link_restores_the_3d_settings(browser, viewer_server):
    """3D settings changed for the page's token (exaggeration 20, 800 particles, no trajectories, speed 0.2)
    are read back by the dashboard before it saves the link; the linked page sends them to its own token."""
    pg = Page(browser, viewer_server, timeout_ms=VIEWER_TIMEOUT_MS)
    try:
        token_a = page_token(pg)
        pg.page.click(".tabs button[data-tab=viewer]")
        pg.page.frame_locator("#viewer-panel iframe").locator("canvas").first.wait_for(timeout=VIEWER_TIMEOUT_MS)
        wait_scene(viewer_server, token_a, lambda s: len(s["clients"]) == 1)
        preset, params = pg.params()
        api(viewer_server, "/api/viewer/scene", {"token": token_a, "preset": preset, "params": params,
                                                 "exaggeration": 20, "particles": 800, "trajectories": False,
                                                 "playback_speed": 0.2})
        wanted = {"exaggeration": 20, "particles": 800, "trajectories": False, "playback_speed": 0.2}
        wait_scene(viewer_server, token_a, lambda s: s["clients"][0]["settings"] == wanted)
        pg.page.click("#share-btn")
        pg.page.wait_for_function("() => document.getElementById('share-link').value.includes('/s/')")
        link = pg.page.input_value("#share-link")
        assert "v.viewer.particles=800" in pg.page.evaluate("() => location.hash")
    finally:
        pg.close()

    sid = link.rsplit("/s/", 1)[1].split("#")[0].strip("/")
    stored = get(viewer_server, f"/api/scenarios/{sid}")[1]
    assert stored["view"]["viewer"] == wanted
    fresh = Page(browser, viewer_server, path=link.removeprefix(viewer_server), timeout_ms=VIEWER_TIMEOUT_MS)
    try:
        token_b = page_token(fresh)
        assert fresh.page.evaluate("() => window.flipflow.S.state.view.viewer") == wanted
        state = wait_scene(viewer_server, token_b, lambda s: s["settings"] == wanted)
        assert state["exaggeration"] == 20
        fresh.page.click(".tabs button[data-tab=viewer]")
        fresh.page.frame_locator("#viewer-panel iframe").locator("canvas").first.wait_for(timeout=VIEWER_TIMEOUT_MS)
        shown = wait_scene(viewer_server, token_b, lambda s: len(s["clients"]) == 1 and s["clients"][0]["settings"] == wanted)
        c = shown["clients"][0]
        assert c["exaggeration"] == 20 and c["speed"] == 0.2
        assert 0 < c["particles"] <= 800  # the launches drawn: those that leave the deck fly
        assert own_errors(fresh) == []
    finally:
        fresh.close()

    # an out-of-range setting is refused with the field named, in the viewer's own bounds
    status = None
    try:
        api(viewer_server, "/api/viewer/scene", {"token": token_b, "particles": 10 ** 6})
    except urllib.error.HTTPError as e:
        status, body = e.code, json.loads(e.read())
    assert status == 422 and body["detail"][0]["field"] == "particles"
