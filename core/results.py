"""Result objects of the analyses (SI units throughout; the edges convert)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .matrices import DOFS
from .modal import ModalResult
from .scenario import Scenario
from .steady import DofStats, SteadyState


@dataclass(frozen=True)
class Extremum:
    """min, max and mean of one force component over the period."""

    min: float
    max: float
    mean: float


@dataclass(frozen=True)
class ImpactSummary:
    """Impact force (screen axes) and moment over one period (MODEL.md s.6)."""

    Fx: Extremum
    Fy: Extremum
    M1: Extremum
    Fx_max_over_P: float  # max|F_x| / P
    Fy_max_over_P: float
    mean_flying_fraction: float


STILL_RELATIVE = 1e-9  # a DOF moving less than this fraction of the largest motion counts as still


def moving_without_impact(amplitudes: np.ndarray, l2: float) -> np.ndarray:
    """Which DOFs move without impact: amplitude (φ as l2·φ, a displacement at the springs) above
    STILL_RELATIVE of the largest; round-off of an unexcited DOF (e.g. cos 90° = 6e-17) is not motion."""
    displacement = np.asarray(amplitudes, dtype=float).copy()
    displacement[4] *= l2
    return displacement > STILL_RELATIVE * max(float(displacement.max()), 1e-300)


def amplitude_change(with_: dict[str, DofStats], without: dict[str, DofStats], l2: float) -> dict[str, float | None]:
    """amp_with / amp_without - 1 per DOF; None where the DOF does not move without impact."""
    moving = moving_without_impact(np.array([without[d].amplitude for d in DOFS]), l2)
    return {dof: (with_[dof].amplitude / without[dof].amplitude - 1 if moving[i] else None)
            for i, dof in enumerate(DOFS)}


@dataclass(frozen=True)
class SolveResult:
    """Everything one scenario gives at its operating speed."""

    scenario: Scenario
    modal: ModalResult
    steady: SteadyState
    without_impact: dict[str, DofStats]
    with_impact: dict[str, DofStats]
    impact: ImpactSummary
    warnings: list[str] = field(default_factory=list)

    @property
    def omega(self) -> float:
        return self.steady.omega

    @property
    def P(self) -> float:
        return self.steady.P

    @property
    def amplitude_change(self) -> dict[str, float | None]:
        return amplitude_change(self.with_impact, self.without_impact, self.scenario.l2_m)

    def period_series(self, n: int = 256) -> dict[str, np.ndarray]:
        """One steady period on n samples: t, q without and with impact (5, n), F_x, F_y, M1."""
        N = self.steady.impact.t.shape[0]
        step = max(N // n, 1)
        t, q_with = self.steady.with_impact.waveform(N)
        _, q_without = self.steady.without_impact.waveform(N)
        f = self.steady.impact.forces
        return {
            "t": t[::step], "without_impact": q_without[:, ::step], "with_impact": q_with[:, ::step],
            "Fx": f.Fx[::step], "Fy": f.Fy[::step], "M1": f.M1[::step],
            "Fx1": f.Fx1[::step], "Fy1": f.Fy1[::step],
        }

    def to_dict(self) -> dict:
        """A JSON-ready summary in SI (no NaN: undefined values are None)."""
        s = self.steady
        return {
            "omega_rad_s": s.omega,
            "P_N": s.P,
            "B_m": s.B,
            "psi_rad": s.psi,
            "B_noimpact_m": s.B_noimpact,
            "psi_noimpact_rad": s.psi_noimpact,
            "impact_feedback_method": s.feedback_method,
            "impact_feedback_iterations": s.feedback_iterations,
            "natural_frequencies_rad_s": self.modal.natural_frequencies_rad_s.tolist(),
            "damping_ratios": self.modal.damping_ratios.tolist(),
            "without_impact": {k: v.to_dict() for k, v in self.without_impact.items()},
            "with_impact": {k: v.to_dict() for k, v in self.with_impact.items()},
            "amplitude_change": self.amplitude_change,
            "impact": {
                "Fx_min_N": self.impact.Fx.min, "Fx_max_N": self.impact.Fx.max, "Fx_mean_N": self.impact.Fx.mean,
                "Fy_min_N": self.impact.Fy.min, "Fy_max_N": self.impact.Fy.max, "Fy_mean_N": self.impact.Fy.mean,
                "M1_min_N_m": self.impact.M1.min, "M1_max_N_m": self.impact.M1.max,
                "M1_mean_N_m": self.impact.M1.mean,
                "Fx_max_over_P": self.impact.Fx_max_over_P, "Fy_max_over_P": self.impact.Fy_max_over_P,
                "mean_flying_fraction": self.impact.mean_flying_fraction,
            },
            "warnings": list(self.warnings),
        }
