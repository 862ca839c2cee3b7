"""Amplitude-frequency curves with and without impact (MODEL.md section 5).

At every ω: P = m0e·ω² (or fixed), T and t1 follow `panel_scaling`, B and ψ
come from the no-impact response at that ω (iterated when `self_consistent`).
The matrices are decomposed once for the whole sweep.
"""

from __future__ import annotations

from dataclasses import dataclass
from concurrent.futures import ThreadPoolExecutor
from typing import Iterator
import os

import numpy as np

from .matrices import DOFS
from .steady import SteadyStateSolver, motion_phase

SWEEP_HARMONICS = 256  # harmonics kept per frequency: the response falls as k^-3 beyond them
SWEEP_UPSAMPLING = 4  # extrema on 2·256·4 = 2048 samples: < 1e-6 relative for these smooth responses
SWEEP_THREADS = min(os.cpu_count() or 1, 4)  # the numba kernel releases the GIL


@dataclass(frozen=True)
class SweepResult:
    """Per-DOF curves over ω; arrays have shape (5, n) in DOF order x1, y1, x2, y2, φ."""

    omega: np.ndarray
    amplitude_without: np.ndarray
    amplitude_with: np.ndarray | None
    offset_with: np.ndarray | None
    B: np.ndarray
    psi: np.ndarray

    def curve(self, dof: str, with_impact: bool = True) -> np.ndarray:
        data = self.amplitude_with if with_impact else self.amplitude_without
        if data is None:
            raise ValueError("this sweep was run without the impact")
        return data[DOFS.index(dof)]


def _solve_one(solver: SteadyStateSolver, omega: float, with_impact: bool):
    """(|X̂1| without, amplitude with, offset with, B, ψ) at one ω."""
    if not with_impact:
        X1 = solver.no_impact_first_harmonic(omega)
        return np.abs(X1), None, None, *motion_phase(X1, solver.m.beta)
    st = solver.solve(omega, harmonics=SWEEP_HARMONICS)
    stats = st.with_impact.stats(SWEEP_UPSAMPLING)
    return (np.abs(st.without_impact.harmonics[1]), [stats[d].amplitude for d in DOFS],
            [stats[d].offset for d in DOFS], st.B, st.psi)


def _solve_block(solver: SteadyStateSolver, omegas: np.ndarray, with_impact: bool,
                 pool: ThreadPoolExecutor | None) -> SweepResult:
    rows = list(pool.map(lambda w: _solve_one(solver, float(w), with_impact), omegas)) if pool \
        else [_solve_one(solver, float(w), with_impact) for w in omegas]
    amp_without = np.array([r[0] for r in rows]).T.reshape(5, -1)
    amp_with = np.array([r[1] for r in rows]).T.reshape(5, -1) if with_impact else None
    off_with = np.array([r[2] for r in rows]).T.reshape(5, -1) if with_impact else None
    return SweepResult(np.asarray(omegas, dtype=float), amp_without, amp_with, off_with,
                       np.array([r[3] for r in rows]), np.array([r[4] for r in rows]))


def iter_sweep(solver: SteadyStateSolver, omegas: np.ndarray, block: int = 20,
               with_impact: bool = True, threads: int = SWEEP_THREADS) -> Iterator[SweepResult]:
    """The sweep in blocks of frequencies, for streaming; frequencies of a block run in threads."""
    omegas = np.asarray(omegas, dtype=float)
    with ThreadPoolExecutor(threads) if threads > 1 else _no_pool() as pool:
        for start in range(0, len(omegas), block):
            yield _solve_block(solver, omegas[start:start + block], with_impact, pool)


class _no_pool:
    def __enter__(self):
        return None

    def __exit__(self, *exc):
        return False


def run_sweep(solver: SteadyStateSolver, omegas: np.ndarray, with_impact: bool = True,
              threads: int = SWEEP_THREADS) -> SweepResult:
    """The whole sweep at once."""
    return concatenate(list(iter_sweep(solver, omegas, block=max(len(omegas), 1),
                                       with_impact=with_impact, threads=threads)))


def concatenate(parts: list[SweepResult]) -> SweepResult:
    def cat(name: str) -> np.ndarray | None:
        arrays = [getattr(p, name) for p in parts]
        if arrays[0] is None:
            return None
        return np.concatenate(arrays, axis=-1)

    return SweepResult(cat("omega"), cat("amplitude_without"), cat("amplitude_with"),
                       cat("offset_with"), cat("B"), cat("psi"))
