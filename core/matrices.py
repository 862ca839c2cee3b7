"""Mass, stiffness and damping matrices of the 5-DOF model (eqs 15-17).

q = [x1, y1, x2, y2, φ]: x1, y1 main frame (screen axes); x2, y2 floating
frame relative to the main frame; φ rotation of the screen body.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .si import Machine

DOFS = ("x1", "y1", "x2", "y2", "phi")


def frame_masses(m: Machine) -> tuple[float, float]:
    """(m1, m2) with the participating material mass η·m placed per MODEL.md s.1."""
    mp = m.m_participating
    add_main, add_floating = {
        "floating": (0.0, mp),
        "split": (0.5 * mp, 0.5 * mp),
        "main": (mp, 0.0),
        "none": (0.0, 0.0),
    }[m.mass_placement]
    return m.m1 + add_main, m.m2 + add_floating


def mass_matrix(m: Machine) -> np.ndarray:
    """M of eq 15 (relative coordinates couple x1-x2 and y1-y2 through m2)."""
    m1, m2 = frame_masses(m)
    return np.array(
        [
            [m1 + m2, 0, m2, 0, 0],
            [0, m1 + m2, 0, m2, 0],
            [m2, 0, m2, 0, 0],
            [0, m2, 0, m2, 0],
            [0, 0, 0, 0, m.J1],
        ],
        dtype=float,
    )


def stiffness_matrix(m: Machine) -> np.ndarray:
    """K of eq 16: diag(k1x, k1y, k2x + k3x, k2y, k1y·l2²)."""
    return np.diag([m.k1x, m.k1y, m.k2x + m.k3x, m.k2y, m.k1y * m.l2**2])


def damping_matrix(m: Machine) -> np.ndarray:
    """C of eq 17: diag(c1x, c1y, c2x + c3x, c2y, c1y·l2²)."""
    return np.diag([m.c1x, m.c1y, m.c2x + m.c3x, m.c2y, m.c1y * m.l2**2])


@dataclass(frozen=True)
class SystemMatrices:
    M: np.ndarray
    K: np.ndarray
    C: np.ndarray

    @classmethod
    def of(cls, m: Machine) -> "SystemMatrices":
        return cls(mass_matrix(m), stiffness_matrix(m), damping_matrix(m))

    def state_matrix(self) -> np.ndarray:
        """A of z' = A z + b(t), z = [q, q'] (first-order form of M q'' + C q' + K q = F)."""
        n = self.M.shape[0]
        Minv = np.linalg.inv(self.M)
        return np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ self.K, -Minv @ self.C]])
