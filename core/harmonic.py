"""Frequency response of M q'' + C q' + K q = F, harmonic by harmonic (MODEL.md s.6).

For a force Re(F̂·e^{iΩt}) the periodic response is Re(X̂·e^{iΩt}) with
X̂ = (K - Ω²M + iΩC)⁻¹ F̂. The matrices do not depend on Ω, so the state-space
eigen-decomposition A = V Λ V⁻¹ is computed once and every harmonic costs a
diagonal scaling: X̂ = U·diag(1/(iΩ - λ))·W·F̂. A direct complex solve is kept
for ill-conditioned eigenvectors.
"""

from __future__ import annotations

import numpy as np

from .matrices import SystemMatrices

EIGENVECTOR_CONDITION_LIMIT = 1e8


class ModelNotFinite(ValueError):
    """A valid input whose response is singular or not finite (e.g. undamped resonance)."""


class FrequencyResponse:
    """H(Ω) = (K - Ω²M + iΩC)⁻¹ for many Ω at once."""

    def __init__(self, sm: SystemMatrices):
        self.sm = sm
        n = sm.M.shape[0]
        lam, V = np.linalg.eig(sm.state_matrix())
        self._use_modal = bool(np.isfinite(V).all() and np.linalg.cond(V) < EIGENVECTOR_CONDITION_LIMIT)
        if self._use_modal:
            Vinv = np.linalg.inv(V)
            self._lam = lam
            self._U = V[:n, :].T.copy()  # (2n, n) for right-multiplication
            self._W = (Vinv[:, n:] @ np.linalg.inv(sm.M)).T.copy()  # (n, 2n)

    def solve(self, Omega: np.ndarray, F: np.ndarray) -> np.ndarray:
        """X̂ (H, n) for forces F (H, n) at angular frequencies Omega (H,)."""
        Omega = np.asarray(Omega, dtype=float)
        F = np.asarray(F, dtype=complex)
        if self._use_modal:
            with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
                X = ((F @ self._W) / (1j * Omega[:, None] - self._lam[None, :])) @ self._U
        else:
            X = self._direct(Omega, F)
        if not np.isfinite(X).all():
            raise ModelNotFinite(
                "the response is not finite: an undamped natural frequency coincides with "
                "a harmonic of the operating speed"
            )
        return X

    def solve_many(self, Omega: np.ndarray, F: np.ndarray) -> np.ndarray:
        """X̂ (S, H, n) for forces F (S, H, n) at Omega (S, H): many frequency sets at once."""
        if not self._use_modal:
            return np.stack([self.solve(o, f) for o, f in zip(Omega, F)])
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            X = ((F @ self._W) / (1j * Omega[..., None] - self._lam)) @ self._U
        if not np.isfinite(X).all():
            raise ModelNotFinite("the response is not finite: an undamped natural frequency coincides with "
                                 "a harmonic of the operating speed")
        return X

    def _direct(self, Omega: np.ndarray, F: np.ndarray) -> np.ndarray:
        sm = self.sm
        D = sm.K[None] - (Omega**2)[:, None, None] * sm.M[None] + 1j * Omega[:, None, None] * sm.C[None]
        try:
            return np.linalg.solve(D, F[..., None])[..., 0]
        except np.linalg.LinAlgError as exc:
            raise ModelNotFinite(f"singular dynamic stiffness: {exc}") from exc


def direct_response(sm: SystemMatrices, Omega: float, F: np.ndarray) -> np.ndarray:
    """X̂ = (K - Ω²M + iΩC)⁻¹ F̂ by a plain complex solve (DOFs that are not excited stay exactly 0)."""
    D = sm.K - Omega**2 * sm.M + 1j * Omega * sm.C
    try:
        return np.linalg.solve(D, np.asarray(F, dtype=complex))
    except np.linalg.LinAlgError as exc:
        raise ModelNotFinite(f"singular dynamic stiffness at {Omega:.6g} rad/s (undamped resonance)") from exc
