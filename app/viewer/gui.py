"""The GUI controls of a page of the 3D view and its view settings (a mixin of `PageSession`).

GUI values arrive over viser's websocket only type-converted, so every one is checked here
(`_bounded`) before it is used.
"""

from __future__ import annotations

import math
from typing import Any

DEFAULT_SPEED = 0.05  # playback speed: fraction of real time (13.5 Hz is too fast to watch)
SPEED_RANGE = (0.01, 1.0)
EXAGGERATION_RANGE = (1.0, 1000.0)
DEFAULT_PARTICLES = 300
MAX_PARTICLES = 2000
DEFAULT_TRANSIENT_S = 3.0
TRANSIENT_RANGE_S = (0.2, 30.0)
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


class PageControls:
    """A page's GUI (viser), the view settings it shows and the scenario summary."""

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
