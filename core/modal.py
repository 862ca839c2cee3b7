"""Natural frequencies, mode shapes and modal damping (MODEL.md section 6)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg
from scipy.optimize import linear_sum_assignment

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


def _poles_per_mode(sm: SystemMatrices, shapes: np.ndarray) -> list[np.ndarray]:
    """The two poles of the damped system that belong to each undamped mode.

    A pole's eigenvector (displacement part v) is attributed by its mass-weighted
    participation |φ_iᵀ M v| / ‖φ_i‖_M‖v‖_M; each mode takes two poles (an optimal
    assignment), so heavy damping that makes poles real cannot swap modes.
    """
    n = sm.M.shape[0]
    lam, V = np.linalg.eig(sm.state_matrix())
    v = V[:n]
    norm_v = np.sqrt(np.abs(np.einsum("ij,ik,kj->j", v.conj(), sm.M, v)))
    norm_phi = np.sqrt(np.einsum("ij,ik,kj->j", shapes, sm.M, shapes))
    participation = np.abs(shapes.T @ sm.M @ v) / np.outer(norm_phi, np.maximum(norm_v, 1e-300))
    cost = -np.repeat(participation, 2, axis=0)  # (2n slots, 2n poles)
    slots, poles = linear_sum_assignment(cost)
    return [lam[poles[slots // 2 == i]] for i in range(n)]


def _pole_pair_frequency_and_damping(pair: np.ndarray) -> tuple[float, float]:
    """(ω_n, ζ) of one mode's pole pair: ζ = -Re λ/|λ| for complex poles (MODEL.md s.6);
    two real poles λa, λb: ω_n = sqrt(λa λb), ζ = -(λa + λb)/(2 ω_n)."""
    oscillating = pair[np.abs(pair.imag) > 1e-12 * max(float(np.max(np.abs(pair))), 1.0)]
    if oscillating.size:
        lam = oscillating[0]
        return float(abs(lam)), float(-lam.real / abs(lam))
    a, b = np.sort(pair.real)
    w = float(np.sqrt(max(a * b, 0.0)))
    return w, (float(-(a + b) / (2 * w)) if w > 0 else 1.0)


def run_modal(sm: SystemMatrices) -> ModalResult:
    """Modal analysis: undamped frequencies and shapes, damping ratios from each mode's complex poles."""
    wn, shapes = undamped_modes(sm)
    pairs = [_pole_pair_frequency_and_damping(p) for p in _poles_per_mode(sm, shapes)]
    zeta = np.array([z for _, z in pairs])
    wd = np.array([w * np.sqrt(1 - z * z) if z < 1 else 0.0 for w, z in pairs])
    return ModalResult(wn, shapes, zeta, wd)
