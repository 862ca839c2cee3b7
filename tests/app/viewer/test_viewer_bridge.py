"""One origin: the 3D viewer's page and websocket through the main port (app.viewer.bridge), and the
path prefix (FLIPFLOW_ROOT_PATH) on pages, docs and share links.

The app runs in this process under uvicorn exactly as `flipflow serve --root-path /flipflow` runs it
(app.web.server.uvicorn_config), so the test can look at the viewer's sessions. Requests are sent the way
a proxy that strips the prefix forwards them: a URL the page resolves to /flipflow/x reaches the
server as /x (`stripped`). The browser-through-a-real-proxy test is separate (nginx, TLS)."""

from __future__ import annotations

import re
import threading
import urllib.parse
from typing import Iterator

import httpx
import pytest
import uvicorn
from websockets.exceptions import InvalidStatus

import flipflow.app.viewer.viewer  # noqa: F401  (installs its warning filter outside pytest's per-test capture)
from flipflow.app.cli.commands import build_parser
from flipflow.app.web.main import create_app
from flipflow.app.web.server import uvicorn_config
from flipflow.app.api.settings import Settings
from flipflow.app.viewer.guard import page_key
from flipflow.app.viewer.pacing import pacing_source
from tests.support.servers import free_port
from tests.support.viewer_client import HeadlessClient
from tests.support.waiting import wait_until

PREFIX = "/flipflow"
API_TOKEN = "bridge-api-token-for-tests"
AUTH = {"Authorization": f"Bearer {API_TOKEN}"}
MAX_SESSIONS = 3


class InProcessServer:
    def __init__(self, data_dir, **settings):
        self.settings = Settings(data_dir=data_dir, port=free_port(), viewer_port=0, **settings)
        self.app = create_app(self.settings)
        self.viewer = self.app.state.viewer
        self.base = f"http://127.0.0.1:{self.settings.port}"
        self.server = uvicorn.Server(uvicorn_config(self.app, self.settings))
        self.thread = threading.Thread(target=self.server.run, daemon=True)

    def start(self) -> "InProcessServer":
        self.thread.start()
        wait_for(lambda: self.server.started and self.viewer.running, 60)
        return self

    def stop(self) -> None:
        self.server.should_exit = True
        self.thread.join(timeout=20)

    def socket(self, token: str, key: bool = True) -> str:
        """The page's websocket as the proxy forwards it (prefix stripped), with the page key."""
        return f"ws://127.0.0.1:{self.settings.port}/viewer/page/{token}" + (
            f"/{page_key(API_TOKEN, token)}" if key else "")


def wait_for(condition, timeout_s: float = 30.0):
    return wait_until(condition, timeout=timeout_s, interval=0.02)


@pytest.fixture(scope="module")
def app_server(tmp_path_factory) -> Iterator[InProcessServer]:
    server = InProcessServer(tmp_path_factory.mktemp("bridge"), root_path=PREFIX, api_token=API_TOKEN,
                             viewer_max_sessions=MAX_SESSIONS, viewer_max_message_bytes=1024 * 1024).start()
    yield server
    server.stop()


def stripped(server: InProcessServer, url: str) -> str:
    """The server URL a prefix-stripping proxy forwards a page's /flipflow/... URL to."""
    path = urllib.parse.urlsplit(url)
    assert path.path.startswith(PREFIX + "/"), url
    return server.base + path.path[len(PREFIX):] + (f"?{path.query}" if path.query else "")


def resolved(page_url: str, html: str, ref: str) -> str:
    """`ref` as the browser resolves it on the page: against the page's <base href>."""
    base = re.search(r'<base href="([^"]*)">', html).group(1)
    return urllib.parse.urljoin(urllib.parse.urljoin(page_url, base), ref)


PUBLIC = "https://proxy.example" + PREFIX


def test_pages_and_their_files_resolve_below_the_prefix(app_server):
    html = httpx.get(app_server.base + "/").text
    refs = re.findall(r'(?:href|src)="([^"#][^"]*)"', html)
    assert {"static/css/app.css", "vendor/plotly.min.js", "static/js/main.js", "model", "report"} <= set(refs)
    assert [r for r in refs if r.startswith("/")] == [PREFIX + "/"]  # only the base: the rest resolve below it
    for page in ("/", "/model", "/report"):
        html = httpx.get(app_server.base + page).text
        for ref in re.findall(r'(?:href|src)="([^"#][^"]*)"', html):
            if ref.startswith("data:"):
                continue
            url = resolved(PUBLIC + page, html, ref)
            assert url.startswith(PUBLIC + "/"), (page, url)  # a favicon too: nothing outside the prefix
            assert httpx.get(stripped(app_server, url)).status_code == 200, (page, url)


