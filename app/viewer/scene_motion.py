"""The material's flights and the scene of one solved operating point for the 3D view (pure numpy).

`app.viewer.scene` lays out the machine; this module adds what moves: the steady tracks sampled
for playback, the material particles launched by the impact model (eqs 20-28), the transient
from rest, and the summary the viewer shows (the API's own figures of the same operating point).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from flipflow.core.impact import ImpactInputs, flight_time, launch
from flipflow.core.matrices import DOFS
from flipflow.core.presentation import dof_factor, series_key
from flipflow.core.si import G_M_S2
from flipflow.core.transient import from_rest

from .scene import TRAJECTORY_SEGMENTS, MachineLayout, to_world

# --- material -----------------------------------------------------------------

def halton(i: np.ndarray, base: int) -> np.ndarray:
    """Radical inverse of the integers i in `base` (low-discrepancy, prefix-stable)."""
    i = np.asarray(i, dtype=np.int64).copy()
    f = np.ones(i.shape)
    r = np.zeros(i.shape)
    while np.any(i > 0):
        f = f / base
        r = r + f * (i % base)
        i = i // base
    return r


@dataclass(frozen=True)
class Particles:
    """Material particles on their flights (absolute 2D relative to the centroid; SI)."""

    alpha: np.ndarray  # arc element [rad]
    tau: np.ndarray  # launch time of the impact formulas [s]
    t_launch: np.ndarray  # launch time on the response's clock, τ - ψ/ω mod T [s]
    lateral: np.ndarray  # position across the deck [m]
    v0: np.ndarray
    theta: np.ndarray
    t2: np.ndarray  # flight time, core.impact.flight_time [s]
    start: np.ndarray  # (N, 2) launch point P(α)
    landing: np.ndarray  # (N, 2)
    cycle: np.ndarray  # relaunch period T·ceil(t2/T) [s]
    period: float
    candidates: int  # (α, τ) pairs tried
    g: float = G_M_S2

    @property
    def count(self) -> int:
        return int(self.alpha.shape[0])

    def position_2d(self, s: np.ndarray) -> np.ndarray:
        """Points on every particle's parabola at flight times s (N,) or (N, m)."""
        s = np.asarray(s, dtype=float)
        v0, th = self.v0, self.theta
        if s.ndim == 2:
            v0, th = v0[:, None], th[:, None]
            start = self.start[:, None, :]
        else:
            start = self.start
        dx = v0 * np.cos(th) * s
        dy = v0 * np.sin(th) * s - 0.5 * self.g * s * s
        return start + np.stack([dx, dy], axis=-1)

    def positions(self, t: float) -> np.ndarray:
        """World positions (N, 3) at response time t."""
        if self.count == 0:
            return np.zeros((0, 3))
        age = np.mod(t - self.t_launch, self.cycle)
        p = self.position_2d(np.minimum(age, self.t2))
        return to_world(p, self.lateral)

    def trajectories(self, segments: int = TRAJECTORY_SEGMENTS) -> np.ndarray:
        """Each flight as a polyline of `segments` pieces, world (N·segments, 2, 3)."""
        if self.count == 0:
            return np.zeros((0, 2, 3))
        s = self.t2[:, None] * np.linspace(0.0, 1.0, segments + 1)[None, :]
        p = to_world(self.position_2d(s), self.lateral[:, None])
        return np.stack([p[:, :-1], p[:, 1:]], axis=2).reshape(-1, 2, 3)


def make_particles(layout: MachineLayout, inputs: ImpactInputs, psi: float, n: int,
                   max_candidates_per_particle: int = 50) -> Particles:
    """The first n flying (α, τ) pairs of a 3-D Halton sequence over [0, δ] × [0, T) × width.

    Deterministic and prefix-stable: raising n keeps the particles already shown.
    Elements that do not fly (α + θ outside (0, π), t2 <= 0) are skipped."""
    T = 2 * math.pi / inputs.omega
    budget = max(n * max_candidates_per_particle, 64)
    keep: list[np.ndarray] = []
    found = 0
    tried = 0
    block = max(4 * n, 256)
    while found < n and tried < budget:
        idx = np.arange(tried + 1, tried + 1 + block)
        tried += block
        alpha = inputs.delta * halton(idx, 2)
        tau = T * halton(idx, 3)
        L = launch(tau, inputs)
        ok = (L.v0 > 0) & (alpha > L.flying_lo) & (alpha < L.flying_hi) & (alpha + L.theta > 0) \
            & (alpha + L.theta < math.pi)
        t2 = flight_time(alpha, L.v0, L.theta, inputs.g)
        ok &= np.isfinite(t2) & (t2 > 0)
        sel = idx[ok]
        keep.append(sel)
        found += sel.size
    idx = np.concatenate(keep)[:n] if keep else np.zeros(0, dtype=np.int64)
    alpha = inputs.delta * halton(idx, 2)
    tau = T * halton(idx, 3)
    L = launch(tau, inputs)
    t2 = flight_time(alpha, L.v0, L.theta, inputs.g)
    lateral = (halton(idx, 5) - 0.5) * 0.9 * layout.dims.width
    start = layout.deck_point(alpha).reshape(-1, 2)
    landing = start + np.stack([L.v0 * np.cos(L.theta) * t2,
                                L.v0 * np.sin(L.theta) * t2 - 0.5 * inputs.g * t2 * t2], axis=-1)
    cycle = T * np.maximum(1.0, np.ceil(t2 / T))
    return Particles(alpha, tau, np.mod(tau - psi / inputs.omega, T), lateral, L.v0, L.theta, t2,
                     start, landing, cycle, T, tried, inputs.g)


