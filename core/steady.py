"""The exact periodic steady state with and without the material impact (MODEL.md s.0, 3-6).

One period is sampled at N launch times; the impact force is transformed with
an FFT and every harmonic k of the period is solved exactly,
X̂_k = (K - k²ω²M + ikωC)⁻¹ F̂_k. The excitation P·sin ωt enters the first
harmonic analytically. Conventions: x(t) = Σ_k Re(X̂_k e^{ikωt}); MODEL.md's
first-harmonic phasor X (x = Im(X e^{iωt})) is X = i·X̂_1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import root

from .harmonic import FrequencyResponse, ModelNotFinite, direct_response
from .impact import ImpactForces, ImpactInputs, impact_forces
from .matrices import DOFS
from .si import Machine

SAMPLES_PER_PERIOD = 2048
EXTREMA_UPSAMPLING = 8
FEEDBACK_MAX_ITERATIONS = 30
FEEDBACK_TOL_B_REL = 1e-9
FEEDBACK_TOL_PSI_RAD = 1e-9


class FeedbackNotConverged(ValueError):
    """The self-consistent B, ψ of MODEL.md s.3 could not be found."""


def excitation_vector(m: Machine) -> np.ndarray:
    """Excitation part of eq 18: P·sin ωt·[cos β, sin β, 0, 0, -l1] (without P)."""
    return np.array([math.cos(m.beta), math.sin(m.beta), 0.0, 0.0, -m.l1])


def generalized_impact_force(f: ImpactForces, force_split: str) -> np.ndarray:
    """Impact part of the generalized force, eq 41 (rows x1, y1, x2, y2, φ; shape (5, N)).

    `paper`: F_x/2 and F_y/2 on both frames, as printed. `lagrange`: F_x, F_y on
    rows 1-2 and F_x/2, F_y/2 on rows 3-4 (MODEL.md s.4).
    """
    return eq41_impact_rows(f.Fx, f.Fy, f.M1, force_split)


def eq41_impact_rows(Fx, Fy, M1, force_split: str) -> np.ndarray:
    """Rows x1, y1, x2, y2, φ of eq 41's impact part from F_x, F_y, M1 (numbers or arrays, stacked
    along a new first axis); `force_split` as in `generalized_impact_force`."""
    main = 1.0 if force_split == "lagrange" else 0.5
    return np.stack([main * Fx, main * Fy, 0.5 * Fx, 0.5 * Fy, M1])


def motion_of(X1_hat: np.ndarray, beta: float) -> np.ndarray:
    """S = i·((X̂_x1 + X̂_x2)·cos β + (X̂_y1 + X̂_y2)·sin β) from the screen-axis components (MODEL.md
    s.0 item 3); X1_hat of shape (..., 5), one S per row."""
    X = np.asarray(X1_hat)
    return 1j * ((X[..., 0] + X[..., 2]) * math.cos(beta) + (X[..., 1] + X[..., 3]) * math.sin(beta))


def motion_phase(X1_hat: np.ndarray, beta: float) -> tuple[float, float]:
    """B = |S|, ψ = arg S of one first harmonic (MODEL.md s.0 item 3)."""
    S = complex(motion_of(X1_hat, beta))
    return abs(S), float(np.angle(S))


def sample_times(omega: float, n: int = SAMPLES_PER_PERIOD, t0: float = 0.0) -> np.ndarray:
    """t_j = t0 + j·(2π/ω)/n, j = 0..n-1."""
    return t0 + np.arange(n) * (2 * math.pi / omega / n)


@dataclass(frozen=True)
class DofStats:
    """Amplitude = (max - min)/2, offset = mean, over one period (MODEL.md s.0 item 9). SI."""

    amplitude: float
    offset: float
    max: float
    min: float

    def to_dict(self) -> dict[str, float]:
        return {"amplitude": self.amplitude, "offset": self.offset, "max": self.max, "min": self.min}


@dataclass(frozen=True)
class PeriodicResponse:
    """A periodic response by its harmonics X̂_k, k = 0..H-1 (shape (H, 5)), at ω."""

    omega: float
    harmonics: np.ndarray
    t0: float = 0.0  # time of the first sample of the grid the harmonics refer to

    @property
    def period(self) -> float:
        return 2 * math.pi / self.omega

    def waveform(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """(t, q) on n >= 2H equally spaced samples of one period; q has shape (5, n)."""
        H = self.harmonics.shape[0]
        if n < 2 * H:
            raise ValueError("n must be at least twice the number of harmonics")
        Y = np.zeros((5, n // 2 + 1), dtype=complex)
        Y[:, 0] = n * self.harmonics[0].real
        Y[:, 1:H] = (n / 2) * self.harmonics[1:].T
        return sample_times(self.omega, n, self.t0), np.fft.irfft(Y, n=n, axis=1)

    def derivative(self) -> "PeriodicResponse":
        """q' as a periodic response (harmonics times i·k·ω)."""
        k = np.arange(self.harmonics.shape[0])
        return PeriodicResponse(self.omega, self.harmonics * (1j * k * self.omega)[:, None], self.t0)

    def velocity_waveform(self, n: int) -> np.ndarray:
        """q' on the same samples as `waveform(n)`."""
        return self.derivative().waveform(n)[1]

    def at(self, t: np.ndarray) -> np.ndarray:
        """q(t) (5, len(t)) by direct summation (for few points)."""
        t = np.asarray(t, dtype=float) - self.t0
        k = np.arange(self.harmonics.shape[0])
        phase = np.exp(1j * self.omega * np.outer(k, t))
        return (self.harmonics.T @ phase).real

    def stats(self, upsampling: int = EXTREMA_UPSAMPLING) -> dict[str, DofStats]:
        """Amplitude, offset, max, min per DOF; extrema on an up-sampled grid."""
        n = max(2 * self.harmonics.shape[0], 2) * upsampling
        _, q = self.waveform(n)
        return {
            dof: DofStats(float((q[i].max() - q[i].min()) / 2), float(self.harmonics[0, i].real),
                          float(q[i].max()), float(q[i].min()))
            for i, dof in enumerate(DOFS)
        }

    def first_harmonic_phasor(self) -> np.ndarray:
        """MODEL.md's X (x = Im(X e^{iωt})) of the first harmonic."""
        return 1j * self.harmonics[1]