def test_docs_name_the_prefixed_assets_and_openapi(app_server):
    docs = httpx.get(app_server.base + "/docs").text
    for ref in re.findall(r'(?:href|src)="([^"]+)"', docs):
        url = resolved(PUBLIC + "/docs", docs, ref)
        assert httpx.get(stripped(app_server, url)).status_code == 200, url
    init = httpx.get(app_server.base + "/static/docs/swagger-init.js").text
    assert "new URL('openapi.json', document.baseURI)" in init
    spec = httpx.get(stripped(app_server, resolved(PUBLIC + "/docs", docs, "openapi.json"))).json()
    assert spec["servers"] == [{"url": PREFIX}]  # "Try it out" sends its requests below the prefix too
    assert "/api/solve" in spec["paths"]


def test_share_links_keep_their_root_relative_url_and_open_below_the_prefix(app_server):
    r = httpx.post(app_server.base + "/api/scenarios", json={"preset": "paper-calibrated", "params": {}},
                   headers=AUTH)
    assert r.status_code in (200, 201), r.text
    url = r.json()["url"]
    assert re.fullmatch(r"/s/[A-Za-z0-9_-]+", url)  # unchanged for existing clients
    page_url = PUBLIC + "/"
    link = urllib.parse.urljoin(page_url, url.lstrip("/"))  # what static/js/lib/url.js appURL gives
    assert link == f"{PUBLIC}{url}"
    shared = httpx.get(stripped(app_server, link))
    assert shared.status_code == 200 and f'<base href="{PREFIX}/">' in shared.text
    css = resolved(link, shared.text, "static/css/app.css")
    assert css == f"{PUBLIC}/static/css/app.css" and httpx.get(stripped(app_server, css)).status_code == 200
    missing = httpx.get(app_server.base + "/s/does-not-exist")
    assert missing.status_code == 404 and f'<base href="{PREFIX}/">' in missing.text


def test_the_dashboard_csp_names_self_only_and_the_viewer_page_has_its_own(app_server):
    dash = httpx.get(app_server.base + "/").headers["content-security-policy"]
    assert "ws:" not in dash and not re.search(r":\d+", dash) and "connect-src 'self';" in dash
    info = httpx.get(app_server.base + "/api/viewer", headers=AUTH).json()
    assert info["url"] == f"/viewer/page/{info['token']}/{page_key(API_TOKEN, info['token'])}"
    page = httpx.get(stripped(app_server, urllib.parse.urljoin(PUBLIC + "/", info["url"].lstrip("/"))))
    csp = page.headers["content-security-policy"]
    assert page.status_code == 200 and b"<html" in page.content[:200].lower()
    # viser's two scripts and the frame pacing, inlined first in the page's head
    assert csp.count("'sha256-") == 3 and "'wasm-unsafe-eval'" in csp and "frame-ancestors 'self';" in csp
    assert pacing_source() in csp and page.text.index("__flipflowFramePacing") < page.text.index("data-p=")
    assert httpx.get(app_server.base + "/viewer/page/bad token").status_code == 404


def test_a_scene_update_reaches_a_client_of_the_bridge(app_server):
    token = "bridgetoken-0001"
    with HeadlessClient(app_server.socket(token)) as c:
        session = wait_for(lambda: next((s for s in app_server.viewer.sessions()
                                         if s["token"] == token and s["preset"]), None))
        frames = c.messages
        wait_for(lambda: c.messages > frames + 30)  # the animation streams through the bridge
        r = httpx.post(app_server.base + "/api/viewer/scene", headers=AUTH,
                       json={"token": token, "preset": "paper-printed", "params": {"speed_rpm": 790.0}})
        assert r.status_code == 200 and r.json()["clients"] == 1
        viewer_session = app_server.viewer.session(session["client_id"])
        wait_for(lambda: viewer_session.scene.revision == r.json()["revision"])
        seen = c.messages
        wait_for(lambda: c.messages > seen + 10)
        assert not c.closed.is_set()