# --- the response sampled for playback -------------------------------------------

@dataclass(frozen=True)
class Track:
    """q(t) on a grid for playback: periodic (wraps every period) or a finite record."""

    t: np.ndarray  # (n,)
    q: np.ndarray  # (5, n)
    period: float | None  # None: finite record (transient), clamps at its end

    @property
    def duration(self) -> float:
        return float(self.t[-1] - self.t[0]) if self.period is None else self.period

    def at(self, t: float) -> np.ndarray:
        if self.period is not None:
            u = ((t - self.t[0]) % self.period) / self.period * self.t.shape[0]
            i0 = int(math.floor(u)) % self.t.shape[0]
            i1 = (i0 + 1) % self.t.shape[0]
            f = u - math.floor(u)
        else:
            tc = min(max(t, float(self.t[0])), float(self.t[-1]))
            dt = float(self.t[1] - self.t[0]) if self.t.shape[0] > 1 else 1.0
            u = (tc - float(self.t[0])) / dt
            i0 = min(int(math.floor(u)), self.t.shape[0] - 1)
            i1 = min(i0 + 1, self.t.shape[0] - 1)
            f = u - i0
        return (1 - f) * self.q[:, i0] + f * self.q[:, i1]


def periodic_track(response: Any, n: int) -> Track:
    """A PeriodicResponse sampled on n points of one period (n >= 2·harmonics)."""
    n = max(n, 2 * response.harmonics.shape[0])
    t, q = response.waveform(n)
    return Track(t, q, response.period)


# --- one scenario, solved and laid out ---------------------------------------------

PLAYBACK_SAMPLES = 2048  # samples per period of the steady tracks


@dataclass
class SceneData:
    """A scenario solved once for the 3D view: layout, both steady tracks, impact inputs."""

    scenario: Any
    preset: str
    model: Any  # core.model.FlipFlowModel
    steady: Any  # core.steady.SteadyState
    solve: Any  # core.results.SolveResult: the figures the API reports for the same operating point
    layout: MachineLayout
    tracks: dict[str, Track]  # "with_impact", "without_impact"
    auto_exaggeration: float
    revision: int = 0

    @property
    def omega(self) -> float:
        return float(self.steady.omega)

    @property
    def period(self) -> float:
        return 2 * math.pi / self.omega

    def track(self, with_impact: bool) -> Track:
        return self.tracks["with_impact" if with_impact else "without_impact"]

    def particles(self, n: int) -> Particles:
        imp = self.steady.impact
        return make_particles(self.layout, imp.inputs, float(imp.psi), n)

    def response(self, with_impact: bool) -> Any:
        return self.steady.with_impact if with_impact else self.steady.without_impact

    def transient(self, with_impact: bool, duration: float, samples_per_period: int = 128) -> Track:
        """The response from rest (core.transient.from_rest) as a finite track."""
        r = from_rest(self.model.matrices, self.response(with_impact), duration, samples_per_period)
        return Track(r.t, r.q, None)

    def summary(self) -> dict[str, Any]:
        """Headline figures of the scene (JSON-able, SI and mm)."""
        d = self.layout.dims
        amp = {}
        for key, stats in (("with_impact", self.solve.with_impact), ("without_impact", self.solve.without_impact)):
            amp[key] = {series_key(dof): stats[dof].amplitude * dof_factor(dof) for dof in DOFS}
        return {
            "preset": self.preset,
            "revision": self.revision,
            "speed_rpm": float(self.scenario.speed_rpm),
            "frequency_hz": self.omega / (2 * math.pi),
            "B_m": float(self.steady.B), "psi_rad": float(self.steady.psi),
            "amplitude": {k: {n: float(v) for n, v in a.items()} for k, a in amp.items()},
            "auto_exaggeration": self.auto_exaggeration,
            "dimensions": {"arc_length_m": d.arc_length, "width_m": d.width, "n_panels": d.n_panels,
                           "panel_arc_m": d.panel_arc, "spring_x_m": [float(x) for x in self.layout.spring_x],
                           "arc_radius_m": self.layout.R, "arc_angle_rad": self.layout.delta},
        }


def build_scene_data(point: Any, preset: str, revision: int = 0) -> SceneData:
    """Lay out the machine of a solved operating point (app.api.service.OperatingPoint) and sample its tracks."""
    model, steady = point.model, point.solve.steady
    layout = MachineLayout(model.machine)
    tracks = {"with_impact": periodic_track(steady.with_impact, PLAYBACK_SAMPLES),
              "without_impact": periodic_track(steady.without_impact, PLAYBACK_SAMPLES)}
    both = np.concatenate([tracks["with_impact"].q, tracks["without_impact"].q], axis=1)
    return SceneData(model.scenario, preset, model, steady, point.solve, layout, tracks,
                     layout.auto_exaggeration(both), revision)