def harmonic_only(omega: float, X1_hat: np.ndarray) -> PeriodicResponse:
    """A pure first-harmonic response (the steady state without impact)."""
    h = np.zeros((2, 5), dtype=complex)
    h[1] = X1_hat
    return PeriodicResponse(omega, h)


def single_harmonic_stats(X1_hat: np.ndarray) -> dict[str, DofStats]:
    """Exact statistics of q = Re(X̂ e^{iωt}): amplitude |X̂|, zero offset."""
    amp = np.abs(X1_hat)
    return {dof: DofStats(float(a), 0.0, float(a), float(-a)) for dof, a in zip(DOFS, amp)}


@dataclass(frozen=True)
class ImpactPeriod:
    """The impact over one period on the sample grid."""

    t: np.ndarray
    tau: np.ndarray
    inputs: ImpactInputs
    forces: ImpactForces
    generalized: np.ndarray  # (5, N), impact part of eq 41
    psi: float


class SteadyStateSolver:
    """Periodic solutions of one machine at any ω (matrices decomposed once)."""

    def __init__(self, machine: Machine, response: FrequencyResponse, n_samples: int = SAMPLES_PER_PERIOD):
        self.m = machine
        self.fr = response
        self.n = n_samples
        self.e = excitation_vector(machine)

    def no_impact_first_harmonic(self, omega: float) -> np.ndarray:
        """X̂_1 of the steady state without impact (excitation only)."""
        P = self.m.excitation_force(omega)
        X = direct_response(self.fr.sm, omega, -1j * P * self.e)  # exact zeros where nothing is excited
        if not np.isfinite(X).all():
            raise ModelNotFinite(f"the response without impact at {omega:.6g} rad/s is not finite (undamped resonance)")
        return X

    def no_impact_first_harmonics(self, omegas: np.ndarray) -> np.ndarray:
        """X̂_1 (n, 5) without impact at many ω at once (the decomposed matrices)."""
        omegas = np.asarray(omegas, dtype=float)
        P = np.array([self.m.excitation_force(w) for w in omegas])
        return self.fr.solve(omegas, (-1j * P)[:, None] * self.e[None, :])

    def impact_period(self, omega: float, B: float, psi: float, t0: float = 0.0) -> ImpactPeriod:
        """Impact force sampled at t_j, evaluated at τ_j = t_j + ψ/ω (MODEL.md s.0 item 4)."""
        t = sample_times(omega, self.n, t0)
        tau = t + psi / omega
        inputs = ImpactInputs.of(self.m, omega, B)
        forces = impact_forces(tau, inputs)
        return ImpactPeriod(t, tau, inputs, forces, generalized_impact_force(forces, self.m.force_split), psi)

    def with_impact(self, omega: float, period: ImpactPeriod, harmonics: int | None = None) -> PeriodicResponse:
        """Every harmonic of the period (below Nyquist, or the first `harmonics`) solved exactly;
        the excitation added at k = 1."""
        C = np.fft.rfft(period.generalized, axis=1)
        H = self.n // 2 if harmonics is None else min(harmonics, self.n // 2)
        F = np.empty((H, 5), dtype=complex)
        F[0] = C[:, 0].real / self.n
        F[1:] = 2.0 * C[:, 1:H].T / self.n
        if period.t[0] != 0.0:  # refer the spectrum to t = 0
            F *= np.exp(-1j * np.arange(H) * omega * period.t[0])[:, None]
        F[1] += -1j * self.m.excitation_force(omega) * self.e
        X = self.fr.solve(np.arange(H) * omega, F)
        return PeriodicResponse(omega, X)

    def solve(self, omega: float, t0: float = 0.0, harmonics: int | None = None) -> "SteadyState":
        """Both steady states at ω, with B and ψ per the `impact_feedback` option.

        `harmonics` truncates the with-impact series (sweeps); None keeps all below Nyquist.
        """
        X1 = self.no_impact_first_harmonic(omega)
        B0, psi0 = motion_phase(X1, self.m.beta)
        if self.m.impact_feedback == "self_consistent" and self.m.m3 > 0:
            B, psi, method, iterations = self._self_consistent(omega, B0, psi0, t0)
        else:
            B, psi, method, iterations = B0, psi0, "none", 0
        period = self.impact_period(omega, B, psi, t0)
        return SteadyState(omega, self.m.excitation_force(omega), harmonic_only(omega, X1),
                           self.with_impact(omega, period, harmonics), period, B0, psi0, B, psi, method, iterations)

    def _phase_map(self, omega: float, B: float, psi: float, t0: float) -> tuple[float, float]:
        response = self.with_impact(omega, self.impact_period(omega, B, psi, t0), harmonics=2)  # X̂1 only
        return motion_phase(response.harmonics[1], self.m.beta)

    def _self_consistent(self, omega: float, B: float, psi: float, t0: float):
        """Fixed point of (B, ψ) -> first harmonic of s with impact (MODEL.md s.3)."""
        B_start, psi_start = B, psi
        for iteration in range(1, FEEDBACK_MAX_ITERATIONS + 1):
            B_new, psi_new = self._phase_map(omega, B, psi, t0)
            dpsi = abs(math.remainder(psi_new - psi, 2 * math.pi))
            converged = abs(B_new - B) < FEEDBACK_TOL_B_REL * max(B_new, 1e-300) and dpsi < FEEDBACK_TOL_PSI_RAD
            B, psi = B_new, psi_new
            if converged:
                return B, psi, "fixed_point", iteration
        return self._root_solve(omega, B_start, psi_start, t0)

    def _root_solve(self, omega: float, B: float, psi: float, t0: float):
        def residual(p: np.ndarray) -> np.ndarray:
            Bp, psip = float(np.hypot(*p)), float(np.arctan2(p[1], p[0]))
            Bn, psin = self._phase_map(omega, Bp, psip, t0)
            return np.array([Bn * math.cos(psin), Bn * math.sin(psin)]) - p

        sol = root(residual, np.array([B * math.cos(psi), B * math.sin(psi)]), method="hybr",
                   options={"xtol": 1e-12})
        if not sol.success or not np.all(np.abs(sol.fun) <= 1e-8 * max(B, 1e-12)):
            raise FeedbackNotConverged(
                f"self-consistent impact feedback did not converge at ω = {omega:.6g} rad/s ({sol.message})")
        return float(np.hypot(*sol.x)), float(np.arctan2(sol.x[1], sol.x[0])), "root_hybr", int(sol.nfev)


@dataclass(frozen=True)
class SteadyState:
    """Both periodic states at one ω and the impact that links them."""

    omega: float
    P: float
    without_impact: PeriodicResponse
    with_impact: PeriodicResponse
    impact: ImpactPeriod
    B_noimpact: float
    psi_noimpact: float
    B: float
    psi: float
    feedback_method: str
    feedback_iterations: int
