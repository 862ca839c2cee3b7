"""The 3D view in headless Debian chromium (Playwright), through the main port only (the viewer's page
and websocket bridged to viser's loopback server): the canvas renders, every page gets its own scene,
and a scenario change through POST /api/viewer/scene reaches the page."""

from __future__ import annotations

import io
import json
import socket
import threading
import time
import urllib.request
from typing import Any, Iterator

import numpy as np
import pytest
from PIL import Image  # installed with matplotlib

import flipflow.app.viewer.viewer  # noqa: F401  (installs its warning filter outside pytest's per-test capture)
from tests.support.waiting import wait_until

pytestmark = pytest.mark.browser
# generous limits on conditions: chromium renders with SwiftShader on the CPU, several-fold slower on a
# machine busy with another job
TIMEOUT_S = 120.0
TIMEOUT_MS = int(TIMEOUT_S * 1000)

def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class _AppServer:
    """The full flipflow app (dashboard API + 3D viewer on a free loopback port) under uvicorn as
    `flipflow serve` runs it, in this process, so the test can look at the viewer's server-side state."""

    def __init__(self, data_dir: Any):
        import uvicorn

        from flipflow.app.web.main import create_app
        from flipflow.app.web.server import uvicorn_config
        from flipflow.app.api.settings import Settings

        self.port = _free_port()
        self.base = f"http://127.0.0.1:{self.port}"
        settings = Settings(data_dir=data_dir, port=self.port, viewer_port=0)
        self.app = create_app(settings)
        self.viewer = self.app.state.viewer
        self.server = uvicorn.Server(uvicorn_config(self.app, settings))
        self.thread = threading.Thread(target=self.server.run, daemon=True)

    def start(self) -> "_AppServer":
        self.thread.start()
        deadline = time.monotonic() + TIMEOUT_S
        while time.monotonic() < deadline:
            try:
                with urllib.request.urlopen(self.base + "/healthz", timeout=1) as r:
                    if r.status == 200 and self.viewer.running:
                        return self
            except OSError:
                pass
            time.sleep(0.1)
        raise RuntimeError("app did not start")

    def stop(self) -> None:
        self.server.should_exit = True
        self.thread.join(timeout=20)

    def get(self, path: str) -> dict:
        with urllib.request.urlopen(self.base + path, timeout=30) as r:
            return json.loads(r.read())

    def post(self, path: str, body: dict) -> tuple[int, dict]:
        req = urllib.request.Request(self.base + path, data=json.dumps(body).encode(), method="POST",
                                     headers={"Content-Type": "application/json"})
        try:
            with urllib.request.urlopen(req, timeout=30) as r:
                return r.status, json.loads(r.read())
        except urllib.error.HTTPError as e:
            return e.code, json.loads(e.read())


@pytest.fixture(scope="module")
def app_server(tmp_path_factory) -> Iterator[_AppServer]:
    server = _AppServer(tmp_path_factory.mktemp("viewer-browser")).start()
    yield server
    server.stop()


def _wait(pred, timeout: float = TIMEOUT_S, step: float = 0.05):
    return wait_until(pred, timeout=timeout, interval=step)


def _session_of(viewer, token: str) -> dict | None:
    for s in viewer.sessions():
        if s["token"] == token and s["preset"] is not None:
            return s
    return None


EXPECTED_NODES = {"/main", "/main/structure", "/floating", "/floating/structure", "/springs/isolation",
                  "/springs/rubber", "/deck/panels", "/deck/panel_edges", "/material/particles",
                  "/material/trajectories", "/main/exciter_0/rotor", "/main/exciter_1/rotor"}


SEEN_OBSERVER = """() => { window.__seen = {}; new MutationObserver(() => {
    const text = document.body.innerText;
    for (const key of ['paper-printed', 'paper-calibrated'])
        if (!(key in window.__seen) && text.includes(key)) window.__seen[key] = Date.now();
}).observe(document.body, {subtree: true, childList: true, characterData: true}); }"""


def _open(browser, url: str):
    page = browser.new_page(viewport={"width": 1100, "height": 760})
    page.set_default_timeout(TIMEOUT_MS)
    errors: list[str] = []
    page.on("pageerror", lambda e: errors.append(str(e)))
    page.goto(url)
    return page, errors


