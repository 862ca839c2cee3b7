"""One connected page of the 3D view: its scene nodes, its GUI (viser) and its playback state.

GUI values arrive over viser's websocket only type-converted, so every one is checked here
(`_bounded`) before it is used; the geometry and motion come from `app.scene3d`.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from typing import Any

import numpy as np

from . import scene3d
from .scene3d import NodeSpec
from .scene_motion import Particles, SceneData, Track

log = logging.getLogger("flipflow.viewer")

DEFAULT_SPEED = 0.05  # playback speed: fraction of real time (13.5 Hz is too fast to watch)
SPEED_RANGE = (0.01, 1.0)
EXAGGERATION_RANGE = (1.0, 1000.0)
DEFAULT_PARTICLES = 300
MAX_PARTICLES = 2000
DEFAULT_TRANSIENT_S = 3.0
TRANSIENT_RANGE_S = (0.2, 30.0)
TRANSIENT_SAMPLES_PER_PERIOD = 128
PARTICLE_SIZE = 0.005  # × arc length
# a page's view settings (what a share link keeps) and their defaults; exaggeration None: automatic
DEFAULT_SETTINGS: dict[str, Any] = {"exaggeration": None, "particles": DEFAULT_PARTICLES, "trajectories": True,
                                    "playback_speed": DEFAULT_SPEED, "with_impact": True,
                                    "transient_duration_s": DEFAULT_TRANSIENT_S}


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



class PageSession:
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
                self._build_particles(n)  # before the count changes: a reader of the count sees them built
                self.n_particles = n
            return self.n_particles

    # view settings ---------------------------------------------------------------
    def settings(self) -> dict[str, Any]:
        """The view settings of this page that differ from DEFAULT_SETTINGS (exaggeration: only one
        chosen by the user or a request, not the automatic one)."""
        with self.lock:
            now = {"exaggeration": self.exaggeration if self.exaggeration_from_user else None,
                   "particles": self.n_particles, "trajectories": self.show_trajectories,
                   "playback_speed": self.speed, "with_impact": self.with_impact,
                   "transient_duration_s": self.transient_s}
        return {k: v for k, v in now.items() if v != DEFAULT_SETTINGS[k]}

    def _take_settings(self, settings: dict[str, Any]) -> None:
        """Use the given settings (None: keep), bounded as the GUI's values are."""
        if settings.get("with_impact") is not None:
            self.with_impact = bool(settings["with_impact"])
        if settings.get("trajectories") is not None:
            self.show_trajectories = bool(settings["trajectories"])
        if settings.get("particles") is not None:
            self.n_particles = int(_bounded(settings["particles"], 0, MAX_PARTICLES, self.n_particles))
        if settings.get("playback_speed") is not None:
            self.set_speed(settings["playback_speed"])
        if settings.get("transient_duration_s") is not None:
            self.set_transient_duration(settings["transient_duration_s"])

    def _show_settings(self) -> None:
        """The GUI shows the settings in use (its callbacks then see the values already taken)."""
        values = {"with_impact": self.with_impact, "trajectories": self.show_trajectories,
                  "particles": self.n_particles, "speed": self.speed, "duration": self.transient_s,
                  "exaggeration": self.exaggeration}
        for name, value in values.items():
            if name in self.gui and self.gui[name].value != value:
                self.gui[name].value = value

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
                "settings": self.settings(),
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

