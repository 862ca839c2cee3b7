"""The 3D view: a viser server with one scene and one GUI per connected page.

How a dashboard page gets its own scene
---------------------------------------
viser 1.1.1 does not pass the page URL to the server (viser issue #365), but
its client takes the websocket address from the page's `?websocket=` query
parameter and connects to exactly that URL, path included. The page token
therefore travels in the websocket path:

    iframe src = http://127.0.0.1:<port>/?websocket=ws://127.0.0.1:<port>/page/<token>

The viser HTTP server serves its client for `/`; the websocket handshake for
`/page/<token>` reaches the same server, and the viewer reads the path of that
handshake (viser's websocket layer keeps the raw connection per client id) to
attach the client to the token. `POST /api/viewer/scene {token, preset,
params, exaggeration?, with_impact?}` (see `viewer_router`) sets the scenario
of a token: it is solved once, remembered for the token (so an iframe that
connects later, or reconnects, gets it) and pushed to every page connected
with that token. A page without a token shows the default preset.

Everything viser-specific lives here; the geometry and the material motion
come from `app.scene3d`, the physics from `core`.
"""

from __future__ import annotations

import collections
import json
import logging
import math
import re
import secrets
import threading
import time
import warnings
from dataclasses import dataclass
from typing import Any, Callable, Optional

import numpy as np
from fastapi import APIRouter
from pydantic import Field

from core.scenario import Scenario, default_preset_name, resolve

from . import scene3d
from .errors import ApiError
from .schemas import ScenarioRequest
from .service import Gate, OperatingPoint, compute_operating_point, resolve_request, run_model
from .scene3d import NodeSpec
from .scene_motion import Particles, SceneData, Track, build_scene_data


log = logging.getLogger("flipflow.viewer")
# A frame in flight while a page closes is queued on a connection viser has already closed; it is
# dropped, which is what we want. viser warns about it; that warning is noise here.
warnings.filterwarnings("ignore", message=r"Queued a \w+ on a closed connection", category=UserWarning)

TOKEN_PATTERN = r"^[A-Za-z0-9_-]{8,64}$"
PAGE_PATH = re.compile(r"^/page/([A-Za-z0-9_-]{8,64})/?(?:\?.*)?$")
FPS = 30.0
CATCH_UP_PERIODS = 3  # a late tick is made up if the loop is less than this many periods behind
MAX_TOKENS = 512
MAX_CACHED_SCENES = 32
DEFAULT_SPEED = 0.05  # playback speed: fraction of real time (13.5 Hz is too fast to watch)
SPEED_RANGE = (0.01, 1.0)
EXAGGERATION_RANGE = (1.0, 1000.0)
DEFAULT_PARTICLES = 300
MAX_PARTICLES = 2000
DEFAULT_TRANSIENT_S = 3.0
TRANSIENT_RANGE_S = (0.2, 30.0)
TRANSIENT_SAMPLES_PER_PERIOD = 128
PARTICLE_SIZE = 0.005  # × arc length


def _bounded(value: Any, lo: float, hi: float, fallback: float) -> float:
    """`value` as a float clipped to [lo, hi]; `fallback` if it is not a finite number.

    GUI values arrive over viser's websocket only type-converted: the sliders' and number
    boxes' min/max hold in the browser alone, and NaN or ±inf pass as floats."""
    try:
        v = float(value)
    except (TypeError, ValueError, OverflowError):
        return fallback
    if not math.isfinite(v):
        return fallback
    return min(max(v, lo), hi)


def _url_host(host: str) -> str:
    """The host a browser on this machine should use for a bind address."""
    if host in ("", "0.0.0.0"):
        return "127.0.0.1"
    if host == "::":
        return "[::1]"
    return f"[{host}]" if ":" in host and not host.startswith("[") else host


@dataclass
class _TokenScene:
    scene: SceneData
    exaggeration: float | None
    with_impact: bool | None
    revision: int
    updated: float


