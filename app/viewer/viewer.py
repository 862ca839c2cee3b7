"""The 3D view: a viser server with one scene and one GUI per connected page.

How a dashboard page gets its own scene
---------------------------------------
viser 1.1.1 does not pass the page URL to the server (viser issue #365), but its client connects
to the websocket at its own page's URL (without query and trailing slash), path included. The page
token therefore travels in the path. viser's server binds to loopback only; the browser reaches it
through the main port (`app.viewer.bridge`):

    iframe src = viewer/page/<token>          (relative to the dashboard: any host, scheme, prefix)
    websocket  = <same URL, ws:// or wss://>  -> bridged to ws://127.0.0.1:<viewer port>/page/<token>

The viewer reads the path of the handshake on its own server (viser's websocket layer keeps the raw
connection per client id) to attach the client to the token. With FLIPFLOW_API_TOKEN the path is
`/page/<token>/<key>`: GET /api/viewer adds the page key (an HMAC of the token) for a request that
carries the API token (see `app.viewer.guard`, which also holds the viewer's other limits).
`POST /api/viewer/scene {token, preset, params, exaggeration?, particles?, trajectories?,
playback_speed?, with_impact?, transient_duration_s?}` (app/web/routes/viewer.py) sets the scenario
of a token: it is solved once, remembered for the token (so an iframe that connects later, or
reconnects, gets it) and pushed to every page connected with that token; the view settings given
are remembered too (a later scenario keeps them) and applied to those pages. A page without a token
(`viewer/`) shows the default preset.

Everything viser-specific lives here and in its collaborators (what reaches into viser's internals
only in `app.viewer.viser_adapter`): the page/token registry and viser's connect callbacks in
`app.viewer.pages`, one page's scene and playback in `app.viewer.session`, its GUI controls and
view settings in `app.viewer.gui`. The geometry and the material motion
come from `app.viewer.scene` and `app.viewer.scene_motion`, the physics from `core` through
the service's operating points. The HTTP routes are in `app/web/routes/viewer.py`.
"""

from __future__ import annotations

import collections
import logging
import secrets
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from typing import Any, Callable

from flipflow.core.scenario import Scenario

from ..api.limits import SharedLimit
from .scene_motion import SceneData
from ..api.service import OperatingPoint, compute_operating_point
from ..api.security import bearer_matches, origins, url_host
from ..api.settings import Settings
from .guard import ViewerGuard, page_key
from .pages import MAX_CACHED_SCENES, MAX_TOKENS, TOKEN_PATTERN, PageRegistry, _TokenScene  # noqa: F401
from .delivery import MAX_PENDING, PageDelivery  # noqa: F401
from .session import PageSession
from .viser_adapter import start_server, watch_connections

log = logging.getLogger("flipflow.viewer")

FPS = 30.0
CATCH_UP_PERIODS = 3  # a late tick is made up if the loop is less than this many periods behind
PAGE_ROUTE = "/viewer/page/"  # + <token>[/<key>]: the page and its websocket, on the main port
DEFAULT_PAGE_ROUTE = "/viewer/"  # the default scene's page; its websocket is /viewer



def scene_pusher() -> ThreadPoolExecutor:
    """The one thread that builds and pushes solves' 3D scenes (never the request's thread)."""
    return ThreadPoolExecutor(max_workers=1, thread_name_prefix="flipflow-viewer-scenes")

