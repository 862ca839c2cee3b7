"""One connected page of the 3D view: its scene nodes and its playback state.

Its GUI controls and view settings are in `app.viewer.gui` (`PageControls`); the geometry and
motion come from `app.viewer.scene`.
"""

from __future__ import annotations

import logging
import threading
import time
from typing import Any

import numpy as np

from . import scene as scene3d
from .scene import AUTO_EXCURSION, NodeSpec
from .scene_motion import Particles, SceneData, Track
from .gui import (DEFAULT_PARTICLES, DEFAULT_SETTINGS, DEFAULT_SPEED, DEFAULT_TRANSIENT_S, EXAGGERATION_RANGE,  # noqa: F401
                  MAX_PARTICLES, SPEED_RANGE, TRANSIENT_RANGE_S, PageControls, _bounded)

log = logging.getLogger("flipflow.viewer")

TRANSIENT_SAMPLES_PER_PERIOD = 128
PARTICLE_SIZE = 0.005  # × arc length
AUTO_PERCENT = round(100 * AUTO_EXCURSION)


class PagePlayback:
    """A page's playback: the transient from rest, the camera and the frame sent each tick (a mixin of
    `PageSession`)."""

    def _current_track(self) -> Track:
        assert self.scene is not None
        return self.transient if self.transient is not None else self.scene.track(self.with_impact)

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

    # animation ------------------------------------------------------------
    def tick(self, now: float) -> bool:
        """Advance the clock and send one frame; True if a frame was sent."""
        with self.lock:
            if self.closed or self.scene is None or self.lengths is None:
                return False
            if not self.shown:  # its dashboard tab is hidden: no frames, the clock stands still
                self.ticks_hidden += 1
                self.last_wall = None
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
                how = ("chosen" if self.exaggeration_from_user
                       else f"automatic: largest motion at most {AUTO_PERCENT:g} % of the deck")
                self.gui["status"].content = (f"t = {self.t:.3f} s · {mode}, {imp} impact  \n"
                                              f"motion drawn ×{k:g} ({how})")
            return True


class PageSession(PageControls, PagePlayback):
    """One connected page: its scene nodes, its GUI and its playback state."""

    def __init__(self, viewer: Any, client: Any, token: str | None):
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
        self.shown = viewer.token_shown(token)  # False while the dashboard's 3D tab is hidden: paused
        self.ticks_hidden = 0  # animation ticks skipped while hidden
        self.gui: dict[str, Any] = {}

    # scene ----------------------------------------------------------------
    def apply_scene(self, scene: SceneData, settings: dict[str, Any] | None = None,
                    reset_camera: bool = False) -> None:
        """Show `scene`: (re)create every node; `settings` (DEFAULT_SETTINGS' keys, None or absent:
        keep) change the page's view settings, the others stay."""
        settings = settings or {}
        with self.lock:
            if self.scene is not None and scene.revision < self.scene.revision:
                return  # an older scenario arriving late (connect racing a scene change)
            first = self.scene is None
            self.scene = scene
            self.transient = None
            self._take_settings(settings)
            exaggeration = settings.get("exaggeration")
            if exaggeration is not None:
                self.exaggeration_from_user = True
                k = exaggeration
            elif self.exaggeration_from_user:
                k = self.exaggeration
            else:
                k = scene.auto_exaggeration
            self.exaggeration = _bounded(k, *EXAGGERATION_RANGE, self.exaggeration)
            self._build_nodes()
            self._build_particles()
            self._refresh_lengths()
            self._show_settings()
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

    def _build_particles(self, n: int | None = None) -> None:
        """The flying particles of the scene: `n` of them (default: the session's count)."""
        scene = self.scene
        if scene is None:
            return
        n = self.n_particles if n is None else n
        api = self.client.scene
        p = scene.particles(n) if n > 0 else None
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

    def _refresh_lengths(self) -> None:
        if self.scene is None:
            return
        tr = self.scene.track(self.with_impact)
        step = max(1, tr.q.shape[1] // scene3d.PANEL_LENGTH_SAMPLES)
        self.lengths = self.scene.layout.panel_lengths(tr.q[:, ::step], self.exaggeration)
        self.dirty = True

    def set_shown(self, shown: bool) -> None:
        """Pause (hidden: no frames are sent) or resume the page; its clock resumes where it stopped."""
        with self.lock:
            self.shown = bool(shown)
            self.last_wall = None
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
                "settings": self.settings(),
                "frames_sent": self.frames_sent, "nodes": sorted(self.handles),
                "shown": self.shown, "ticks_hidden": self.ticks_hidden,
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