def test_canvas_renders_the_page_scene(app_server, browser):
    info = app_server.get("/api/viewer")
    token = info["token"]
    assert info["enabled"] and info["url"] == f"/viewer/page/{token}"  # on the main port
    status, body = app_server.post("/api/viewer/scene", {"token": token, "preset": "paper-calibrated",
                                                         "params": {}, "exaggeration": 10})
    assert status == 200, body
    page, errors = _open(browser, app_server.base + info["url"])
    try:
        page.wait_for_selector("canvas", timeout=TIMEOUT_MS)
        has_webgl = page.evaluate("""() => [...document.querySelectorAll('canvas')].some(c => {
            const gl = c.getContext('webgl2') || c.getContext('webgl');
            return gl !== null && !gl.isContextLost();
        })""")
        assert has_webgl
        # the server built this page's own scene and streams frames to it
        s = _wait(lambda: _session_of(app_server.viewer, token))
        assert EXPECTED_NODES <= set(s["nodes"])
        assert s["revision"] == body["revision"] and s["exaggeration"] == 10
        f0 = s["frames_sent"]
        _wait(lambda: _session_of(app_server.viewer, token)["frames_sent"] >= f0 + 30)
        page.get_by_text("paper-calibrated").first.wait_for(timeout=TIMEOUT_MS)  # the page's GUI
        # the canvas shows something: many distinct colours left of the control panel, the red panels
        def canvas_drawn() -> bool:
            png = page.screenshot(clip={"x": 0, "y": 150, "width": 700, "height": 600})
            img = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"))
            colours = np.unique(img.reshape(-1, 3), axis=0).shape[0]
            red = (img[..., 0] > 150) & (img[..., 1] < 120) & (img[..., 2] < 120)
            return colours > 50 and red.mean() > 0.002  # the (red) screen panels are on screen

        _wait(canvas_drawn, step=0.25)
        assert not errors, errors
    finally:
        page.close()


def test_scenario_change_reaches_only_its_page(app_server, browser):
    a, b = app_server.get("/api/viewer"), app_server.get("/api/viewer")
    assert a["token"] != b["token"]
    pa, ea = _open(browser, app_server.base + a["url"])
    pb, eb = _open(browser, app_server.base + b["url"])
    try:
        sa = _wait(lambda: _session_of(app_server.viewer, a["token"]))
        sb = _wait(lambda: _session_of(app_server.viewer, b["token"]))
        assert sa["client_id"] != sb["client_id"]
        viewer = app_server.viewer
        before_a = viewer.session(sa["client_id"]).handles["/main/structure"].points.copy()
        before_b = viewer.session(sb["client_id"]).handles["/main/structure"].points.copy()
        pa.get_by_text("paper-calibrated").first.wait_for(timeout=TIMEOUT_MS)
        pa.evaluate(SEEN_OBSERVER)

        t0 = time.monotonic()
        posted_ms = time.time() * 1e3
        status, body = app_server.post("/api/viewer/scene", {
            "token": a["token"], "preset": "paper-printed", "params": {"arc_radius_m": 7.5}, "with_impact": False})
        assert status == 200, body
        assert body["clients"] == 1

        def updated():  # under the session's lock: the scene and its nodes are replaced together
            s = viewer.session(sa["client_id"])
            if s is None:
                return False
            with s.lock:
                return s.scene.revision == body["revision"] and s.frames_sent > 0
        _wait(updated, step=0.01)
        print(f"scenario change applied server-side after {(time.monotonic() - t0) * 1e3:.0f} ms")
        sess = viewer.session(sa["client_id"])
        after_a = sess.handles["/main/structure"].points
        assert after_a.shape != before_a.shape or not np.allclose(after_a, before_a)
        assert sess.with_impact is False and sess.scene.preset == "paper-printed"
        # ... and in the page: its control panel now describes the new scenario. The time is taken in
        # the page (a MutationObserver), not by Playwright's polling, and printed; no timed assert
        # (headless chromium renders with SwiftShader on the CPU, so a loaded machine lags).
        pa.wait_for_function("() => window.__seen && window.__seen['paper-printed']", timeout=TIMEOUT_MS)
        page_ms = pa.evaluate("() => window.__seen['paper-printed']") - posted_ms
        print(f"scenario change visible in the page after {page_ms:.0f} ms")  # speed: tests/bench/bench_viewer.py
        # the other page keeps its scene
        other = viewer.session(sb["client_id"])
        assert other.scene.preset == "paper-calibrated"
        np.testing.assert_array_equal(other.handles["/main/structure"].points, before_b)
        # a bad scenario is refused naming the field, and changes nothing
        status, err = app_server.post("/api/viewer/scene", {"token": a["token"], "params": {"l2_m": 99.0}})
        assert status == 422 and err["detail"][0]["field"] == "l2_m"
        assert viewer.session(sa["client_id"]).scene.revision == body["revision"]
        assert not ea and not eb, ea + eb
    finally:
        pa.close()
        pb.close()
    _wait(lambda: not [s for s in app_server.viewer.sessions() if s["token"] in (a["token"], b["token"])])


def test_reload_gets_the_token_scene_back(app_server, browser):
    info = app_server.get("/api/viewer")
    status, body = app_server.post("/api/viewer/scene", {"token": info["token"], "preset": "paper-printed",
                                                         "params": {"speed_rpm": 790.0}})
    assert status == 200
    page, errors = _open(browser, app_server.base + info["url"])
    try:
        first = _wait(lambda: _session_of(app_server.viewer, info["token"]))
        page.reload()
        again = _wait(lambda: [s for s in app_server.viewer.sessions()
                               if s["token"] == info["token"] and s["client_id"] != first["client_id"]
                               and s["preset"]])[0]
        assert again["revision"] == body["revision"] and again["preset"] == "paper-printed"
    finally:
        page.close()