class _Session:
    """One connected page: its scene nodes, its GUI and its playback state."""

    def __init__(self, viewer: "Viewer", client: Any, token: str | None):
        self.viewer = viewer
        self.client = client
        self.token = token
        self.lock = threading.RLock()
        self.scene: SceneData | None = None
        self.handles: dict[str, Any] = {}
        self.particles: Particles | None = None
        self.lengths: np.ndarray | None = None
        self.transient: Track | None = None
        self.playing = True
        self.speed = DEFAULT_SPEED
        self.exaggeration = 1.0
        self.exaggeration_from_user = False
        self.with_impact = True
        self.n_particles = DEFAULT_PARTICLES
        self.transient_s = DEFAULT_TRANSIENT_S
        self.show_trajectories = True
        self.t = 0.0
        self.last_wall: float | None = None
        self.dirty = True
        self.frames_sent = 0
        self.connected_at = time.time()
        self._last_status = 0.0
        self.closed = False  # the page's websocket is gone: send nothing more
        self.gui: dict[str, Any] = {}

    # GUI ------------------------------------------------------------------
    def build_gui(self) -> None:
        gui = self.client.gui
        with gui.add_folder("Playback"):
            play = gui.add_checkbox("Play", True, hint="pause or resume the animation")
            speed = gui.add_slider("Speed (× real time)", min=SPEED_RANGE[0], max=SPEED_RANGE[1], step=0.01,
                                   initial_value=DEFAULT_SPEED, hint="1 = real time; the excitation runs at n/60 Hz")
            status = gui.add_markdown("")
        with gui.add_folder("Motion"):
            exag = gui.add_slider("Exaggeration ×", min=EXAGGERATION_RANGE[0], max=EXAGGERATION_RANGE[1], step=1.0,
                                  initial_value=1.0,
                                  hint="scales every displacement and the rotation φ; the real motion is mm")
            auto = gui.add_button("Auto exaggeration")
            impact = gui.add_checkbox("With material impact", True,
                                      hint="steady state with or without the impact force and moment")
            duration = gui.add_number("Transient duration [s]", DEFAULT_TRANSIENT_S, min=TRANSIENT_RANGE_S[0],
                                      max=TRANSIENT_RANGE_S[1], step=0.1)
            transient = gui.add_button("Play transient from rest")
            steady = gui.add_button("Back to steady state")
        with gui.add_folder("Material"):
            count = gui.add_slider("Particles", min=0, max=MAX_PARTICLES, step=10,
                                   initial_value=DEFAULT_PARTICLES, hint="launches drawn from the impact model")
            traj = gui.add_checkbox("Show trajectories", True)
        with gui.add_folder("Scenario"):
            summary = gui.add_markdown("")
        self.gui = {"play": play, "speed": speed, "status": status, "exaggeration": exag, "auto": auto,
                    "with_impact": impact, "duration": duration, "transient": transient, "steady": steady,
                    "particles": count, "trajectories": traj, "summary": summary}

        @play.on_update
        def _(_: Any) -> None:
            with self.lock:
                self.playing = bool(play.value)
                self.last_wall = None

        @speed.on_update
        def _(_: Any) -> None:
            with self.lock:
                raw = speed.value
                self._echo(speed, raw, self.set_speed(raw))

        @exag.on_update
        def _(event: Any) -> None:
            with self.lock:
                if event.client is not None:
                    self.exaggeration_from_user = True
                raw = exag.value
                self.set_exaggeration(raw)
                self._echo(exag, raw, self.exaggeration)

        @auto.on_click
        def _(_: Any) -> None:
            with self.lock:
                self.exaggeration_from_user = False
                if self.scene is not None:
                    self.set_exaggeration(self.scene.auto_exaggeration, update_gui=True)

        @impact.on_update
        def _(_: Any) -> None:
            with self.lock:
                if bool(impact.value) != self.with_impact:
                    self.with_impact = bool(impact.value)
                    self.transient = None
                    self._refresh_lengths()
                    self.update_summary()

        @duration.on_update
        def _(_: Any) -> None:
            with self.lock:
                raw = duration.value
                self._echo(duration, raw, self.set_transient_duration(raw))

        @transient.on_click
        def _(_: Any) -> None:
            self.start_transient(duration.value)

        @steady.on_click
        def _(_: Any) -> None:
            with self.lock:
                self.transient = None
                self.dirty = True

        @count.on_update
        def _(_: Any) -> None:
            with self.lock:
                raw = count.value
                self._echo(count, raw, self.set_particle_count(raw))

        @traj.on_update
        def _(_: Any) -> None:
            with self.lock:
                self.show_trajectories = bool(traj.value)
                h = self.handles.get("/material/trajectories")
                if h is not None:
                    h.visible = self.show_trajectories and self.particles is not None and self.particles.count > 0

    # GUI values, checked on the server -----------------------------------------
    @staticmethod
    def _echo(handle: Any, raw: Any, used: float) -> None:
        """Show the value in use on the GUI when it differs from the one that arrived (clipped,
        or not finite and ignored). In-range values are never written back, so a drag is left alone."""
        try:
            same = float(raw) == used
        except (TypeError, ValueError, OverflowError):
            same = False
        if not same:
            handle.value = used  # viser casts to the handle's type; its callbacks then see `used`

    def set_speed(self, value: Any) -> float:
        """Playback speed within the slider's range; a non-finite value keeps the current one."""
        with self.lock:
            self.speed = _bounded(value, *SPEED_RANGE, self.speed)
            return self.speed

    def set_transient_duration(self, value: Any) -> float:
        """Duration of the next transient within the number box's range (non-finite: unchanged)."""
        with self.lock:
            self.transient_s = _bounded(value, *TRANSIENT_RANGE_S, self.transient_s)
            return self.transient_s

    def set_particle_count(self, value: Any) -> int:
        """Number of particles within [0, MAX_PARTICLES] (non-finite: unchanged); rebuilds them on a change."""
        with self.lock:
            n = int(_bounded(value, 0, MAX_PARTICLES, self.n_particles))
            if n != self.n_particles:
                self.n_particles = n
                self._build_particles()
            return self.n_particles

    # scene ----------------------------------------------------------------
    def apply_scene(self, scene: SceneData, exaggeration: float | None = None,
                    with_impact: bool | None = None, reset_camera: bool = False) -> None:
        """Show `scene`: (re)create every node, keep the page's playback settings."""
        with self.lock:
            if self.scene is not None and scene.revision < self.scene.revision:
                return  # an older scenario arriving late (connect racing a scene change)
            first = self.scene is None
            self.scene = scene
            self.transient = None
            if with_impact is not None and with_impact != self.with_impact:
                self.with_impact = bool(with_impact)
                if "with_impact" in self.gui:
                    self.gui["with_impact"].value = self.with_impact
            if exaggeration is not None:
                self.exaggeration_from_user = True
                k = exaggeration
            elif self.exaggeration_from_user:
                k = self.exaggeration
            else:
                k = scene.auto_exaggeration
            self.exaggeration = k = _bounded(k, *EXAGGERATION_RANGE, self.exaggeration)
            if "exaggeration" in self.gui:
                self.gui["exaggeration"].value = k
            self._build_nodes()
            self._build_particles()
            self._refresh_lengths()
            self.update_summary()
            self.dirty = True
        if first or reset_camera:
            self.reset_camera()

    def _build_nodes(self) -> None:
        scene = self.scene
        assert scene is not None
        api = self.client.scene
        for spec in scene.layout.node_specs():
            self.handles[spec.name] = _add_node(api, spec)

    def _build_particles(self) -> None:
        scene = self.scene
        if scene is None:
            return
        api = self.client.scene
        p = scene.particles(self.n_particles) if self.n_particles > 0 else None
        self.particles = p
        d = scene.layout.dims
        t = d.line_thickness
        if p is None or p.count == 0:
            pts = np.zeros((1, 3), dtype=np.float32)
            self.handles["/material/particles"] = api.add_point_cloud(
                "/material/particles", pts, scene3d.PARTICLE_COLOR, point_size=PARTICLE_SIZE * d.arc_length,
                point_shape="circle", precision="float32", visible=False)
            self.handles["/material/trajectories"] = api.add_line_segments(
                "/material/trajectories", np.zeros((1, 2, 3)), scene3d.TRAJECTORY_COLOR, thickness=0.35 * t,
                visible=False)
        else:
            self.handles["/material/particles"] = api.add_point_cloud(
                "/material/particles", p.positions(self.t).astype(np.float32), scene3d.PARTICLE_COLOR,
                point_size=PARTICLE_SIZE * d.arc_length, point_shape="circle", precision="float32")
            self.handles["/material/trajectories"] = api.add_line_segments(
                "/material/trajectories", p.trajectories(), scene3d.TRAJECTORY_COLOR, thickness=0.35 * t,
                visible=self.show_trajectories)
        self.dirty = True

    def _current_track(self) -> Track:
        assert self.scene is not None
        return self.transient if self.transient is not None else self.scene.track(self.with_impact)

    def _refresh_lengths(self) -> None:
        if self.scene is None:
            return
        tr = self.scene.track(self.with_impact)
        step = max(1, tr.q.shape[1] // scene3d.PANEL_LENGTH_SAMPLES)
        self.lengths = self.scene.layout.panel_lengths(tr.q[:, ::step], self.exaggeration)
        self.dirty = True

    def set_exaggeration(self, k: Any, update_gui: bool = False) -> None:
        """Exaggeration within the slider's range; a non-finite value keeps the current one."""
        with self.lock:
            k = _bounded(k, *EXAGGERATION_RANGE, self.exaggeration)
            if k != self.exaggeration or update_gui:
                self.exaggeration = k
                self._refresh_lengths()
                self.update_summary()
            if update_gui and "exaggeration" in self.gui:
                self.gui["exaggeration"].value = k

    def start_transient(self, duration: Any) -> None:
        """Play the response from rest for `duration` seconds (clipped to the number box's range;
        non-finite: the last valid duration)."""
        with self.lock:
            if self.scene is None:
                return
            duration = self.set_transient_duration(duration)
            scene, with_impact = self.scene, self.with_impact
        track = scene.transient(with_impact, duration, TRANSIENT_SAMPLES_PER_PERIOD)
        with self.lock:
            if self.scene is scene and self.with_impact == with_impact:
                self.transient = track
                self.t = 0.0
                self.last_wall = None
                self.dirty = True

    def reset_camera(self) -> None:
        if self.scene is None:
            return
        lo, hi = self.scene.layout.bounds()
        span = float(np.max(hi - lo))
        # aim right of the machine's centre: the control panel covers the right of the canvas
        c = 0.5 * (lo + hi) + np.array([0.15 * span, 0.0, 0.0])
        try:
            # viser moves look_at along with position, so position goes first
            self.client.camera.position = tuple(c + span * np.array([0.2, -1.05, 0.45]))
            self.client.camera.look_at = tuple(c)
        except Exception:  # the camera may not be known yet; viser then keeps its default
            log.debug("camera not set", exc_info=True)

    def update_summary(self) -> None:
        s = self.scene
        if s is None or "summary" not in self.gui:
            return
        a = s.summary()["amplitude"]
        row = "| {} | {:.3f} | {:.3f} |"
        lines = [f"**{s.preset}** · n = {s.scenario.speed_rpm:g} rpm ({s.omega / (2 * math.pi):.3f} Hz)",
                 f"B = {s.steady.B * 1e3:.3f} mm, ψ = {s.steady.psi:.4f} rad",
                 "", "| amplitude | without impact | with impact |", "|---|---|---|"]
        for key in ("x1_mm", "y1_mm", "x2_mm", "y2_mm"):
            lines.append(row.format(key.replace("_mm", " [mm]"), a["without_impact"][key], a["with_impact"][key]))
        lines.append("| φ [mrad] | {:.3f} | {:.3f} |".format(a["without_impact"]["phi_rad"] * 1e3,
                                                            a["with_impact"]["phi_rad"] * 1e3))
        d = s.layout.dims
        n = self.particles.count if self.particles is not None else 0
        lines += ["", f"drawn ×{self.exaggeration:g} (auto ×{s.auto_exaggeration:g}); "
                      f"{d.n_panels} panels of {d.panel_arc * 1e3:.0f} mm, deck {d.arc_length:.2f} m × "
                      f"{d.width:.2f} m (assumed width); {n} flying particles"]
        if self.particles is not None and self.n_particles > 0 and n == 0:
            lines.append("the material never leaves the deck")
        self.gui["summary"].content = "\n".join(lines)

    # animation ------------------------------------------------------------
    def tick(self, now: float) -> bool:
        """Advance the clock and send one frame; True if a frame was sent."""
        with self.lock:
            if self.closed or self.scene is None or self.lengths is None:
                return False
            if self.playing:
                if self.last_wall is not None:
                    self.t += (now - self.last_wall) * self.speed
                self.last_wall = now
            elif not self.dirty:
                return False
            else:
                self.last_wall = None
            if self.transient is not None and self.t > self.transient.duration:
                self.transient = None  # the transient has (nearly) reached the steady state
            scene, k = self.scene, self.exaggeration
            q = self._current_track().at(self.t)
            fs = scene.layout.frame(q, k, self.t, self.lengths, scene.omega)
            h = self.handles
            with self.client.atomic():
                for name, (pos, wxyz) in fs.poses.items():
                    node = h[name]
                    node.position = pos
                    node.wxyz = wxyz
                for name, pts in fs.points.items():
                    if name == "/deck/panels":
                        h[name].vertices = pts
                    else:
                        h[name].points = pts
                if self.particles is not None and self.particles.count > 0:
                    h["/material/particles"].points = self.particles.positions(self.t).astype(np.float32)
            self.dirty = False
            self.frames_sent += 1
            if now - self._last_status > 0.5 and "status" in self.gui:
                self._last_status = now
                mode = "transient from rest" if self.transient is not None else "steady state"
                imp = "with" if self.with_impact else "without"
                self.gui["status"].content = f"t = {self.t:.3f} s · {mode}, {imp} impact"
            return True

    def info(self) -> dict[str, Any]:
        with self.lock:
            return {
                "client_id": int(self.client.client_id), "token": self.token,
                "revision": self.scene.revision if self.scene else None,
                "preset": self.scene.preset if self.scene else None,
                "exaggeration": self.exaggeration, "with_impact": self.with_impact,
                "playing": self.playing, "speed": self.speed, "t": self.t,
                "transient": self.transient is not None,
                "particles": self.particles.count if self.particles is not None else 0,
                "frames_sent": self.frames_sent, "nodes": sorted(self.handles),
            }


def _add_node(api: Any, spec: NodeSpec) -> Any:
    """One NodeSpec as a viser scene node."""
    p = dict(spec.props)
    if spec.kind == "frame":
        return api.add_frame(spec.name, show_axes=p.get("show_axes", False),
                             position=p.get("position", (0.0, 0.0, 0.0)))
    if spec.kind == "segments":
        return api.add_line_segments(spec.name, np.asarray(p["points"], dtype=np.float32), p["colors"],
                                     thickness=float(p.get("thickness", 0.01)))
    if spec.kind == "mesh":
        return api.add_mesh_simple(spec.name, np.asarray(p["vertices"], dtype=np.float32),
                                   np.asarray(p["faces"], dtype=np.uint32), color=p["color"],
                                   side=p.get("side", "front"), flat_shading=False)
    if spec.kind == "icosphere":
        return api.add_icosphere(spec.name, radius=float(p["radius"]), color=p["color"],
                                 position=p.get("position", (0.0, 0.0, 0.0)), subdivisions=2)
    if spec.kind == "grid":
        return api.add_grid(spec.name, width=float(p["width"]), height=float(p["height"]), plane=p["plane"],
                            cell_size=float(p["cell_size"]), section_size=float(p["section_size"]),
                            position=p["position"])
    if spec.kind == "label":
        return api.add_label(spec.name, p["text"], position=p["position"])
    raise ValueError(f"unknown node kind {spec.kind!r}")


class Viewer:
    """The viser server of the 3D view (one per app), with per-page scenes.

    `port = 0` picks a free port; `info()` then reports the real one."""

    def __init__(self, host: str = "127.0.0.1", port: int = 8080, fps: float = FPS,
                 solve: "Callable[[Scenario], OperatingPoint]" = compute_operating_point):
        """`solve` gives a scenario's operating point: the app passes its cached one (app.service)."""
        self.solve = solve
        self.host = host
        self.requested_port = int(port)
        self.fps = float(fps)
        self._server: Any = None
        self._lock = threading.RLock()
        self._sessions: dict[int, _Session] = {}
        self._paths: dict[int, str] = {}
        self._tokens: collections.OrderedDict[str, _TokenScene] = collections.OrderedDict()
        self._cache: collections.OrderedDict[str, SceneData] = collections.OrderedDict()
        self._default: SceneData | None = None
        self._revision = 0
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

    def start(self) -> None:
        if self._server is not None:
            return
        import viser

        server = viser.ViserServer(host=self.host, port=self.requested_port, label="flipflow 3D", verbose=False)
        server.gui.configure_theme(show_logo=False, show_share_button=False, dark_mode=False)
        server.scene.set_up_direction("+z")
        ws = server._websock_server  # viser's websocket layer: the only place the handshake path is kept
        ws.on_client_connect(self._on_raw_connect)
        ws.on_client_disconnect(self._on_raw_disconnect)
        server.on_client_connect(self._on_client_connect)
        server.on_client_disconnect(self._on_client_disconnect)
        self._server = server
        self._stop.clear()
        self._thread = threading.Thread(target=self._loop, name="flipflow-viewer-animation", daemon=True)
        self._thread.start()

    def stop(self) -> None:
        server, self._server = self._server, None
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        with self._lock:
            self._sessions.clear()
            self._paths.clear()
        if server is not None:
            server.stop()

    def origin(self) -> str:
        """http://host:port of the viewer (for the dashboard's CSP frame-src / connect-src)."""
        return f"http://{_url_host(self.host)}:{self.port}"

    def page_url(self, token: str | None) -> str:
        """The URL an iframe loads to show the scene of `token` (None: the default scene)."""
        base = self.origin() + "/"
        if token is None:
            return base
        ws = self.origin().replace("http://", "ws://", 1)
        return f"{base}?websocket={ws}/page/{token}"

    def info(self) -> dict[str, Any]:
        """What the dashboard needs: a fresh page token and the iframe URL carrying it."""
        token = new_token()
        ws = self.origin().replace("http://", "ws://", 1)
        with self._lock:
            clients = len(self._sessions)
        return {
            "enabled": True,
            "running": self.running,
            "host": self.host,
            "port": self.port,
            "origin": self.origin(),
            "token": token,
            "url": self.page_url(token),
            "url_template": f"{self.origin()}/?websocket={ws}/page/{{token}}",
            "token_pattern": TOKEN_PATTERN,
            "scene_route": "/api/viewer/scene",
            "clients": clients,
            "updates_per_s": round(self.updates_per_s(), 2),
        }

    # scenarios --------------------------------------------------------------
    def scene_for(self, scenario: Scenario, preset: str) -> SceneData:
        """The solved scene of a scenario (cached by its full parameter set)."""
        key = json.dumps([preset, scenario.model_dump()], sort_keys=True)
        with self._lock:
            hit = self._cache.get(key)
            if hit is not None:
                self._cache.move_to_end(key)
                return hit
        data = build_scene_data(self.solve(scenario), preset)
        with self._lock:
            self._cache[key] = data
            while len(self._cache) > MAX_CACHED_SCENES:
                self._cache.popitem(last=False)
        return data

    def default_scene(self) -> SceneData:
        if self._default is None:
            name = default_preset_name()
            self._default = self.scene_for(resolve(name), name)
        return self._default

    def set_scenario(self, token: str, scenario: Scenario, preset: str, exaggeration: float | None = None,
                     with_impact: bool | None = None) -> dict[str, Any]:
        """Remember the scenario of a page token and push it to the pages connected with it."""
        if not re.match(TOKEN_PATTERN, token):
            raise ValueError("token must match " + TOKEN_PATTERN)
        base = self.scene_for(scenario, preset)
        with self._lock:
            self._revision += 1
            revision = self._revision
        scene = SceneData(base.scenario, base.preset, base.model, base.steady, base.solve, base.layout, base.tracks,
                          base.auto_exaggeration, revision)
        with self._lock:
            self._tokens[token] = _TokenScene(scene, exaggeration, with_impact, revision, time.time())
            self._tokens.move_to_end(token)
            while len(self._tokens) > MAX_TOKENS:
                self._tokens.popitem(last=False)
            targets = [s for s in self._sessions.values() if s.token == token]
        for s in targets:
            with self._lock:
                current = self._tokens.get(token)
            if current is None or current.revision != revision:
                break  # a newer request for this token has taken over
            s.apply_scene(scene, exaggeration, with_impact)
        return {"token": token, "revision": revision, "clients": len(targets), "summary": scene.summary()}

    def set_scene(self, token: str, preset: str | None = None, params: dict[str, Any] | None = None,
                  exaggeration: float | None = None, with_impact: bool | None = None) -> dict[str, Any]:
        """`set_scenario` from a preset name and overrides (raises core's validation errors)."""
        name = preset or default_preset_name()
        return self.set_scenario(token, resolve(name, params), name, exaggeration, with_impact)

    def scene_state(self, token: str) -> dict[str, Any] | None:
        with self._lock:
            ts = self._tokens.get(token)
            sessions = [s for s in self._sessions.values() if s.token == token]
        if ts is None and not sessions:
            return None
        return {"token": token, "revision": ts.revision if ts else None,
                "summary": ts.scene.summary() if ts else None,
                "exaggeration": ts.exaggeration if ts else None, "with_impact": ts.with_impact if ts else None,
                "clients": [s.info() for s in sessions]}

    def sessions(self) -> list[dict[str, Any]]:
        with self._lock:
            sessions = list(self._sessions.values())
        return [s.info() for s in sessions]

    def session(self, client_id: int) -> _Session | None:
        with self._lock:
            return self._sessions.get(client_id)

    # viser callbacks ----------------------------------------------------------
    def _on_raw_connect(self, conn: Any) -> None:
        try:
            raw = self._server._websock_server._live_connections.get(conn.client_id)
            path = raw.request.path if raw is not None and raw.request is not None else ""
        except Exception:  # viser internals moved: fall back to the default scene
            path = ""
        with self._lock:
            self._paths[conn.client_id] = path

    def _on_raw_disconnect(self, conn: Any) -> None:
        with self._lock:
            self._paths.pop(conn.client_id, None)
            session = self._sessions.get(conn.client_id)
        if session is not None:
            session.closed = True

    def _token_of(self, client_id: int) -> str | None:
        with self._lock:
            path = self._paths.get(client_id, "")
        m = PAGE_PATH.match(path or "")
        return m.group(1) if m else None

    def _on_client_connect(self, client: Any) -> None:
        token = self._token_of(client.client_id)
        session = _Session(self, client, token)
        with self._lock:
            self._sessions[client.client_id] = session
        try:
            session.build_gui()
            with self._lock:
                ts = self._tokens.get(token) if token else None
            if ts is not None:
                session.apply_scene(ts.scene, ts.exaggeration, ts.with_impact)
            else:
                session.apply_scene(self.default_scene())
        except Exception:
            log.exception("building the 3D scene for client %s failed", client.client_id)
            raise

    def _on_client_disconnect(self, client: Any) -> None:
        with self._lock:
            self._sessions.pop(client.client_id, None)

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


# --- HTTP route ---------------------------------------------------------------

class ViewerSceneRequest(ScenarioRequest):
    """POST /api/viewer/scene: the scenario (preset + params, as everywhere) of one page token."""

    token: str = Field(..., pattern=TOKEN_PATTERN, description="page token from GET /api/viewer")
    exaggeration: Optional[float] = Field(None, ge=1, le=1000, description="motion exaggeration factor")
    with_impact: Optional[bool] = Field(None, description="show the steady state with (or without) impact")


def viewer_router(viewer: Viewer, gate: "Gate | None" = None) -> APIRouter:
    """POST /api/viewer/scene (set a page's scenario) and GET /api/viewer/scene/{token}.

    Setting a scene needs its operating point (from the service's cache, else solved), so it passes
    the app's solve gate like the other solving routes: when the gate is full it answers 503 with
    Retry-After instead of queueing the solve. A router built on its own gets a gate of its own."""
    gate = gate or Gate(1, "other solves")
    r = APIRouter()

    @r.post("/api/viewer/scene")
    def set_scene(req: ViewerSceneRequest) -> dict[str, Any]:
        scenario, name = resolve_request(req)
        with gate.held():
            return run_model(lambda: viewer.set_scenario(req.token, scenario, name, req.exaggeration,
                                                         req.with_impact))

    @r.get("/api/viewer/scene/{token}")
    def get_scene(token: str) -> dict[str, Any]:
        if not re.match(TOKEN_PATTERN, token):
            raise ApiError(422, "token: must match " + TOKEN_PATTERN,
                           [{"field": "token", "reason": "must match " + TOKEN_PATTERN}])
        state = viewer.scene_state(token)
        if state is None:
            raise ApiError(404, f"no scene set for token {token!r}")
        return state

    return r


__all__ = ["Viewer", "viewer_router", "new_token", "HeadlessClient", "TOKEN_PATTERN"]


# --- a headless viser client (tests, benchmarks, smoke checks) -------------------

class HeadlessClient:
    """Connects to the viewer like a browser page does, without rendering.

    It opens the websocket of a page token with viser's subprotocol, sends one
    camera message (viser registers a client only after its first camera
    message), then reads and counts everything the server streams."""

    def __init__(self, ws_url: str, timeout: float = 10.0):
        self.ws_url = ws_url
        self.timeout = timeout
        self.messages = 0
        self.bytes = 0
        self._stop = threading.Event()
        self._ready = threading.Event()
        self._thread: threading.Thread | None = None
        self._ws: Any = None
        self._send_lock = threading.Lock()
        self.error: BaseException | None = None

    def __enter__(self) -> "HeadlessClient":
        self.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="flipflow-headless-client", daemon=True)
        self._thread.start()
        if not self._ready.wait(self.timeout):
            raise TimeoutError(f"could not connect to {self.ws_url}")
        if self.error is not None:
            raise self.error

    def _run(self) -> None:
        import msgspec
        import viser
        from viser import _messages
        from websockets.sync.client import connect

        try:
            ws = connect(self.ws_url, subprotocols=[f"viser-v{viser.__version__}"], max_size=None,
                         open_timeout=self.timeout)
        except BaseException as exc:  # noqa: BLE001 - reported to start()
            self.error = exc
            self._ready.set()
            return
        try:
            cam = _messages.ViewerCameraMessage(
                wxyz=(1.0, 0.0, 0.0, 0.0), position=(0.0, -10.0, 2.0), fov=1.0, near=0.01, far=1000.0,
                image_height=480, image_width=640, look_at=(0.0, 0.0, 0.0), up_direction=(0.0, 0.0, 1.0))
            ws.send(msgspec.msgpack.encode(cam.as_serializable_dict()))
            self._ws = ws
            self._ready.set()
            while not self._stop.is_set():
                try:
                    data = ws.recv(timeout=0.2)
                except TimeoutError:
                    continue
                self.messages += 1
                self.bytes += len(data)
        except BaseException as exc:  # noqa: BLE001
            if not self._stop.is_set():
                self.error = exc
        finally:
            self._ready.set()
            try:
                ws.close()
            except Exception:
                pass

    def send(self, message: Any) -> None:
        """Send one viser message (e.g. a GuiUpdateMessage) as a page would."""
        import msgspec

        if self._ws is None:
            raise RuntimeError("not connected")
        with self._send_lock:
            self._ws.send(msgspec.msgpack.encode(message.as_serializable_dict()))

    def send_gui_value(self, handle: Any, value: Any) -> None:
        """Send a new value of a GUI input, exactly as the browser's GUI does (no range check)."""
        from viser import _messages

        self.send(_messages.GuiUpdateMessage(handle._impl.uuid, {"value": value}))

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