def refused_status(url: str, headers: dict[str, str] | None = None) -> int:
    with pytest.raises(InvalidStatus) as info:
        HeadlessClient(url, headers=headers).start()
    return info.value.response.status_code


def test_the_bridge_keeps_the_page_key_and_the_page_origin(app_server):
    token = "bridgetoken-keys"
    assert refused_status(app_server.socket(token, key=False)) == 401
    with HeadlessClient(app_server.socket(token, key=False), headers=AUTH) as c:
        wait_for(lambda: c.messages > 0)
    assert refused_status(app_server.socket(token), {"Origin": "http://localhost:9999"}) == 403
    assert refused_status(app_server.socket(token), {"Origin": "null"}) == 403
    with HeadlessClient(app_server.socket(token), headers={"Origin": app_server.base}) as c:
        wait_for(lambda: c.messages > 0)
    # the default scene's page (viewer/) connects to viewer: with the API token, only with the header
    assert httpx.get(app_server.base + "/viewer/").status_code == 200
    default_socket = f"ws://127.0.0.1:{app_server.settings.port}/viewer"
    assert refused_status(default_socket) == 401
    with HeadlessClient(default_socket, headers=AUTH) as c:
        wait_for(lambda: c.messages > 0)


def test_the_bridge_caps_sessions_like_the_viewer_port(app_server):
    wait_for(lambda: not app_server.viewer.sessions())
    clients = [HeadlessClient(app_server.socket(f"captoken-{i:04d}")) for i in range(MAX_SESSIONS)]
    try:
        for c in clients:
            c.start()
        wait_for(lambda: len(app_server.viewer.sessions()) == MAX_SESSIONS)
        assert refused_status(app_server.socket("captoken-9999")) == 503
    finally:
        for c in clients:
            c.close()
    wait_for(lambda: not app_server.viewer.sessions())
    with HeadlessClient(app_server.socket("captoken-9999")) as c:  # a place is free again
        wait_for(lambda: c.messages > 0)


def test_a_big_or_malformed_message_closes_only_its_bridged_socket(app_server):
    wait_for(lambda: not app_server.viewer.sessions())
    with HeadlessClient(app_server.socket("goodtoken-0001")) as good, \
            HeadlessClient(app_server.socket("bigtoken-0001")) as big:
        big.send_bytes(b"\x00" * (2 * 1024 * 1024))
        assert big.closed.wait(30) and big.close_code == 1009
        with HeadlessClient(app_server.socket("badtoken-0001")) as bad:
            bad.send_bytes(b"\xc1 not msgpack")
            assert bad.closed.wait(30) and bad.close_code == 1007  # viser's guard's code, passed on
        seen = good.messages
        wait_for(lambda: good.messages > seen + 10)  # the other page keeps its animation
        assert not good.closed.is_set()


def test_the_prefix_and_the_viewer_host_settings():
    """FLIPFLOW_ROOT_PATH and --root-path read one setting; the viewer's own server stays on loopback."""
    assert [Settings(root_path=p).root_path for p in ("", "/", "flipflow", "/flipflow/", "/a/b")] == \
        ["", "", "/flipflow", "/flipflow", "/a/b"]
    for bad in ("/a b", "/a//b", "/x?y"):
        with pytest.raises(ValueError, match="root_path"):
            Settings(root_path=bad)
    with pytest.raises(ValueError, match="loopback"):
        Settings(viewer_host="0.0.0.0")
    assert Settings(viewer_host="::1").viewer_host == "::1"
    args = build_parser().parse_args(["serve", "--root-path", "/flipflow"])
    assert args.root_path == "/flipflow"


def test_the_limits_match_routes_below_the_prefix(app_server):
    """uvicorn puts the prefix in front of every path: the body limits still tell an upload route apart."""
    body = b'{"pad": "' + b"x" * (300 * 1024) + b'"}'  # above the 256 KiB body limit, below the upload limit
    headers = {**AUTH, "content-type": "application/json"}
    assert httpx.post(app_server.base + "/api/solve", content=body, headers=headers).status_code == 413
    assert httpx.post(app_server.base + "/api/calibrations/preview", content=body, headers=headers).status_code == 422
