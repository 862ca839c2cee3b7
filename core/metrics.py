"""Study metrics: the figures every study, sensitivity and optimisation reports per scenario.

One table (`METRIC_TABLE`: name, SI unit, help) defines them; names carry their SI unit
(changes, ratios, strains and margins are dimensionless). Two numerics give them:
`headline` (the studies' truncated steady state, 256 harmonics) and `solved_metrics` (the
normal solve path, `FlipFlowModel.run_solve` + `run_design_checks`), which agree to MODEL.md s.6.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .checks import CheckLimits, Indicators, indicators, run_design_checks
from .matrices import DOFS
from .presentation import DOF_SI_UNIT
from .modal import undamped_modes
from .model import FlipFlowModel, resonance_distances
from .results import moving_without_impact
from .scenario import Scenario

STUDY_HARMONICS = 256
STUDY_UPSAMPLING = 4


@dataclass(frozen=True)
class Metric:
    name: str
    unit: str  # SI; "-" for a dimensionless figure
    help: str


def _si_unit(dof: str) -> str:
    return DOF_SI_UNIT[dof]


DOF_WORDS = {
    "x1": "main frame along the deck (x1)", "y1": "main frame normal to the deck (y1)",
    "x2": "floating frame relative to the main frame, along the deck (x2)",
    "y2": "floating frame relative to the main frame, normal to the deck (y2)",
    "phi": "rotation of the screen body (φ)",
}
_STRAIN = f"h = {CheckLimits().rubber_height * 1000:g} mm, the checks' default rubber height"

METRIC_TABLE: tuple[Metric, ...] = (
    tuple(Metric(f"amplitude_with_{d}_{_si_unit(d)}", _si_unit(d),
                 f"amplitude (max − min)/2 with impact over one steady period: {DOF_WORDS[d]}") for d in DOFS)
    + tuple(Metric(f"amplitude_without_{d}_{_si_unit(d)}", _si_unit(d),
                   f"amplitude without impact (excitation only): {DOF_WORDS[d]}") for d in DOFS)
    + tuple(Metric(f"change_{d}", "-", f"amplitude with impact / without − 1: {DOF_WORDS[d]}; null where it does "
                                       "not move without impact, exactly 0 where no impact force acts") for d in DOFS)
    + (
        Metric("Fx_max_over_P", "-", "max|F_x| / P of the impact force over one period, screen axes"),
        Metric("Fy_max_over_P", "-", "max|F_y| / P of the impact force over one period, screen axes"),
        Metric("resonance_margin_min", "-", "nearest resonance: min over modes and k = 1, 2, 3 of |ω_n − kω| / (kω)"),
        Metric("machine_index", "-", "machine index K = A·ω²/g, A the main frame's 0-peak amplitude along the "
                                     "excitation line x1·cos β + y1·sin β, with impact"),
        Metric("main_stroke_m", "m", "main-frame stroke: peak-to-peak of x1·cos β + y1·sin β, with impact"),
        Metric("floating_stroke_m", "m", "floating-frame stroke: peak-to-peak of x2 (relative, along the deck), "
                                         "with impact"),
        Metric("floating_accel_m_s2", "m/s²", "peak of √(ẍ2² + ÿ2²), the floating frame's acceleration relative "
                                              "to the main frame, with impact"),
        Metric("foundation_force_N", "N", "the larger side's dynamic vertical force amplitude on the foundation "
                                          "(isolation springs at ±l2), with impact"),
        Metric("foundation_force_ratio", "-", "foundation_force_N / (P/2), P/2 each side's share of the excitation"),
        Metric("isolation_ratio", "-", "max |F − mean F| / P of the total force on the foundation (both sides)"),
        Metric("isolation_ratio_side", "-", "the larger side's max |F_side − mean| / (P/2): rocking shows here, "
                                            "not in the total"),
        Metric("rubber_shear_strain", "-", f"x2 amplitude / h of the rubber shear springs ({_STRAIN})"),
        Metric("rubber_compression_strain", "-", f"y2 amplitude / h of the rubber shear springs ({_STRAIN})"),
    )
)
METRICS = tuple(m.name for m in METRIC_TABLE)
METRIC_UNITS = {m.name: m.unit for m in METRIC_TABLE}


def metric_index(name: str) -> int:
    return METRICS.index(name)


def metric_row(amp_with: np.ndarray, amp_without: np.ndarray, impact_free: bool, l2: float,
               Fx_over_P: float, Fy_over_P: float, margin: float, ind: Indicators) -> np.ndarray:
    """The METRICS in table order. `impact_free` (no impact force at all): the with-impact amplitudes
    are the without-impact ones and every change is exactly 0, so round-off cannot look like an effect."""
    amp_without = np.asarray(amp_without, dtype=float)
    amp_with = amp_without.copy() if impact_free else np.asarray(amp_with, dtype=float)
    moving = moving_without_impact(amp_without, l2)
    with np.errstate(divide="ignore", invalid="ignore"):
        change = np.where(moving, 0.0 if impact_free else amp_with / amp_without - 1, np.nan)
    return np.concatenate([amp_with, amp_without, change, [
        Fx_over_P, Fy_over_P, margin, ind.machine_index, ind.main_stroke_pp, ind.stroke_x2_pp,
        ind.floating_accel_peak, ind.foundation_force, ind.foundation_force_ratio, ind.isolation_ratio,
        max(ind.side_isolation_ratio), ind.shear_strain, ind.compression_strain]])


def headline(scenario: Scenario) -> np.ndarray:
    """The METRICS of one scenario (SI) at its operating speed with impact, in the studies' numerics."""
    model = FlipFlowModel(scenario)
    st = model.steady_solver.solve(model.machine.omega, harmonics=STUDY_HARMONICS)
    with_ = st.with_impact.stats(STUDY_UPSAMPLING)
    f = st.impact.forces
    wn, _ = undamped_modes(model.matrices)
    margin = float(np.min(np.abs(resonance_distances(wn, st.omega))))
    return metric_row(np.array([with_[d].amplitude for d in DOFS]), np.abs(st.without_impact.harmonics[1]),
                      not np.any(st.impact.generalized), model.machine.l2,
                      np.max(np.abs(f.Fx)) / st.P, np.max(np.abs(f.Fy)) / st.P, margin,
                      indicators(model, st.with_impact, st.P, st.impact.inputs.T))


def solved_metrics(scenario: Scenario) -> np.ndarray:
    """The METRICS through the normal solve path (run_solve, run_design_checks with default limits)."""
    model = FlipFlowModel(scenario)
    solved = model.run_solve()
    checks = run_design_checks(model, solved=solved)
    margin = float(np.min(np.abs(resonance_distances(solved.modal.natural_frequencies_rad_s, solved.omega))))
    return metric_row(np.array([solved.with_impact[d].amplitude for d in DOFS]),
                      np.array([solved.without_impact[d].amplitude for d in DOFS]),
                      not np.any(solved.steady.impact.generalized), model.machine.l2,
                      solved.impact.Fx_max_over_P, solved.impact.Fy_max_over_P, margin, checks.indicators)
