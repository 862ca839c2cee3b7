"""Natural frequencies, mode shapes and modal damping (MODEL.md section 6)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg

from .matrices import DOFS, SystemMatrices


@dataclass(frozen=True)
class ModalResult:
    """Undamped modes from eigh(K, M), ascending; damping from the damped system."""

    natural_frequencies_rad_s: np.ndarray  # (5,)
    mode_shapes: np.ndarray  # (5 DOFs, 5 modes), each mode scaled to max |component| = 1
    damping_ratios: np.ndarray  # (5,), ζ = -Re λ / |λ|
    damped_frequencies_rad_s: np.ndarray  # (5,), |Im λ| (0 for an overdamped mode)

    def dominant_dof(self, mode: int) -> str:
        """The DOF with the largest share of the mode's kinetic energy proxy."""
        return DOFS[int(np.argmax(np.abs(self.mode_shapes[:, mode])))]


def undamped_modes(sm: SystemMatrices) -> tuple[np.ndarray, np.ndarray]:
    """ω_n (rad/s, ascending) and mode shapes from the generalized problem K φ = ω² M φ."""
    w2, vecs = scipy.linalg.eigh(sm.K, sm.M)
    w2 = np.clip(w2, 0.0, None)
    scale = vecs[np.argmax(np.abs(vecs), axis=0), np.arange(vecs.shape[1])]
    return np.sqrt(w2), vecs / scale


def _damped_poles(sm: SystemMatrices) -> tuple[np.ndarray, np.ndarray]:
    """(ω_n, ζ) of the damped system's pole pairs, one per mode, ascending in ω_n.

    Underdamped pairs: ω_n = |λ|, ζ = -Re λ/|λ|. Overdamped modes give two real
    poles λa, λb: ω_n = sqrt(λa λb), ζ = -(λa + λb) / (2 ω_n).
    """
    lam = np.linalg.eigvals(sm.state_matrix())
    scale = max(float(np.max(np.abs(lam))), 1.0)
    oscillating = lam[lam.imag > 1e-12 * scale]
    real = np.sort(lam[np.abs(lam.imag) <= 1e-12 * scale].real)
    wn = list(np.abs(oscillating))
    zeta = list(-oscillating.real / np.abs(oscillating))
    for a, b in zip(real[0::2], real[1::2]):
        w = float(np.sqrt(max(a * b, 0.0)))
        wn.append(w)
        zeta.append(-(a + b) / (2 * w) if w > 0 else 1.0)
    order = np.argsort(wn)
    return np.asarray(wn)[order], np.asarray(zeta)[order]


def run_modal(sm: SystemMatrices) -> ModalResult:
    """Modal analysis: undamped frequencies and shapes, damping ratios from complex poles."""
    wn, shapes = undamped_modes(sm)
    wd_n, zeta = _damped_poles(sm)
    n = len(wn)
    zeta = np.resize(zeta, n) if len(zeta) != n else zeta
    wd = np.where(zeta < 1, wd_n[:n] * np.sqrt(np.clip(1 - zeta**2, 0, None)), 0.0)
    return ModalResult(wn, shapes, zeta, wd)
