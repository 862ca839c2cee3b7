"""The flip-flow screen model: one object, analyses named run_* (see README)."""

from __future__ import annotations

from functools import cached_property

import numpy as np

from .harmonic import FrequencyResponse
from .impact import impact_forces
from .matrices import DOFS, SystemMatrices
from .modal import ModalResult, run_modal
from .results import Extremum, ImpactSummary, SolveResult
from .scenario import Scenario, example_scenario
from .si import Machine, to_si
from .targets import DEFAULT_TARGETS
from .sweep import SweepResult, iter_sweep, run_sweep
from .steady import (SAMPLES_PER_PERIOD, ImpactPeriod, SteadyState, SteadyStateSolver,
                     single_harmonic_stats)

RESONANCE_MARGIN = DEFAULT_TARGETS.resonance_flag_margin  # a natural frequency this close (relative) to k·ω is flagged
HARMONICS_CHECKED = (1, 2, 3)  # k·ω checked: the impact force excites superharmonics
REFINE_POINTS = 129


class FlipFlowModel:
    """A flip-flow screen described by a validated `Scenario`, solved in SI."""

    def __init__(self, scenario: Scenario, n_samples: int = SAMPLES_PER_PERIOD):
        self.scenario = scenario
        self.machine: Machine = to_si(scenario)
        self.matrices = SystemMatrices.of(self.machine)
        self.n_samples = n_samples

    @classmethod
    def example(cls) -> "FlipFlowModel":
        """The default preset (paper-calibrated)."""
        return cls(example_scenario())

    @cached_property
    def response(self) -> FrequencyResponse:
        return FrequencyResponse(self.matrices)

    @cached_property
    def steady_solver(self) -> SteadyStateSolver:
        return SteadyStateSolver(self.machine, self.response, self.n_samples)

    def run_modal(self) -> ModalResult:
        """Natural frequencies and modes (MODEL.md s.6)."""
        return run_modal(self.matrices)

    def run_steady_state(self, omega: float | None = None, t0: float = 0.0) -> SteadyState:
        """Periodic states with and without impact at ω (default: the operating speed)."""
        return self.steady_solver.solve(self.machine.omega if omega is None else omega, t0)

    def run_sweep(self, omegas: np.ndarray, with_impact: bool = True) -> SweepResult:
        """Amplitude-frequency curves at the angular frequencies `omegas` (MODEL.md s.5)."""
        return run_sweep(self.steady_solver, omegas, with_impact)

    def iter_sweep(self, omegas: np.ndarray, block: int = 20, with_impact: bool = True):
        """The same sweep in blocks of frequencies, for streaming."""
        return iter_sweep(self.steady_solver, omegas, block, with_impact)

    def run_solve(self, resonance_margin: float = RESONANCE_MARGIN) -> SolveResult:
        """Modal analysis, impact force and both steady states at the operating speed.

        Warnings flag natural frequencies within `resonance_margin` of 1-3x the speed."""
        modal = self.run_modal()
        steady = self.run_steady_state()
        without = single_harmonic_stats(steady.without_impact.harmonics[1])
        with_ = steady.with_impact.stats()
        impact = summarize_impact(steady.impact, self.steady_solver, steady.P)
        warnings = design_warnings(modal, steady.omega, impact, resonance_margin)
        return SolveResult(self.scenario, modal, steady, without, with_, impact, warnings)


def _refined_extremes(period: ImpactPeriod, solver: SteadyStateSolver, values: dict[str, np.ndarray]) -> dict[str, tuple[float, float]]:
    """sup and inf of each force component, refined by direct evaluation near the sampled extremes."""
    dtau = period.tau[1] - period.tau[0]
    out = {}
    for name, v in values.items():
        lo_hi = []
        for pick in (np.argmin, np.argmax):
            centre = period.tau[int(pick(v))]
            best = float(v[int(pick(v))])
            width = dtau
            for _ in range(2):
                tau = centre + np.linspace(-width, width, REFINE_POINTS)
                f = impact_forces(tau, period.inputs)
                fv = {"Fx": f.Fx, "Fy": f.Fy, "M1": f.M1}[name]
                i = int(pick(fv))
                if (pick is np.argmax and fv[i] > best) or (pick is np.argmin and fv[i] < best):
                    best, centre = float(fv[i]), tau[i]
                width = 2 * width / (REFINE_POINTS - 1)
            lo_hi.append(best)
        out[name] = (lo_hi[0], lo_hi[1])
    return out


def summarize_impact(period: ImpactPeriod, solver: SteadyStateSolver, P: float) -> ImpactSummary:
    """Extrema (refined), means, max|F|/P and the mean flying fraction (MODEL.md s.6)."""
    f = period.forces
    values = {"Fx": f.Fx, "Fy": f.Fy, "M1": f.M1}
    ext = _refined_extremes(period, solver, values) if period.inputs.m3 > 0 else {k: (0.0, 0.0) for k in values}
    e = {k: Extremum(ext[k][0], ext[k][1], float(np.mean(v))) for k, v in values.items()}
    return ImpactSummary(
        e["Fx"], e["Fy"], e["M1"],
        max(abs(e["Fx"].min), abs(e["Fx"].max)) / P,
        max(abs(e["Fy"].min), abs(e["Fy"].max)) / P,
        float(np.mean(f.flying_fraction)),
    )


def resonance_distances(natural_rad_s: np.ndarray, omega: float) -> np.ndarray:
    """(ω_n - k·ω)/(k·ω) for every mode (rows) and k in HARMONICS_CHECKED (columns)."""
    k = np.array(HARMONICS_CHECKED, dtype=float)
    return (np.asarray(natural_rad_s, dtype=float)[:, None] - k * omega) / (k * omega)


def resonance_flags(natural_rad_s: np.ndarray, omega: float, margin: float = RESONANCE_MARGIN) -> list[tuple[int, int, float]]:
    """(mode index, harmonic k, relative distance) for every ω_n within `margin` of k·ω, k = 1..3."""
    d = resonance_distances(natural_rad_s, omega)
    return [(i, k, float(d[i, j])) for i in range(d.shape[0]) for j, k in enumerate(HARMONICS_CHECKED)
            if abs(d[i, j]) < margin]


def resonance_text(mode: int, dof: str, k: int, d: float) -> str:
    """'mode 4 (phi) lies 4.3 % above the operating speed' for mode index `mode` at distance d from k·ω."""
    where = "the operating speed" if k == 1 else f"{k}× the operating speed"
    return f"mode {mode + 1} ({dof}) lies {abs(d) * 100:.1f} % {'above' if d > 0 else 'below'} {where}"


def design_warnings(modal: ModalResult, omega: float, impact: ImpactSummary,
                    margin: float = RESONANCE_MARGIN) -> list[str]:
    """Plain-language warnings a designer must see (resonance, no material flight)."""
    out = []
    for i, k, d in resonance_flags(modal.natural_frequencies_rad_s, omega, margin):
        out.append(f"{resonance_text(i, modal.dominant_dof(i), k, d)}: resonance risk")
    if impact.mean_flying_fraction == 0.0:
        out.append("the material never leaves the deck: no impact force")
    return out


__all__ = ["FlipFlowModel", "DOFS", "HARMONICS_CHECKED", "resonance_distances", "resonance_flags", "summarize_impact"]
