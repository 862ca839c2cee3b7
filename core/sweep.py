"""Amplitude-frequency curves with and without impact (MODEL.md section 5).

At every ω: P = m0e·ω² (or fixed), T and t1 follow `panel_scaling`, B and ψ
come from the no-impact response at that ω (iterated when `self_consistent`).
The matrices are decomposed once for the whole sweep.
"""

from __future__ import annotations

import os
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Iterator

import numpy as np

from .impact import ImpactInputs, impact_screen_forces_many
from .matrices import DOFS
from .si import rpm_to_hz
from .steady import SteadyStateSolver, eq41_impact_rows, motion_of, motion_phase

SWEEP_SPAN_OF_SPEED = 3.3  # a default sweep reaches this multiple of the operating frequency n/60: the modes
# the design checks flag near 3·n (the 3× speed line, with the 10 % resonance margin) are in range


def default_sweep_max_hz(speed_rpm: float) -> float:
    """The default highest frequency of an amplitude-frequency sweep [Hz]: SWEEP_SPAN_OF_SPEED · n/60."""
    return SWEEP_SPAN_OF_SPEED * rpm_to_hz(speed_rpm)


SWEEP_HARMONICS = 128  # harmonics kept per frequency: force ~ k^-2 and receptance ~ k^-2 beyond them
SWEEP_UPSAMPLING = 4  # extrema on 2·128·4 = 1024 samples, refined by a parabola (both: 3.6e-6 of the
                      # reference sweeps, against 2.3e-6 with 256 harmonics; MODEL.md s.6 allows 1e-3)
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

    def take(self, idx: np.ndarray) -> "SweepResult":
        """The frequencies at positions idx, in that order."""
        def pick(a: np.ndarray | None) -> np.ndarray | None:
            return None if a is None else a[..., idx]

        return SweepResult(self.omega[idx], pick(self.amplitude_without), pick(self.amplitude_with),
                           pick(self.offset_with), self.B[idx], self.psi[idx])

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


def _batched_block(solver: SteadyStateSolver, omegas: np.ndarray) -> SweepResult:
    """All frequencies of a block at once: one kernel call, batched FFT, solve and extrema.

    The same steps as `SteadyStateSolver.solve` (impact_feedback `none`), vectorised over ω.
    """
    m, n, e = solver.m, solver.n, solver.e
    P = np.array([m.excitation_force(w) for w in omegas])
    X1 = solver.no_impact_first_harmonics(omegas)
    S = motion_of(X1, m.beta)
    B, psi = np.abs(S), np.angle(S)
    T, t1 = np.array([m.panel_at(w) for w in omegas]).T
    forces = impact_screen_forces_many(n, omegas, psi, B, T, t1, ImpactInputs.of(m, float(omegas[0]), 0.0))
    H = min(SWEEP_HARMONICS, n // 2)
    spectra = np.fft.rfft(forces, axis=2)[:, :, :H]  # F_x, F_y, M1: eq 41's rows are combinations of them
    spectra[:, :, 0] = spectra[:, :, 0].real
    spectra *= np.where(np.arange(H) == 0, 1.0, 2.0) / n
    F = eq41_impact_rows(spectra[:, 0], spectra[:, 1], spectra[:, 2], m.force_split)  # (5, F, H)
    F = np.ascontiguousarray(np.moveaxis(F, 0, -1))
    F[:, 1] += (-1j * P)[:, None] * e
    X = solver.fr.solve_many(np.arange(H)[None, :] * omegas[:, None], F)
    n_up = 2 * H * SWEEP_UPSAMPLING
    Y = np.zeros((len(omegas), 5, n_up // 2 + 1), dtype=complex)
    Y[:, :, 0] = n_up * X[:, 0].real
    Y[:, :, 1:H] = (n_up / 2) * X[:, 1:].transpose(0, 2, 1)
    q = np.fft.irfft(Y, n=n_up, axis=2)
    amplitude = (refined_peak(q) + refined_peak(-q)) / 2
    return SweepResult(omegas, np.abs(X1).T, amplitude.T, X[:, 0].real.T, B, psi)


def refined_peak(q: np.ndarray) -> np.ndarray:
    """Maximum over the last (periodic) axis, refined by the parabola through the top sample and its neighbours."""
    i = np.argmax(q, axis=-1)[..., None]
    n = q.shape[-1]
    y0 = np.take_along_axis(q, (i - 1) % n, -1)[..., 0]
    y1 = np.take_along_axis(q, i, -1)[..., 0]
    y2 = np.take_along_axis(q, (i + 1) % n, -1)[..., 0]
    curvature = y0 - 2 * y1 + y2
    with np.errstate(divide="ignore", invalid="ignore"):
        shift = np.where(curvature < 0, 0.5 * (y0 - y2) / curvature, 0.0)
    return y1 - 0.25 * (y0 - y2) * shift


def _solve_block(solver: SteadyStateSolver, omegas: np.ndarray, with_impact: bool,
                 pool: ThreadPoolExecutor | None, threads: int = 1) -> SweepResult:
    if with_impact and solver.m.impact_feedback == "none":
        omegas = np.asarray(omegas, dtype=float)
        if pool is None or len(omegas) < 2:
            return _batched_block(solver, omegas)
        # every step releases the GIL (numba kernel, FFT, BLAS, ufuncs): a part per thread, end to end;
        # the parts interleave the frequencies, since the kernel's cost grows with ω
        parts = [np.arange(j, len(omegas), threads) for j in range(min(threads, len(omegas)))]
        joined = concatenate(list(pool.map(lambda idx: _batched_block(solver, omegas[idx]), parts)))
        return joined.take(np.argsort(np.concatenate(parts)))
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
            yield _solve_block(solver, omegas[start:start + block], with_impact, pool, threads)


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