class Viewer(PageRegistry, PageDelivery):
    """The viser server of the 3D view (one per app), with per-page scenes.

    It binds to loopback (`host`); `port = 0` picks a free port, `port` then reports the real one."""

    def __init__(self, host: str = "127.0.0.1", port: int = 0, fps: float = FPS, settings: Settings | None = None,
                 solve: Callable[[Scenario], OperatingPoint] = compute_operating_point):
        """`solve` gives a scenario's operating point: the app passes its cached one (app.api.service)."""
        self.solve = solve
        self.host = host
        self.requested_port = int(port)
        self.fps = float(fps)
        self.settings = settings or Settings(viewer_host=host, viewer_port=port)
        self.scene_limits = SceneLimits(self.settings.viewer_scene_burst, self.settings.viewer_scene_per_s)
        # the bridged pages' sessions per client (app.viewer.bridge: viser sees them all as loopback)
        self.session_shares = SharedLimit(self.settings.viewer_max_sessions, self.settings.viewer_sessions_per_client)
        self._server: Any = None
        self._lock = threading.RLock()
        self._sessions: dict[int, PageSession] = {}
        self._paths: dict[int, str] = {}
        self._tokens: collections.OrderedDict[str, _TokenScene] = collections.OrderedDict()
        self._token_client: dict[str, str] = {}  # who set each remembered scene (for the per-client quota)
        self._cache: collections.OrderedDict[str, SceneData] = collections.OrderedDict()
        self._default: SceneData | None = None
        self._revision = 0
        self._pending: dict[str, tuple[Scenario, str, str, int]] = {}  # token -> the newest scene to push
        self._hidden: dict[str, None] = {}  # tokens whose dashboard tab is hidden (insertion-ordered set)
        self._pusher = scene_pusher()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._ticks: collections.deque[float] = collections.deque(maxlen=int(4 * fps) + 1)
        self.ticks_total = 0
        self.frames_total = 0
        self.max_tick_s = 0.0

    # lifetime -------------------------------------------------------------
    @property
    def running(self) -> bool:
        return self._server is not None

    @property
    def port(self) -> int:
        return int(self._server.get_port()) if self._server is not None else self.requested_port

    @classmethod
    def from_settings(cls, settings: Settings,
                      solve: Callable[[Scenario], OperatingPoint] = compute_operating_point) -> "Viewer":
        return cls(settings.viewer_host, settings.viewer_port, settings=settings, solve=solve)

    def page_origins(self) -> set[str]:
        """Origins whose pages may open the websocket on viser's own port: viser's page there (the
        dashboard's pages connect through the main port's bridge, which sends no Origin)."""
        return {self.origin(), *origins(self.settings, self.port)}

    def start(self) -> None:
        if self._server is not None:
            return
        s = self.settings
        guard = ViewerGuard(s.host_names, self.page_origins, s.viewer_max_message_bytes, s.viewer_max_sessions,
                            s.api_token)
        server = start_server(guard, self.host, self.requested_port, "flipflow 3D")
        server.gui.configure_theme(show_logo=False, show_share_button=False, dark_mode=False)
        server.scene.set_up_direction("+z")
        server.scene.configure_default_lights(True, cast_shadow=False)  # shadow passes: most of a frame's cost
        watch_connections(server, self._on_raw_connect, self._on_raw_disconnect)
        server.on_client_connect(self._on_client_connect)
        server.on_client_disconnect(self._on_client_disconnect)
        self._server = server
        self._stop.clear()
        self._thread = threading.Thread(target=self._loop, name="flipflow-viewer-animation", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        server, self._server = self._server, None
        self._stop.set()
        pusher, self._pusher = self._pusher, scene_pusher()  # scene pushes still queued are dropped
        pusher.shutdown(wait=False, cancel_futures=True)
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        with self._lock:
            self._sessions.clear()
            self._paths.clear()
        if server is not None:
            server.stop()

    def origin(self) -> str:
        """http://127.0.0.1:port of viser's own server (loopback: reached by the bridge and local tools)."""
        return f"http://{url_host(self.host.strip('[]'))}:{self.port}"

    def socket_url(self, path: str) -> str:
        """The websocket URL of `path` (/page/<token>[/<key>], or /) on viser's own server."""
        return self.origin().replace("http://", "ws://", 1) + path

    def page_url(self, token: str | None, authorization: str | None = None) -> str:
        """The root-relative URL (on the main port) an iframe loads to show the scene of `token` (None: the
        default scene); with FLIPFLOW_API_TOKEN and a matching `authorization`, it carries the page key."""
        if token is None:
            return DEFAULT_PAGE_ROUTE
        api_token = self.settings.api_token
        key = f"/{page_key(api_token, token)}" if api_token and bearer_matches(authorization, api_token) else ""
        return f"{PAGE_ROUTE}{token}{key}"

    def info(self, authorization: str | None = None) -> dict[str, Any]:
        """What the dashboard needs: a fresh page token and the iframe URL carrying it (root-relative:
        the page resolves it against its own base, so it keeps the page's scheme, host and prefix)."""
        token = new_token()
        with self._lock:
            clients = len(self._sessions)
        return {
            "enabled": True,
            "running": self.running,
            "token": token,
            "url": self.page_url(token, authorization),
            "url_template": PAGE_ROUTE + "{token}",
            "token_pattern": TOKEN_PATTERN,
            "scene_route": "/api/viewer/scene",
            "clients": clients,
            "updates_per_s": round(self.updates_per_s(), 2),
        }

    # animation loop --------------------------------------------------------
    def _loop(self) -> None:
        period = 1.0 / self.fps
        next_t = time.perf_counter()
        while not self._stop.is_set():
            start = time.perf_counter()
            with self._lock:
                sessions = list(self._sessions.values())
            sent = 0
            for s in sessions:
                try:
                    sent += bool(s.tick(start))
                except Exception:
                    log.exception("3D frame for client %s failed", s.client.client_id)
            end = time.perf_counter()
            with self._lock:
                self._ticks.append(end)
                self.ticks_total += 1
                self.frames_total += sent
                if sessions:
                    self.max_tick_s = max(self.max_tick_s, end - start)
            next_t += period
            delay = next_t - time.perf_counter()
            if delay < -CATCH_UP_PERIODS * period:  # far behind (stalled): restart the schedule, no burst
                next_t = time.perf_counter()
                delay = 0.0
            self._stop.wait(max(delay, 0.0))

    def updates_per_s(self) -> float:
        """Animation ticks per second over the last few seconds."""
        with self._lock:
            ticks = list(self._ticks)
        if len(ticks) < 2 or ticks[-1] == ticks[0]:
            return 0.0
        return (len(ticks) - 1) / (ticks[-1] - ticks[0])


def new_token() -> str:
    """A random page token (URL-safe, 22 characters)."""
    return secrets.token_urlsafe(16)


class SceneLimits:
    """Scene posts per client: a bucket of `burst` posts refilled at `per_s` posts per second."""

    MAX_CLIENTS = 4096

    def __init__(self, burst: int, per_s: float):
        self.burst, self.per_s = burst, per_s
        self._buckets: dict[str, tuple[float, float]] = {}
        self._lock = threading.Lock()

    def take(self, client: str) -> float:
        """0 if `client` may post now (and count it), else the seconds until it may."""
        now = time.monotonic()
        with self._lock:
            level, then = self._buckets.get(client, (float(self.burst), now))
            level = min(float(self.burst), level + (now - then) * self.per_s)
            allowed = level >= 1.0
            self._buckets[client] = (level - 1.0 if allowed else level, now)
            if len(self._buckets) > self.MAX_CLIENTS:  # forget the clients idle the longest
                for k in sorted(self._buckets, key=lambda c: self._buckets[c][1])[:self.MAX_CLIENTS // 2]:
                    del self._buckets[k]
        return 0.0 if allowed else (1.0 - level) / self.per_s


__all__ = ["Viewer", "new_token", "TOKEN_PATTERN"]
