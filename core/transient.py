"""Transient response from rest, exactly (MODEL.md section 6).

q(0) = q'(0) = 0 while the excitation and the impact force (steady-state B, ψ,
same time origin) act at full strength from t = 0. The solution is the
periodic particular solution plus the homogeneous solution that cancels its
initial state: z(t) = z_p(t) + e^{At}·(0 - z_p(0)), z = [q, q'].
e^{At} comes from the eigen-decomposition of A (or from expm stepping when the
eigenvectors are ill-conditioned) — no numerical time integration.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .harmonic import EIGENVECTOR_CONDITION_LIMIT
from .matrices import SystemMatrices
from .steady import PeriodicResponse


@dataclass(frozen=True)
class TimeResponse:
    """q(t) (5, n) on t (n,) [s]; DOF order x1, y1, x2, y2, φ."""

    t: np.ndarray
    q: np.ndarray


def periodic_on_grid(p: PeriodicResponse, samples_per_period: int, n_points: int) -> tuple[np.ndarray, np.ndarray]:
    """The periodic state and its velocity on t_j = j·T/samples_per_period, j < n_points."""
    H = p.harmonics.shape[0]
    fine = samples_per_period * max(1, math.ceil(2 * H / samples_per_period))
    step = fine // samples_per_period
    _, q = p.waveform(fine)
    v = p.velocity_waveform(fine)
    idx = np.arange(n_points) % samples_per_period
    return q[:, ::step][:, idx], v[:, ::step][:, idx]


def homogeneous(sm: SystemMatrices, z0: np.ndarray, dt: float, n_points: int) -> np.ndarray:
    """q of z' = A z from z(0) = z0 on t_j = j·dt; shape (5, n_points)."""
    A = sm.state_matrix()
    n = sm.M.shape[0]
    lam, V = np.linalg.eig(A)
    if np.isfinite(V).all() and np.linalg.cond(V) < EIGENVECTOR_CONDITION_LIMIT:
        c = np.linalg.solve(V, z0.astype(complex))
        t = np.arange(n_points) * dt
        return (V[:n] @ (c[:, None] * np.exp(np.outer(lam, t)))).real
    step = scipy.linalg.expm(A * dt)
    out = np.empty((2 * n, n_points))
    z = z0.astype(float)
    for j in range(n_points):
        out[:, j] = z
        z = step @ z
    return out[:n]


def from_rest(sm: SystemMatrices, p: PeriodicResponse, duration: float,
              samples_per_period: int = 64) -> TimeResponse:
    """q(t) from rest over `duration` seconds, `samples_per_period` points per excitation period."""
    dt = p.period / samples_per_period
    n_points = max(int(math.floor(duration / dt)) + 1, 2)
    q_p, v_p = periodic_on_grid(p, samples_per_period, n_points)
    z0 = -np.concatenate([q_p[:, 0], v_p[:, 0]])
    q_h = homogeneous(sm, z0, dt, n_points)
    return TimeResponse(np.arange(n_points) * dt, q_p + q_h)
