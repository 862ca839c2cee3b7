"""The orbit of one point from its displacement harmonics: stroke, minor axis, stroke angle, peak
acceleration, amplitude along each screen axis (SI). Shared by the measured and the model's orbits,
so that both are the same figure of the same harmonics.

Harmonics follow `core.steady`'s convention: d(t) = Σ_k Re(D_k·e^{ikωt}), k = 1..K, D of shape
(2, K) with rows screen x (along the deck, towards the discharge end) and screen y (normal to it).
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from functools import lru_cache

import numpy as np
from scipy.optimize import minimize_scalar


SAMPLES = 720  # per period, for the extremes of the projections
DIRECTIONS = 360  # coarse grid of stroke directions over [0, π) before refining


@dataclass(frozen=True)
class Orbit:
    """One point's orbit (SI): stroke = largest peak-to-peak projection of the displacement, minor =
    peak-to-peak perpendicular to it, angle_rad = stroke direction from the screen's +x toward +y in
    [0, π), angle_from_horizontal_rad = the same direction from the horizontal in [0, π),
    peak_accel_m_s2 = max |a(t)|, x/y_amplitude_m = (max − min)/2 along each screen axis."""

    stroke_m: float
    minor_m: float
    angle_rad: float
    angle_from_horizontal_rad: float
    peak_accel_m_s2: float
    x_amplitude_m: float
    y_amplitude_m: float

    def to_dict(self) -> dict[str, float]:
        return asdict(self)


@lru_cache(maxsize=16)
def _phases(count: int, n: int) -> np.ndarray:
    return np.exp(1j * np.outer(np.arange(1, count + 1), 2 * math.pi * np.arange(n) / n))


def waveform(D: np.ndarray, omega: float, n: int = SAMPLES, order: int = 0) -> np.ndarray:
    """(2, n) samples over one period of the displacement (order 0) or its order-th derivative."""
    k = np.arange(1, D.shape[1] + 1)
    return ((D * (1j * k * omega) ** order) @ _phases(D.shape[1], n)).real


def peak_to_peak(d: np.ndarray, angle: float) -> float:
    p = math.cos(angle) * d[0] + math.sin(angle) * d[1]
    return float(p.max() - p.min())


def stroke_direction(d: np.ndarray, near: float | None = None) -> float:
    """The direction in [0, π) of the largest peak-to-peak projection of the samples d (2, n): the best
    of a coarse grid (or `near`, a known start) refined by bounded Brent."""
    step = math.pi / DIRECTIONS
    if near is None:
        grid = np.arange(DIRECTIONS) * step
        p = np.cos(grid)[:, None] * d[0] + np.sin(grid)[:, None] * d[1]
        spans = p.max(axis=1) - p.min(axis=1)
        best = float(grid[int(np.argmax(spans))])
    else:
        best, spans = near, np.array([peak_to_peak(d, near)])
    res = minimize_scalar(lambda a: -peak_to_peak(d, a), bounds=(best - step, best + step), method="bounded",
                          options={"xatol": 1e-7})
    angle = float(res.x) if -res.fun >= spans.max() else float(best)
    return angle % math.pi


def orbit_of(D: np.ndarray, omega: float, gamma_rad: float, near: float | None = None) -> Orbit:
    """The orbit of the displacement harmonics D (2, K) at ω; γ turns screen into world angles; `near`
    a stroke direction known to be close (skips the coarse search)."""
    d = waveform(D, omega)
    angle = stroke_direction(d, near)
    a = waveform(D, omega, order=2)
    return Orbit(
        stroke_m=peak_to_peak(d, angle),
        minor_m=peak_to_peak(d, angle + math.pi / 2),
        angle_rad=angle,
        angle_from_horizontal_rad=(angle - gamma_rad) % math.pi,
        peak_accel_m_s2=float(np.hypot(a[0], a[1]).max()),
        x_amplitude_m=float(d[0].max() - d[0].min()) / 2,
        y_amplitude_m=float(d[1].max() - d[1].min()) / 2,
    )


def world_to_screen(h: np.ndarray, v: np.ndarray, gamma_rad: float) -> tuple[np.ndarray, np.ndarray]:
    """Horizontal and vertical components turned into screen axes (MODEL.md s.1: screen x is
    (cos γ, −sin γ), screen y is (sin γ, cos γ) in absolute axes)."""
    c, s = math.cos(gamma_rad), math.sin(gamma_rad)
    return c * h - s * v, s * h + c * v


def angle_difference_rad(a: float, b: float) -> float:
    """a − b of two line directions, folded into [−π/2, π/2)."""
    return (a - b + math.pi / 2) % math.pi - math.pi / 2


def vertex_direction(d: np.ndarray, angle: float, h: float = math.radians(0.5)) -> float:
    """The stroke direction of samples d near a known one, from a parabola through three projections
    (for small changes of d, as in error propagation)."""
    a, b, c = (peak_to_peak(d, angle + x) for x in (-h, 0.0, h))
    den = a - 2 * b + c
    return angle + (0.5 * h * (a - c) / den if den < 0 else 0.0)
