"""The report's per-preset computation: one solve, the paper's three studies and the 1-30 Hz sweep.

Shared by the reproduction table (app/report/reproduction.py), the live checks
(app/report/checks.py) and the figure data (app/report/paper_figures.py); computed once per preset and
process (`preset_run` is cached).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from flipflow.core.model import FlipFlowModel
from flipflow.core.presentation import dof_factor
from flipflow.core.results import SolveResult
from flipflow.core.scenario import Scenario, resolve
from flipflow.core.springs import SpringStiffness, rubber_spring
from flipflow.core.study import PAPER_STUDIES, StudyMember, paper_study
from flipflow.core.sweep import SweepResult

REPORT_PRESETS = ("paper-calibrated", "paper-printed")
TWO_PI = 2 * math.pi
MM = 1e3

# Rubber spring of section 2 (eqs 1-9)
SPRING_A_M, SPRING_B_M, SPRING_H_M = 0.240, 0.080, 0.040
SPRING_E_PA, SPRING_G_PA = 1.8e6, 0.6e6
SPRING_SHORE_HS = 50.0

SWEEP_F_MIN_HZ, SWEEP_F_MAX_HZ, SWEEP_POINTS = 1.0, 30.0, 146  # 0.2 Hz steps ...
RESONANCE_REFINE = (0.05, 13)  # ... plus 13 points within ±5 % of every natural frequency


@dataclass
class PresetRun:
    """Everything the table needs for one preset (studies computed once and reused)."""

    name: str
    scenario: Scenario
    model: FlipFlowModel
    solve: SolveResult
    studies: dict[str, list[StudyMember]]  # members carry sweeps for the figure preset
    study_grids: dict[str, np.ndarray]  # Hz, per study (empty without curves)
    baseline_sweep: SweepResult  # the preset itself, with impact, 1-30 Hz


def sweep_grid_hz(natural_hz: list[float]) -> np.ndarray:
    """1-30 Hz in 0.2 Hz steps, refined within ±5 % of every natural frequency in the range."""
    f = [np.linspace(SWEEP_F_MIN_HZ, SWEEP_F_MAX_HZ, SWEEP_POINTS)]
    span, n = RESONANCE_REFINE
    for fn in natural_hz:
        if SWEEP_F_MIN_HZ <= fn <= SWEEP_F_MAX_HZ:
            f.append(fn * (1 + np.linspace(-span, span, n)))
    grid = np.unique(np.round(np.concatenate(f), 6))
    return grid[(grid >= SWEEP_F_MIN_HZ) & (grid <= SWEEP_F_MAX_HZ)]


def _natural_hz(scenario: Scenario) -> list[float]:
    return list(FlipFlowModel(scenario).run_modal().natural_frequencies_rad_s / TWO_PI)


@lru_cache(maxsize=4)
def preset_run(name: str, with_curves: bool) -> PresetRun:
    """Solve, the three section-5 studies (with amplitude-frequency curves when `with_curves`)."""
    scenario = resolve(name)
    model = FlipFlowModel(scenario)
    solve = model.run_solve()
    studies, grids = {}, {}
    for study, (field, values) in PAPER_STUDIES.items():
        if with_curves:
            nat = [f for v in values(scenario) for f in _natural_hz(scenario.with_changes(**{field: v}))]
            grids[study] = sweep_grid_hz(nat)
            studies[study] = paper_study(scenario, study, TWO_PI * grids[study])
        else:
            studies[study] = paper_study(scenario, study)
    if with_curves:  # the baseline member of a study is the preset itself
        field, _ = PAPER_STUDIES["material_mass"]
        baseline = next(m.sweep for m in studies["material_mass"]
                        if math.isclose(m.value, getattr(scenario, field), rel_tol=1e-9))
    else:
        baseline = model.run_sweep(TWO_PI * sweep_grid_hz(list(solve.modal.natural_frequencies_rad_s / TWO_PI)))
    return PresetRun(name, scenario, model, solve, studies, grids, baseline)


def dof_scale(dof: str) -> float:
    """SI to the report's unit: mm for x1..y2, rad for φ."""
    return dof_factor(dof)


def springs_eg() -> SpringStiffness:
    """The section-2 rubber spring from E = 1.8, G = 0.6 MPa (eqs 3-9)."""
    return rubber_spring(SPRING_A_M, SPRING_B_M, SPRING_H_M, E=SPRING_E_PA, G=SPRING_G_PA)


def floating_peaks(run: PresetRun) -> dict[str, list[float]]:
    """Local maxima (Hz) of the floating frame's with-impact amplitude curves, for the peak-band rows."""
    sw = run.baseline_sweep
    f = sw.omega / TWO_PI
    out = {}
    for dof in ("x2", "y2"):
        a = sw.curve(dof)
        peaks = [float(f[i]) for i in range(1, len(a) - 1) if a[i] > a[i - 1] and a[i] >= a[i + 1]]
        out[dof] = [round(p, 2) for p in peaks]
    return out
