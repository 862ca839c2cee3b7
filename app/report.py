"""The validation report: the paper's figures reproduced, independent live checks, Figs 9-16.

`build_report()` computes everything (deterministic, about 5 s) and returns a
JSON-ready dict:

- `table`: every entry of `paper_figures` (core/data/presets.json) with the
  paper's value and flipflow's value for each preset, in the paper's unit, the
  difference and a verdict. Each quantity string is mapped to a computation by
  the explicit table `FIGURE_MAP` (regular expression -> function); a figure
  that matches no pattern (or more than one) is an error.
- `checks`: independent checks computed live (solve_ivp, more time samples,
  scipy quad, scipy eigh, the printed rubber-spring figures of MODEL.md).
- `figures`: the data of the paper's Figs 9-16 for the default preset,
  downsampled for the web page; `write_figures(dir)` draws the same figures as
  PNG files with matplotlib.

Verdicts:
- "contradicts the model": `consistent_with_model` is false — the paper's own
  equations rule the figure out (reason from the figure's note, MODEL.md s.9).
- "not computable": qualitative figures (peak bands) or one the paper does not
  define precisely enough (the y2 'secondary peak').
- "reproduced": |flipflow - paper| <= the tolerance of the figure's unit
  (`TOLERANCES`).
- "not reproduced": consistent with the model, but the preset's inputs (fitted
  in paper-calibrated, assumed in paper-printed) miss it by more.

`add_paper_command(subparsers)` registers `flipflow paper`; `report_router()`
serves GET /api/report and GET /report.
"""

from __future__ import annotations

import argparse
import json
import math
import re
import sys
import threading
from dataclasses import dataclass
from decimal import Decimal
from functools import lru_cache
from pathlib import Path
from typing import Any, Callable

import numpy as np
from fastapi import APIRouter
from fastapi.responses import FileResponse, Response

from core.impact import ImpactInputs, impact_forces
from core.matrices import DOFS
from core.model import FlipFlowModel
from core.results import SolveResult
from core.scenario import Scenario, default_preset_name, paper_figures, presets, resolve
from core.springs import rubber_spring, shear_modulus_from_shore, tensile_modulus_from_shore
from core.steady import PeriodicResponse, excitation_vector, generalized_impact_force
from core.study import PAPER_STUDIES, StudyMember, paper_study
from core.sweep import SweepResult
from core.transient import from_rest

STATIC_DIR = Path(__file__).resolve().parent.parent / "static"
REPORT_PRESETS = ("paper-calibrated", "paper-printed")
TWO_PI = 2 * math.pi
MM = 1e3

# Rubber spring of section 2 (eqs 1-9)
SPRING_A_M, SPRING_B_M, SPRING_H_M = 0.240, 0.080, 0.040
SPRING_E_PA, SPRING_G_PA = 1.8e6, 0.6e6
SPRING_SHORE_HS = 50.0

# Figures
TRANSIENT_DURATION_S = 20.0  # the slowest modes decay with 1/(ζ ω_n) ≈ 6 s: 20 s leaves ~3 %
TRANSIENT_SAMPLES_PER_PERIOD = 64
SWEEP_F_MIN_HZ, SWEEP_F_MAX_HZ, SWEEP_POINTS = 1.0, 30.0, 146  # 0.2 Hz steps ...
RESONANCE_REFINE = (0.05, 13)  # ... plus 13 points within ±5 % of every natural frequency
FIG9_PERIODS = 2
WEB_TRANSIENT_BUCKETS = 700  # min/max envelope buckets per transient series in the JSON
WEB_PERIOD_POINTS = 256

VERDICTS = ("reproduced", "not reproduced", "contradicts the model", "not computable")


# --------------------------------------------------------------------------- tolerances

@dataclass(frozen=True)
class Tolerance:
    """|flipflow - paper| <= max(relative·|paper|, absolute); `printed` adds half a unit of the
    paper's last printed digit instead (for closed-form figures whose inputs are all given)."""

    relative: float
    absolute: float
    printed_digits: bool
    rule: str

    def of(self, paper_value: float, printed: str) -> float:
        if self.printed_digits:
            return half_unit_of_last_digit(printed)
        return max(self.relative * abs(paper_value), self.absolute)


TOLERANCES: dict[str, Tolerance] = {
    "mm": Tolerance(0.05, 0.05, False, "5 % of the paper's value, at least 0.05 mm"),
    "rad": Tolerance(0.05, 1e-4, False, "5 % of the paper's value, at least 1e-4 rad"),
    "%": Tolerance(0.05, 1.0, False, "5 % of the paper's value, at least 1 percentage point"),
    "-": Tolerance(0.05, 0.005, False, "5 % of the paper's value, at least 0.005"),
    "MPa": Tolerance(0.0, 0.0, True, "rounds to the paper's printed digits (closed form, eqs 1-2)"),
    "kN/m": Tolerance(0.0, 0.0, True, "rounds to the paper's printed digits (closed form, eqs 3-9)"),
    "Hz": Tolerance(0.0, 0.0, True, "qualitative bands: not compared"),
}
# Dimensionless figures that are closed-form (section 2): printed digits as for MPa and kN/m
CLOSED_FORM = Tolerance(0.0, 0.0, True, "rounds to the paper's printed digits (closed form, eqs 3-9)")
TOLERANCE_WHY = ("The section-4/5 figures come from the paper's Runge-Kutta runs of a model whose "
                 "excitation force, J1, k2y and impact geometry it does not give, read off curves: "
                 "a 5 % band. The section-2 spring figures (E, G, K_x, K_y and the K_y/K_x ratio) are "
                 "closed-form with every input given: they must round to the printed digits.")


def half_unit_of_last_digit(printed: str) -> float:
    """0.005 for '2.30', 0.5 for '331015', 5e-6 for '0.03386' (printed = repr of the paper's value)."""
    d = Decimal(printed)
    return 0.5 * 10.0 ** d.as_tuple().exponent


def printed_text(value: float) -> str:
    """The paper's value as the shipped data prints it (shortest repr)."""
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") and "e" not in text else text


# --------------------------------------------------------------------------- per-preset computation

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


# --------------------------------------------------------------------------- the figure map

class NotComputable(str):
    """The reason a figure cannot be computed (a str subclass, returned instead of a number)."""


Compute = Callable[[PresetRun, re.Match], "float | NotComputable"]
DOF_RE = r"(x1|y1|x2|y2|phi)"


def _dof_scale(dof: str) -> float:
    return 1.0 if dof == "phi" else MM


def _stat(case: str) -> Compute:
    """x1/.../phi amplitude, offset, maximum, minimum with or without impact (mm or rad)."""
    key = {"amplitude": "amplitude", "offset": "offset", "maximum": "max", "minimum": "min",
           "overall shift": "offset"}

    def compute(run: PresetRun, m: re.Match) -> float:
        dof, what = m.group(1), m.group(2)
        stats = run.solve.with_impact if case == "with" else run.solve.without_impact
        return getattr(stats[dof], key[what]) * _dof_scale(dof)
    return compute


def _amplitude_change(run: PresetRun, m: re.Match) -> float:
    change = run.solve.amplitude_change[m.group(1)]
    return NotComputable("the DOF does not move without impact") if change is None else 100.0 * change


def _study_change(study: str, pick: Callable[[re.Match, list[StudyMember]], StudyMember]) -> Compute:
    def compute(run: PresetRun, m: re.Match) -> float:
        member = pick(m, run.studies[study])
        change = member.solve.amplitude_change[m.group(1)]
        return NotComputable("the DOF does not move without impact") if change is None else 100.0 * change
    return compute


def _by_value(m: re.Match, members: list[StudyMember]) -> StudyMember:
    value = float(m.group(2))
    hits = [s for s in members if math.isclose(s.value, value, rel_tol=1e-9)]
    if len(hits) != 1:
        raise LookupError(f"no study member with value {value}")
    return hits[0]


def _by_level(m: re.Match, members: list[StudyMember]) -> StudyMember:
    return members[("low", "middle", "high").index(m.group(2))]


def _springs_eg():
    return rubber_spring(SPRING_A_M, SPRING_B_M, SPRING_H_M, E=SPRING_E_PA, G=SPRING_G_PA)


def _not_computable(reason: str) -> Compute:
    return lambda run, m: NotComputable(reason)


PEAK_BAND_REASON = ("qualitative: the paper reports 'significant amplitude fluctuations' of the floating "
                    "frame within 5-10 Hz and 20-25 Hz without a criterion for a peak or a band edge")
SECONDARY_PEAK_REASON = ("not defined precisely enough to compute: the paper does not say what the "
                         "'cyclical peak caused by smaller shocks' is measured from (a local maximum of y2 "
                         "above the mean, below the maximum, or a Fourier component) nor over which period")


@dataclass(frozen=True)
class FigureMapping:
    pattern: str  # a regular expression that must match the whole quantity string
    compute: Compute
    tolerance: Tolerance | None = None  # None: the unit's tolerance


FIGURE_MAP: tuple[FigureMapping, ...] = (
    FigureMapping(r"rubber tensile modulus E \(eq 1, 50 HS\)",
                  lambda run, m: tensile_modulus_from_shore(SPRING_SHORE_HS) / 1e6),
    FigureMapping(r"rubber shear modulus G \(eq 2, 50 HS\)",
                  lambda run, m: shear_modulus_from_shore(SPRING_SHORE_HS) / 1e6),
    FigureMapping(r"shear stiffness of one shear spring K_x \(eqs 3-4\)", lambda run, m: _springs_eg().kx_one / 1e3),
    FigureMapping(r"compression stiffness of one shear spring K_y \(eqs 5-9\)",
                  lambda run, m: _springs_eg().ky_one / 1e3),
    FigureMapping(r"compression/shear stiffness ratio K_y/K_x", lambda run, m: _springs_eg().ratio, CLOSED_FORM),
    FigureMapping(r"max\|F_x\| / P \(impact force, screen axes\)", lambda run, m: run.solve.impact.Fx_max_over_P),
    FigureMapping(r"max\|F_y\| / P \(impact force, screen axes\)", lambda run, m: run.solve.impact.Fy_max_over_P),
    FigureMapping(DOF_RE + r" (amplitude) without impact( \(implied: .*\))?", _stat("without")),
    FigureMapping(DOF_RE + r" (amplitude|offset|maximum|minimum) with impact", _stat("with")),
    FigureMapping(r"(phi) (overall shift) with impact", _stat("with")),
    FigureMapping(DOF_RE + r" amplitude change with impact", _amplitude_change),
    FigureMapping(DOF_RE + r" amplitude change with impact, material mass = (\d+(?:\.\d+)?) kg",
                  _study_change("material_mass", _by_value)),
    FigureMapping(DOF_RE + r" amplitude change with impact, binding coefficient = (\d+(?:\.\d+)?)",
                  _study_change("binding_coefficient", _by_value)),
    FigureMapping(DOF_RE + r" amplitude change with impact, (low|middle|high) material acceleration"
                  r" \(values not given by the paper\)", _study_change("material_acceleration", _by_level)),
    FigureMapping(r"y2 secondary \(cyclical\) peak with impact, fraction of amplitude",
                  _not_computable(SECONDARY_PEAK_REASON)),
    FigureMapping(r"floating-frame impact peak band [12], (lower|upper) edge", _not_computable(PEAK_BAND_REASON)),
)


class UnmappedFigure(LookupError):
    """A paper figure that no pattern of FIGURE_MAP (or more than one) matches."""


def mapping_for(quantity: str) -> tuple[FigureMapping, re.Match]:
    """The one mapping whose pattern matches the whole quantity string."""
    hits = [(fm, m) for fm in FIGURE_MAP if (m := re.fullmatch(fm.pattern, quantity))]
    if len(hits) != 1:
        raise UnmappedFigure(f"{quantity!r} matches {len(hits)} patterns of FIGURE_MAP (need exactly 1)")
    return hits[0]


def _study_member_value(quantity: str, run: PresetRun) -> tuple[str, float] | None:
    """(study, member value) of a section-5 figure, else None (used for the data consistency scan)."""
    _, m = mapping_for(quantity)
    if "material mass =" in quantity:
        return "material_mass", _by_value(m, run.studies["material_mass"]).value
    if "binding coefficient =" in quantity:
        return "binding_coefficient", _by_value(m, run.studies["binding_coefficient"]).value
    if "material acceleration" in quantity:
        return "material_acceleration", _by_level(m, run.studies["material_acceleration"]).value
    return None


# --------------------------------------------------------------------------- the table

def _strip_model_values(note: str) -> str:
    """The note without its 'model: ...' numbers (the report shows live values instead)."""
    parts = [p.strip() for p in re.split(r";\s*", note)]
    return "; ".join(p for p in parts if p and not re.match(r"model( \(|:)", p))


# Why a figure contradicts the model (MODEL.md s.7, s.9), added to the figure's own note
CONTRADICTION_REASONS: tuple[tuple[str, str], ...] = (
    (r"y1 (maximum|minimum|amplitude) with impact|y1 amplitude without impact.*",
     "MODEL.md s.9: y1 = 5.42 mm without impact with x1 = 2.30 mm at β = 64° needs a k2y that makes y2 "
     "18 to 80 times larger than the 0.50 mm printed; with y2 = 0.50 mm the model fixes y1's amplitude"),
    (r"x2 offset with impact",
     "MODEL.md s.9: offsets are K⁻¹ times the mean force, so x2_off/x1_off must equal k1x/(k2x + k3x) = 0.913"),
    (r"y2 offset with impact", "MODEL.md s.9: y2_off/y1_off = k1y/k2y forces k2y ≈ 2.5e8 N/m"),
    (r"phi overall shift with impact",
     "the paper's own φ maximum and minimum put the mean near -2.65e-3 rad, not -3.386e-2 rad"),
    (r".* amplitude change with impact, .*",
     "MODEL.md s.9: section 5 and section 4 give different changes for the same baseline case"),
    (r"(shear|compression) stiffness of one shear spring.*|compression/shear stiffness ratio.*",
     "MODEL.md s.7: the paper prints 296.68, 2529.2 and 8.525, which no reading of eqs 3-9 reproduces"),
)


def contradiction_reason(quantity: str, note: str) -> str:
    """The figure's note (without model numbers) and the MODEL.md reason that applies to it."""
    reason = _strip_model_values(note)
    for pattern, why in CONTRADICTION_REASONS:
        if re.fullmatch(pattern, quantity):
            if "MODEL.md" not in reason:
                reason = f"{reason}; {why}" if reason else why
            break
    return reason or "presets.json marks it inconsistent with the model's own equations (MODEL.md s.9)"


def _fmt(x: float) -> str:
    return f"{x:.4g}"


def _context(quantity: str, run: PresetRun) -> str:
    """For the peak-band rows: flipflow's own floating-frame peaks inside the band (context only)."""
    m = re.fullmatch(r"floating-frame impact peak band ([12]), .*", quantity)
    if not m:
        return ""
    lo, hi = {"1": (5.0, 10.0), "2": (20.0, 25.0)}[m.group(1)]
    peaks = _floating_peaks(run)
    inside = {d: [f for f in v if lo <= f <= hi] for d, v in peaks.items()}
    text = "; ".join(f"{d} at {', '.join(f'{f:g}' for f in v)} Hz" for d, v in inside.items() if v)
    return (f". For context, flipflow's floating-frame curves with impact peak inside {lo:g}-{hi:g} Hz: "
            f"{text or 'nowhere'}")


def figure_row(fig: dict[str, Any], runs: dict[str, PresetRun]) -> dict[str, Any]:
    fm, m = mapping_for(fig["quantity"])
    unit = fig["unit"]
    tol_rule = fm.tolerance or TOLERANCES[unit]
    paper = float(fig["paper_value"])
    printed = printed_text(paper)
    row = {"quantity": fig["quantity"], "section": fig["section"], "unit": unit, "paper_value": paper,
           "consistent_with_model": bool(fig["consistent_with_model"]), "note": fig["note"],
           "pattern": fm.pattern, "tolerance_rule": tol_rule.rule, "results": {}}
    for name, run in runs.items():
        value = fm.compute(run, m)
        res: dict[str, Any] = {"value": None, "difference": None, "relative_difference": None,
                               "tolerance": None, "within_tolerance": None}
        if isinstance(value, NotComputable):
            computable = False
        else:
            computable = True
            value = float(value)
            if not math.isfinite(value):
                raise ValueError(f"{fig['quantity']}: flipflow's value is not finite")
            tol = tol_rule.of(paper, printed)
            diff = value - paper
            res.update(value=value, difference=diff, tolerance=tol,
                       relative_difference=diff / abs(paper) if paper != 0 else None,
                       within_tolerance=bool(abs(diff) <= tol * (1 + 1e-12)))
        if not fig["consistent_with_model"]:
            verdict = "contradicts the model"
            detail = contradiction_reason(fig["quantity"], fig["note"])
        elif not computable:
            verdict, detail = "not computable", str(value) + _context(fig["quantity"], run)
        elif res["within_tolerance"]:
            verdict = "reproduced"
            detail = f"within ±{_fmt(res['tolerance'])} {unit} ({tol_rule.rule})"
        else:
            verdict = "not reproduced"
            how = ("the calibrated inputs cannot be fitted to it" if name == "paper-calibrated"
                   else "with the preset's assumed inputs")
            rel = res["relative_difference"]
            shown_unit = "percentage points" if unit == "%" else unit
            rel_text = f" ({rel * 100:+.1f} % relative)" if rel is not None else ""
            detail = (f"{how}: off by {diff:+.4g} {shown_unit}{rel_text}; "
                      f"tolerance ±{_fmt(res['tolerance'])} {shown_unit}")
        res["verdict"], res["detail"] = verdict, detail
        row["results"][name] = res
    return row


def data_issues(table: list[dict[str, Any]], runs: dict[str, PresetRun]) -> list[str]:
    """Section-5 figures whose `consistent_with_model` flag disagrees with being the baseline case.

    MODEL.md s.9: section 5 repeats the section-4 baseline case (m = 6000 kg, η = 0.2, the preset's
    T) with different changes, so exactly the baseline member of each study contradicts section 4.
    """
    run = runs[default_preset_name()] if default_preset_name() in runs else next(iter(runs.values()))
    base = run.scenario
    issues = []
    for row in table:
        sv = _study_member_value(row["quantity"], run)
        if sv is None:
            continue
        study, value = sv
        field = PAPER_STUDIES[study][0]
        is_baseline = math.isclose(getattr(base, field), value, rel_tol=1e-9)
        if is_baseline == row["consistent_with_model"]:
            issues.append(
                f"{row['quantity']!r} ({row['paper_value']:g} %): {'is' if is_baseline else 'is not'} the "
                f"section-4 baseline case ({field} = {getattr(base, field):g}) but presets.json marks it "
                f"consistent_with_model = {str(row['consistent_with_model']).lower()}")
    return issues


def summary_counts(table: list[dict[str, Any]], preset: str) -> dict[str, int]:
    counts = {v: 0 for v in VERDICTS}
    for row in table:
        counts[row["results"][preset]["verdict"]] += 1
    return counts


# --------------------------------------------------------------------------- live checks

def _check(group: str, name: str, labels: list[str], flipflow: list[float], reference: list[float],
           tolerance: list[float] | float, unit: str, detail: str = "",
           difference: list[float] | None = None) -> dict[str, Any]:
    diff = difference if difference is not None else [a - b for a, b in zip(flipflow, reference)]
    tols = tolerance if isinstance(tolerance, list) else [tolerance] * len(diff)
    passed = all(abs(d) <= t for d, t in zip(diff, tols))
    return {"group": group, "name": name, "labels": labels, "flipflow": [float(x) for x in flipflow],
            "reference": [float(x) for x in reference], "difference": [float(x) for x in diff],
            "tolerance": [float(t) for t in tols], "unit": unit, "passed": bool(passed), "detail": detail}


def _matrices_from_fields(s: Scenario) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """M, K, C of eqs 15-17 rebuilt from the scenario fields (mass placement per MODEL.md s.1)."""
    mp = s.binding_coefficient * s.material_mass_kg
    add_main, add_float = {"floating": (0.0, mp), "split": (mp / 2, mp / 2), "main": (mp, 0.0),
                           "none": (0.0, 0.0)}[s.mass_placement]
    m1, m2 = s.m1_kg + add_main, s.m2_kg + add_float
    M = np.zeros((5, 5))
    M[0, 0] = M[1, 1] = m1 + m2
    M[0, 2] = M[2, 0] = M[1, 3] = M[3, 1] = M[2, 2] = M[3, 3] = m2
    M[4, 4] = s.J1_kg_m2
    K = np.diag([s.k1x_N_per_m, s.k1y_N_per_m, s.k2x_N_per_m + s.k3x_N_per_m, s.k2y_N_per_m,
                 s.k1y_N_per_m * s.l2_m ** 2])
    C = np.diag([s.c1x_N_s_per_m, s.c1y_N_s_per_m, s.c2x_N_s_per_m + s.c3x_N_s_per_m, s.c2y_N_s_per_m,
                 s.c1y_N_s_per_m * s.l2_m ** 2])
    return M, K, C


def check_natural_frequencies(run: PresetRun) -> dict[str, Any]:
    import scipy.linalg

    M, K, _ = _matrices_from_fields(run.scenario)
    ref = np.sqrt(np.clip(scipy.linalg.eigh(K, M, eigvals_only=True), 0, None)) / TWO_PI
    ours = run.solve.modal.natural_frequencies_rad_s / TWO_PI
    return _check("natural frequencies", f"natural frequencies vs scipy.linalg.eigh(K, M), {run.name}",
                  [f"f{i + 1}" for i in range(5)], list(ours), list(ref), [1e-6 * f for f in ref], "Hz",
                  "K, M rebuilt from the scenario fields (eqs 15-16); tolerance 1e-6 relative (MODEL.md s.6)")


def _ivp_period_stats(model: FlipFlowModel, response: PeriodicResponse, psi: float | None,
                      inputs: ImpactInputs | None, periods: int = 3, samples: int = 2048) -> np.ndarray:
    """Integrate M q'' + C q' + K q = F(t) with DOP853 from the periodic state at t = 0 over
    `periods` periods; (amplitude, offset) per DOF over the last period, shape (5, 2)."""
    from scipy.integrate import solve_ivp

    m = model.machine
    M, K, C = _matrices_from_fields(model.scenario)
    Minv = np.linalg.inv(M)
    omega = response.omega
    P = m.excitation_force(omega)
    e = excitation_vector(m)

    def force(t: float) -> np.ndarray:
        f = P * math.sin(omega * t) * e
        if inputs is not None:
            fi = impact_forces(np.array([t + psi / omega]), inputs)  # τ = t + ψ/ω (MODEL.md s.0 item 4)
            f = f + generalized_impact_force(fi, m.force_split)[:, 0]
        return f

    def rhs(t: float, z: np.ndarray) -> np.ndarray:
        return np.concatenate([z[5:], Minv @ (force(t) - C @ z[5:] - K @ z[:5])])

    z0 = np.concatenate([response.at(np.zeros(1))[:, 0], response.derivative().at(np.zeros(1))[:, 0]])
    period = TWO_PI / omega
    t_eval = (periods - 1) * period + np.arange(samples) * period / samples
    scale = np.maximum(np.abs(z0), 1e-6)
    sol = solve_ivp(rhs, (0.0, periods * period), z0, method="DOP853", t_eval=t_eval, rtol=1e-10,
                    atol=1e-10 * np.concatenate([scale[:5], scale[5:]]), max_step=period / 64)
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    q = sol.y[:5]
    return np.stack([(q.max(axis=1) - q.min(axis=1)) / 2, q.mean(axis=1)], axis=1)


def check_ivp(run: PresetRun) -> list[dict[str, Any]]:
    """Harmonic steady states vs solve_ivp (DOP853) started on them, with and without impact."""
    st = run.solve.steady
    out = []
    cases = (("with impact", st.with_impact, run.solve.with_impact, st.psi, st.impact.inputs),
             ("without impact", st.without_impact, run.solve.without_impact, None, None))
    for case, response, stats, psi, inputs in cases:
        ref = _ivp_period_stats(run.model, response, psi, inputs)
        for i, dof in enumerate(DOFS):
            s = stats[dof]
            scale = _dof_scale(dof)
            unit = "rad" if dof == "phi" else "mm"
            if case == "with impact":
                tol = 1e-3 * max(s.amplitude, abs(s.offset))  # MODEL.md s.6
                rule = "1e-3 × max(amplitude, |offset|) (MODEL.md s.6)"
            else:
                tol = 1e-4 * s.amplitude
                rule = "1e-4 × amplitude (MODEL.md s.6)"
            out.append(_check(
                "steady state vs solve_ivp", f"harmonic steady state vs solve_ivp DOP853, {case}, {dof}",
                ["amplitude", "offset"], [s.amplitude * scale, s.offset * scale],
                [ref[i, 0] * scale, ref[i, 1] * scale], tol * scale, unit,
                f"{run.name}: integrated from the harmonic periodic state at t = 0 over 3 periods "
                f"(rtol 1e-10), last period compared; tolerance {rule}"))
    return out


def _section4_figures(solve: SolveResult) -> dict[str, float]:
    """The solve-level figures (normalized as MODEL.md s.6 for comparison)."""
    out = {}
    for dof in DOFS:
        s = solve.with_impact[dof]
        scale = max(s.amplitude, abs(s.offset))
        for k in ("amplitude", "offset", "max", "min"):
            out[f"{dof} {k} with impact / max(amp, |off|)"] = getattr(s, k) / scale
    return out


def check_sample_convergence(run: PresetRun) -> list[dict[str, Any]]:
    """The reported figures with 4096 time samples per period against the default 2048."""
    fine = FlipFlowModel(run.scenario, n_samples=4096).run_solve()
    coarse = run.solve
    rows = []
    # DOF statistics with impact, normalized by max(amplitude, |offset|) of the DOF (MODEL.md s.6)
    worst, worst_name, vals = -1.0, "", (0.0, 0.0)
    for dof in DOFS:
        c, f = coarse.with_impact[dof], fine.with_impact[dof]
        scale = max(f.amplitude, abs(f.offset))
        for k in ("amplitude", "offset", "max", "min"):
            d = abs(getattr(c, k) - getattr(f, k)) / scale
            if d > worst:
                worst, worst_name, vals = d, f"{dof} {k}", (getattr(c, k) / scale, getattr(f, k) / scale)
    rows.append(_check("convergence", "time samples 2048 vs 4096: with-impact amplitude/offset/max/min",
                       [worst_name + " / max(amp, |off|)"], [vals[0]], [vals[1]], 1e-3, "-",
                       f"{run.name}: largest change over all DOFs and statistics, relative to "
                       f"max(amplitude, |offset|); tolerance 1e-3 (MODEL.md s.6)"))
    worst, worst_name, vals = -1.0, "", (0.0, 0.0)
    for dof in DOFS:
        c, f = coarse.amplitude_change[dof], fine.amplitude_change[dof]
        if c is None or f is None:
            continue
        if abs(c - f) > worst:
            worst, worst_name, vals = abs(c - f), f"{dof} amplitude change", (c, f)
    rows.append(_check("convergence", "time samples 2048 vs 4096: amplitude changes with impact",
                       [worst_name], [vals[0]], [vals[1]], 1e-3, "-",
                       f"{run.name}: largest change (amp_with/amp_without - 1); tolerance 1e-3 absolute"))
    rows.append(_check("convergence", "time samples 2048 vs 4096: max|F_x|/P, max|F_y|/P",
                       ["max|F_x|/P", "max|F_y|/P"],
                       [coarse.impact.Fx_max_over_P, coarse.impact.Fy_max_over_P],
                       [fine.impact.Fx_max_over_P, fine.impact.Fy_max_over_P], 1e-3, "-",
                       f"{run.name}: tolerance 1e-3 absolute (MODEL.md s.6)"))
    return rows


def _quad_pos_cos(omega: float, a: float, b: float) -> float:
    """∫_a^b max(cos ωt, 0) dt by quad, split at the kinks."""
    from scipy.integrate import quad

    kinks = []
    k = math.ceil((omega * a - 0.5 * math.pi) / math.pi)
    while (0.5 * math.pi + k * math.pi) / omega < b:
        kinks.append((0.5 * math.pi + k * math.pi) / omega)
        k += 1
    edges = [a] + kinks + [b]
    return sum(quad(lambda t: max(math.cos(omega * t), 0.0), lo, hi, epsabs=0, epsrel=1e-13, limit=200)[0]
               for lo, hi in zip(edges[:-1], edges[1:]) if hi > lo)


def arc_integrals_by_quad(tau: float, p: ImpactInputs) -> dict[str, float]:
    """F_x1, F_y1, M_x1, M_y1, M1, F_x, F_y at one launch time, eqs 20-40 as MODEL.md s.3 reads them,
    with scipy.integrate.quad in α over the flying interval, cut every π/2 of phase ω·t2."""
    from scipy.integrate import quad

    g, w, Bw = p.g, p.omega, p.B * p.omega
    v2 = Bw * math.cos(w * tau)
    v3 = p.T * _quad_pos_cos(w, tau, tau + p.t1)
    vx0 = v2 * math.cos(p.beta) + v3 * math.sin(p.gamma)
    vy0 = v2 * math.sin(p.beta) + v3 * math.cos(p.gamma)
    v0, th = math.hypot(vx0, vy0), math.atan2(vy0, vx0)
    lo, hi = max(0.0, -th), min(p.delta, math.pi - th)
    out = {"Fx1": 0.0, "Fy1": 0.0, "Mx1": 0.0, "My1": 0.0}
    if hi > lo and v0 > 0:
        ct, st = math.cos(th), math.sin(th)
        yc, xc = p.R1 * math.cos(p.sigma1), p.R1 * math.sin(p.sigma1)

        def t2(a: float) -> float:
            return 2 * v0 * math.sin(a + th) / (g * math.cos(a))

        def dv(a: float) -> tuple[float, float]:
            cp = math.cos(w * (tau + t2(a)))
            return v0 * ct - Bw * ct * cp, v0 * st - g * t2(a) - Bw * st * cp

        f = {"Fx1": lambda a: dv(a)[0], "Fy1": lambda a: dv(a)[1],
             "Mx1": lambda a: dv(a)[0] * (p.R * math.cos(a) - yc),
             "My1": lambda a: dv(a)[1] * (xc - p.R * math.sin(a))}
        n = max(1, math.ceil(abs(w * (t2(hi) - t2(lo))) / (0.5 * math.pi)))
        cuts = np.arctan(np.linspace(math.tan(lo), math.tan(hi), n + 1))
        cuts[0], cuts[-1] = lo, hi
        coef = p.m3 / (p.delta * p.impact_duration)
        for key, fn in f.items():
            out[key] = coef * sum(quad(fn, a, b, epsabs=0, epsrel=1e-12, limit=200)[0]
                                  for a, b in zip(cuts[:-1], cuts[1:]))
    cg, sg = math.cos(p.gamma), math.sin(p.gamma)
    out["M1"] = out["Mx1"] + out["My1"]
    out["Fx"] = out["Fx1"] * cg - out["Fy1"] * sg
    out["Fy"] = out["Fx1"] * sg + out["Fy1"] * cg
    return out


QUAD_REL_TOL = 1e-9


def check_arc_quadrature(run: PresetRun) -> list[dict[str, Any]]:
    """core.impact.impact_forces against scipy quad at a few launch times τ."""
    st = run.solve.steady
    p = st.impact.inputs
    # MODEL.md's two sample launch times, four spread over the flying part of the period, one at rest
    flying = np.flatnonzero(st.impact.forces.flying_fraction > 0)
    resting = np.flatnonzero(st.impact.forces.flying_fraction == 0)
    picks = list(flying[np.linspace(0, len(flying) - 1, 4).astype(int)]) if len(flying) else []
    picks += list(resting[len(resting) // 2: len(resting) // 2 + 1])
    taus = [0.0, 0.004] + [float(st.impact.tau[i]) for i in picks]
    rows = []
    for tau in taus:
        ref = arc_integrals_by_quad(tau, p)
        f = impact_forces(np.array([tau]), p)
        ours = [f.Fx1[0], f.Fy1[0], f.Mx1[0], f.My1[0]]
        refs = [ref["Fx1"], ref["Fy1"], ref["Mx1"], ref["My1"]]
        fscale = max(abs(ref["Fx1"]), abs(ref["Fy1"]), 1e-6 * st.P)
        mscale = max(abs(ref["Mx1"]), abs(ref["My1"]), 1e-6 * st.P)
        rows.append(_check("arc quadrature", f"impact_forces vs scipy quad at τ = {tau:.6f} s",
                           ["F_x1 [N]", "F_y1 [N]", "M_x1 [N·m]", "M_y1 [N·m]"], ours, refs,
                           [QUAD_REL_TOL * fscale] * 2 + [QUAD_REL_TOL * mscale] * 2, "N, N·m",
                           f"{run.name}: eqs 20-38 integrated in α by quad (epsrel 1e-12, cut every π/2 of "
                           f"ω·t2); tolerance {QUAD_REL_TOL:g} × the largest component"))
    return rows


# MODEL.md s.0: the worked sample (paper-calibrated, 813 rpm)
WORKED_SAMPLE = (
    (0.0, {"Fx": "331015", "Fy": "-420642", "M1": "-418466"}),
    (0.004, {"Fx": "308701", "Fy": "-413060", "M1": "-434496"}),
)


def check_worked_sample(run: PresetRun) -> list[dict[str, Any]]:
    p = run.solve.steady.impact.inputs
    rows = []
    for tau, printed in WORKED_SAMPLE:
        f = impact_forces(np.array([tau]), p)
        ours = [f.Fx[0], f.Fy[0], f.M1[0]]
        refs = [float(printed[k]) for k in ("Fx", "Fy", "M1")]
        rows.append(_check("worked sample", f"MODEL.md s.0 worked sample at τ = {tau:g} s",
                           ["F_x [N]", "F_y [N]", "M1 [N·m]"], ours, refs,
                           [half_unit_of_last_digit(printed[k]) + 1e-6 * abs(float(printed[k]))
                            for k in ("Fx", "Fy", "M1")], "N, N·m",
                           f"{run.name}: the printed values of MODEL.md s.0 (6 digits; tolerance half a unit "
                           f"of the last digit plus 1e-6 relative for the rounded B and ψ)"))
    return rows


# MODEL.md s.7: the rubber-spring values it prints
SPRING_PRINTED = {"kx_EG": "285.36", "ky_EG": "2331.5", "ratio_EG": "8.170",
                  "E_shore": "1.823", "G_shore": "0.6077", "kx_shore": "289.0", "ky_shore": "2361.2"}


def check_springs() -> list[dict[str, Any]]:
    eg = _springs_eg()
    sh = rubber_spring(SPRING_A_M, SPRING_B_M, SPRING_H_M, hardness_hs=SPRING_SHORE_HS)
    P = SPRING_PRINTED
    rows = [
        _check("rubber springs", "eqs 3-9 from E = 1.8, G = 0.6 MPa vs MODEL.md s.7",
               ["K_x [kN/m]", "K_y [kN/m]", "K_y/K_x"], [eg.kx_one / 1e3, eg.ky_one / 1e3, eg.ratio],
               [float(P["kx_EG"]), float(P["ky_EG"]), float(P["ratio_EG"])],
               [half_unit_of_last_digit(P[k]) for k in ("kx_EG", "ky_EG", "ratio_EG")], "kN/m, -",
               "a = 240, b = 80, h = 40 mm; must round to the printed digits"),
        _check("rubber springs", "eqs 1-2 at 50 HS vs MODEL.md s.7", ["E [MPa]", "G [MPa]"],
               [sh.E / 1e6, sh.G / 1e6], [float(P["E_shore"]), float(P["G_shore"])],
               [half_unit_of_last_digit(P[k]) for k in ("E_shore", "G_shore")], "MPa",
               "E = 3.57·e^{0.033·HS}, G = 1.19·e^{0.033·HS} kgf/cm²; must round to the printed digits"),
        _check("rubber springs", "eqs 1-9 from Shore 50 vs MODEL.md s.7", ["K_x [kN/m]", "K_y [kN/m]"],
               [sh.kx_one / 1e3, sh.ky_one / 1e3], [float(P["kx_shore"]), float(P["ky_shore"])],
               [half_unit_of_last_digit(P[k]) for k in ("kx_shore", "ky_shore")], "kN/m",
               "a = 240, b = 80, h = 40 mm; must round to the printed digits"),
    ]
    return rows


def live_checks(runs: dict[str, PresetRun]) -> list[dict[str, Any]]:
    default = runs[default_preset_name()]
    rows: list[dict[str, Any]] = []
    rows += check_ivp(default)
    rows += check_sample_convergence(default)
    rows += check_arc_quadrature(default)
    rows += check_worked_sample(default)
    rows += [check_natural_frequencies(r) for r in runs.values()]
    rows += check_springs()
    return rows


# --------------------------------------------------------------------------- figures 9-16

@dataclass
class FigureData:
    """Full-resolution data of Figs 9-16 for one preset (SI)."""

    preset: str
    fig9: dict[str, np.ndarray]  # t, Fx, Fy, M1 over FIG9_PERIODS periods
    transient: dict[str, Any]  # t, with (5, n), without (5, n)
    steady: dict[str, Any]  # t, with (5, n), without (5, n) over 3 periods
    studies: dict[str, dict[str, Any]]  # f_hz, values, with [(5, n)], baseline_without (5, n)


def compute_figures(preset: str | None = None) -> FigureData:
    name = preset or default_preset_name()
    run = preset_run(name, True)
    st = run.solve.steady
    f = st.impact.forces
    period = TWO_PI / st.omega
    reps = FIG9_PERIODS
    t9 = np.concatenate([st.impact.t + k * period for k in range(reps)])
    fig9 = {"t": t9, "Fx": np.tile(f.Fx, reps), "Fy": np.tile(f.Fy, reps), "M1": np.tile(f.M1, reps)}
    tr_with = from_rest(run.model.matrices, st.with_impact, TRANSIENT_DURATION_S, TRANSIENT_SAMPLES_PER_PERIOD)
    tr_without = from_rest(run.model.matrices, st.without_impact, TRANSIENT_DURATION_S,
                           TRANSIENT_SAMPLES_PER_PERIOD)
    transient = {"t": tr_with.t, "with": tr_with.q, "without": tr_without.q}
    n_per = 512
    _, q_with = st.with_impact.waveform(max(n_per, 2 * st.with_impact.harmonics.shape[0]))
    step = q_with.shape[1] // n_per
    q_with = q_with[:, ::step]
    _, q_without = st.without_impact.waveform(n_per)
    t_per = np.arange(3 * n_per) * period / n_per
    steady = {"t": t_per, "with": np.tile(q_with, 3), "without": np.tile(q_without, 3)}
    studies = {}
    for study, members in run.studies.items():
        field = PAPER_STUDIES[study][0]
        base_value = getattr(run.scenario, field)
        base = [m for m in members if math.isclose(m.value, base_value, rel_tol=1e-9)][0]
        studies[study] = {"field": field, "f_hz": run.study_grids[study],
                          "values": [m.value for m in members],
                          "with": [m.sweep.amplitude_with for m in members],
                          "baseline_value": base_value, "baseline_without": base.sweep.amplitude_without}
    return FigureData(name, fig9, transient, steady, studies)


def _sig(a: np.ndarray, digits: int = 5) -> list[float]:
    """Round an array to `digits` significant digits of its largest magnitude (smaller JSON)."""
    a = np.asarray(a, dtype=float)
    peak = float(np.max(np.abs(a))) if a.size else 0.0
    if peak == 0 or not math.isfinite(peak):
        return a.tolist()
    decimals = max(0, digits - 1 - int(math.floor(math.log10(peak))))
    return np.round(a, decimals).tolist()


def envelope_indices(y: np.ndarray, buckets: int) -> np.ndarray:
    """Indices that keep the min and the max of each of `buckets` equal slices, in time order."""
    n = y.shape[-1]
    if n <= 2 * buckets:
        return np.arange(n)
    edges = np.linspace(0, n, buckets + 1).astype(int)
    idx = []
    for a, b in zip(edges[:-1], edges[1:]):
        seg = y[a:b]
        i, j = a + int(np.argmin(seg)), a + int(np.argmax(seg))
        idx += sorted({i, j})
    return np.array(idx)


def _dof_json(q: np.ndarray, dofs: tuple[str, ...] = DOFS) -> dict[str, list[float]]:
    """{dof: values in mm (rad for φ)} for the rows of q (SI) in DOF order."""
    return {dof: _sig(q[i] * _dof_scale(dof)) for i, dof in enumerate(dofs)}


def figures_json(fd: FigureData) -> dict[str, Any]:
    """Figs 9-16 for the web page: mm, rad, kN, kN·m, s, Hz; transients as min/max envelopes."""
    step9 = max(1, fd.fig9["t"].shape[0] // (FIG9_PERIODS * WEB_PERIOD_POINTS))
    t = fd.transient["t"]
    transient = {"with": {}, "without": {}}
    for case in ("with", "without"):
        for i, dof in enumerate(DOFS):
            y = fd.transient[case][i]
            idx = envelope_indices(y, WEB_TRANSIENT_BUCKETS)
            transient[case][dof] = {"t_s": _sig(t[idx]), "value": _sig(y[idx] * _dof_scale(dof))}
    sst = fd.steady
    step = max(1, sst["t"].shape[0] // (3 * WEB_PERIOD_POINTS))
    studies = {}
    for study, d in fd.studies.items():
        studies[study] = {
            "field": d["field"], "values": d["values"], "baseline_value": d["baseline_value"],
            "f_hz": _sig(d["f_hz"], 7),
            # Figs 14-16 show x1, y1, x2, y2 only
            "with_impact": [_dof_json(a[:4], DOFS[:4]) for a in d["with"]],
            "baseline_without_impact": _dof_json(d["baseline_without"][:4], DOFS[:4]),
        }
    q_with, q_without = sst["with"][:, ::step], sst["without"][:, ::step]
    return {
        "preset": fd.preset,
        "fig9": {"t_s": _sig(fd.fig9["t"][::step9]), "Fx_kN": _sig(fd.fig9["Fx"][::step9] / 1e3),
                 "Fy_kN": _sig(fd.fig9["Fy"][::step9] / 1e3), "M1_kN_m": _sig(fd.fig9["M1"][::step9] / 1e3)},
        "transient": {"duration_s": TRANSIENT_DURATION_S, **transient},
        "steady": {"t_s": _sig(sst["t"][::step]), "with": _dof_json(q_with), "without": _dof_json(q_without)},
        "fig12": {
            "main_with": {"x_mm": _sig(q_with[0] * MM), "y_mm": _sig(q_with[1] * MM)},
            "floating_with": {"x_mm": _sig((q_with[0] + q_with[2]) * MM), "y_mm": _sig((q_with[1] + q_with[3]) * MM)},
            "main_without": {"x_mm": _sig(q_without[0] * MM), "y_mm": _sig(q_without[1] * MM)},
            "floating_without": {"x_mm": _sig((q_without[0] + q_without[2]) * MM),
                                 "y_mm": _sig((q_without[1] + q_without[3]) * MM)},
        },
        "studies": studies,
    }


FIGURE_FILES = {
    "fig09": "fig09_impact_force.png",
    "fig10": "fig10_main_frame.png",
    "fig11": "fig11_floating_frame.png",
    "fig12": "fig12_centroid_trajectories.png",
    "fig13": "fig13_rotation.png",
    "fig14": "fig14_material_mass.png",
    "fig15": "fig15_binding_coefficient.png",
    "fig16": "fig16_material_acceleration.png",
}
STUDY_FIGURES = (("fig14", "material_mass", "material mass m", "kg"),
                 ("fig15", "binding_coefficient", "binding coefficient η", ""),
                 ("fig16", "material_acceleration", "panel acceleration T", "g"))
DOF_LABEL = {"x1": "x1 [mm]", "y1": "y1 [mm]", "x2": "x2 [mm]", "y2": "y2 [mm]", "phi": "φ [rad]"}


def write_figures(directory: str | Path, preset: str | None = None, data: FigureData | None = None) -> list[Path]:
    """Figs 9-16 as PNG files (matplotlib, Agg) in `directory`; returns the paths written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fd = data or compute_figures(preset)
    out_dir = Path(directory)
    out_dir.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    title_tail = f"(flipflow, preset {fd.preset})"

    def save(fig, key: str) -> None:
        path = out_dir / FIGURE_FILES[key]
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)

    # Fig 9: impact force and moment over time
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    for ax, key, label in zip(axes, ("Fx", "Fy", "M1"), ("(A) F_x [kN]", "(B) F_y [kN]", "(C) M_1 [kN·m]")):
        ax.plot(fd.fig9["t"], fd.fig9[key] / 1e3, lw=1.0)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("t [s]")
    fig.suptitle(f"Fig. 9 — material impact force and moment, steady state {title_tail}")
    fig.tight_layout()
    save(fig, "fig09")

    # Figs 10, 11, 13: time responses from rest, without / with impact, plus the steady state
    t = fd.transient["t"]
    sst = fd.steady
    for key, dofs, title in (("fig10", ("x1", "y1"), "Fig. 10 — main frame displacement"),
                             ("fig11", ("x2", "y2"), "Fig. 11 — floating frame displacement (relative)"),
                             ("fig13", ("phi",), "Fig. 13 — overall rotation angle φ")):
        fig, axes = plt.subplots(len(dofs), 3, figsize=(14, 3.6 * len(dofs)), squeeze=False,
                                 gridspec_kw={"width_ratios": [2, 2, 1.2]})
        for r, dof in enumerate(dofs):
            i = DOFS.index(dof)
            sc = _dof_scale(dof)
            for c, case, label in ((0, "without", "without impact"), (1, "with", "with impact")):
                ax = axes[r, c]
                ax.plot(t, fd.transient[case][i] * sc, lw=0.5, color="tab:blue" if case == "without" else "tab:red")
                ax.set_title(f"{dof}, {label}, from rest", fontsize=10)
                ax.set_ylabel(DOF_LABEL[dof])
                ax.grid(alpha=0.3)
            ax = axes[r, 2]
            ax.plot(sst["t"], sst["without"][i] * sc, color="tab:blue", label="without impact")
            ax.plot(sst["t"], sst["with"][i] * sc, color="tab:red", label="with impact")
            ax.set_title(f"{dof}, steady state (3 periods)", fontsize=10)
            ax.grid(alpha=0.3)
            ax.legend(fontsize=8)
        for ax in axes[-1]:
            ax.set_xlabel("t [s]")
        fig.suptitle(f"{title} {title_tail}")
        fig.tight_layout()
        save(fig, key)

    # Fig 12: centroid trajectories in the steady state
    fig, axes = plt.subplots(1, 2, figsize=(11, 5))
    qw, qo = sst["with"], sst["without"]
    for ax, label, xw, yw, xo, yo in (
            (axes[0], "(A) floating frame (x1 + x2, y1 + y2)", qw[0] + qw[2], qw[1] + qw[3], qo[0] + qo[2], qo[1] + qo[3]),
            (axes[1], "(B) main frame (x1, y1)", qw[0], qw[1], qo[0], qo[1])):
        ax.plot(xw * MM, yw * MM, color="tab:red", label="with impact")
        ax.plot(xo * MM, yo * MM, color="tab:blue", ls="--", label="without impact")
        ax.set_title(label, fontsize=10)
        ax.set_xlabel("x [mm]")
        ax.set_ylabel("y [mm]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle(f"Fig. 12 — centroid trajectories, steady state {title_tail}")
    fig.tight_layout()
    save(fig, "fig12")

    # Figs 14-16: amplitude-frequency curves of the three studies
    for key, study, label, unit in STUDY_FIGURES:
        d = fd.studies[study]
        fig, axes = plt.subplots(2, 2, figsize=(12, 8))
        for ax, dof, panel in zip(axes.flat, ("x1", "y1", "x2", "y2"), "ABCD"):
            i = DOFS.index(dof)
            for value, amp in zip(d["values"], d["with"]):
                ax.semilogy(d["f_hz"], amp[i] * MM, label=f"with impact, {label} = {value:g}{(' ' + unit) if unit else ''}")
            ax.semilogy(d["f_hz"], d["baseline_without"][i] * MM, color="k", ls="--", lw=1,
                        label="without impact (baseline)")
            ax.set_title(f"({panel}) {dof}", fontsize=10)
            ax.set_xlabel("f [Hz]")
            ax.set_ylabel(f"amplitude {DOF_LABEL[dof]}")
            ax.set_xlim(SWEEP_F_MIN_HZ, SWEEP_F_MAX_HZ)
            ax.grid(alpha=0.3, which="both")
        axes[0, 0].legend(fontsize=7)
        fig.suptitle(f"Fig. {key[3:]} — amplitude-frequency curves, {label} {title_tail}")
        fig.tight_layout()
        save(fig, key)
    return written


# --------------------------------------------------------------------------- the report

def _floating_peaks(run: PresetRun) -> dict[str, list[float]]:
    """Local maxima (Hz) of the floating frame's with-impact amplitude curves, for the peak-band rows."""
    sw = run.baseline_sweep
    f = sw.omega / TWO_PI
    out = {}
    for dof in ("x2", "y2"):
        a = sw.curve(dof)
        peaks = [float(f[i]) for i in range(1, len(a) - 1) if a[i] > a[i - 1] and a[i] >= a[i + 1]]
        out[dof] = [round(p, 2) for p in peaks]
    return out


def _observations(runs: dict[str, PresetRun]) -> dict[str, list[str]]:
    out = {}
    for name, run in runs.items():
        notes = list(run.solve.warnings)
        nat = ", ".join(f"{w / TWO_PI:.3f}" for w in run.solve.modal.natural_frequencies_rad_s)
        notes.append(f"natural frequencies [Hz]: {nat}; operating speed {run.solve.omega / TWO_PI:.3f} Hz")
        peaks = _floating_peaks(run)
        notes.append("floating-frame amplitude peaks with impact (1-30 Hz): "
                     + "; ".join(f"{d}: {', '.join(f'{p:g}' for p in v) or 'none'} Hz" for d, v in peaks.items()))
        out[name] = notes
    return out


def build_report(figure_preset: str | None = None) -> dict[str, Any]:
    """The whole validation report as a JSON-ready dict (no NaN)."""
    from .serialize import ensure_finite

    figure_preset = figure_preset or default_preset_name()
    runs = {name: preset_run(name, name == figure_preset) for name in REPORT_PRESETS}
    table = [figure_row(fig, runs) for fig in paper_figures()]
    checks = live_checks(runs)
    report = {
        "title": "flipflow — reproduction of the paper's figures",
        "presets": {name: presets()[name].title for name in REPORT_PRESETS},
        "default_preset": default_preset_name(),
        "tolerances": {u: {"relative": t.relative, "absolute": t.absolute, "printed_digits": t.printed_digits,
                           "rule": t.rule} for u, t in TOLERANCES.items()},
        "tolerance_rationale": TOLERANCE_WHY,
        "inputs": {"rubber_spring_mm": [SPRING_A_M * 1e3, SPRING_B_M * 1e3, SPRING_H_M * 1e3],
                   "rubber_E_G_MPa": [SPRING_E_PA / 1e6, SPRING_G_PA / 1e6], "shore_hs": SPRING_SHORE_HS,
                   "studies": {k: [float(v) for v in vals(runs[figure_preset].scenario)]
                               for k, (_, vals) in PAPER_STUDIES.items()}},
        "table": table,
        "summary": {name: summary_counts(table, name) for name in REPORT_PRESETS},
        "checks": checks,
        "checks_passed": all(c["passed"] for c in checks),
        "observations": _observations(runs),
        "data_issues": data_issues(table, runs),
        "figures": figures_json(compute_figures(figure_preset)),
    }
    return ensure_finite(report)


# --------------------------------------------------------------------------- text output

VERDICT_SHORT = {"reproduced": "ok", "not reproduced": "OFF", "contradicts the model": "contra",
                 "not computable": "n/c"}


def _cell(x: float | None) -> str:
    return "—" if x is None else f"{x:.4g}"


def report_table(report: dict[str, Any]) -> str:
    """The reproduction table and the checks for a terminal."""
    names = list(report["presets"])
    short = {"paper-calibrated": "calibrated", "paper-printed": "printed"}
    head = f"{'#':>2} {'sec':<4} {'quantity':<58} {'unit':<5} {'paper':>9}"
    for n in names:
        head += f" | {short.get(n, n)[:10]:>10} {'Δ':>9} {'verdict':<6}"
    lines = [report["title"], head, "-" * len(head)]
    for i, row in enumerate(report["table"], 1):
        q = row["quantity"]
        q = q if len(q) <= 58 else q[:57] + "…"
        line = f"{i:>2} {row['section']:<4} {q:<58} {row['unit']:<5} {row['paper_value']:>9g}"
        for n in names:
            r = row["results"][n]
            line += f" | {_cell(r['value']):>10} {_cell(r['difference']):>9} {VERDICT_SHORT[r['verdict']]:<6}"
        lines.append(line)
    lines.append("verdicts: ok = reproduced, OFF = not reproduced, contra = contradicts the model, "
                 "n/c = not computable")
    lines.append("tolerances: " + "; ".join(f"{u}: {t['rule']}" for u, t in report["tolerances"].items()))
    for n in names:
        c = report["summary"][n]
        lines.append(f"{n}: " + ", ".join(f"{c[v]} {v}" for v in VERDICTS))
    lines += ["", "live checks:"]
    for c in report["checks"]:
        vals = ", ".join(f"{lab} {a:.6g} vs {b:.6g} (Δ {d:.2g}, tol {t:.2g})"
                         for lab, a, b, d, t in zip(c["labels"], c["flipflow"], c["reference"],
                                                    c["difference"], c["tolerance"]))
        lines.append(f"  [{'PASS' if c['passed'] else 'FAIL'}] {c['name']}: {vals}")
    lines.append(f"all checks passed: {'yes' if report['checks_passed'] else 'NO'}")
    if report["data_issues"]:
        lines += ["", "data issues in core/data/presets.json:"] + [f"  - {d}" for d in report["data_issues"]]
    lines += [""] + [f"{n}: {o}" for n, obs in report["observations"].items() for o in obs]
    return "\n".join(lines)


def _md_escape(text: str) -> str:
    return text.replace("|", "\\|")


def report_markdown(report: dict[str, Any], figure_paths: list[str] | None = None) -> str:
    """The report as Markdown (tables, notes, checks; image links when `figure_paths` is given)."""
    names = list(report["presets"])
    out = [f"# {report['title']}", "",
           "Presets: " + "; ".join(f"`{n}` ({t})" for n, t in report["presets"].items()) + ".", "",
           "## Tolerances", "", report["tolerance_rationale"], ""]
    out += [f"- **{u}**: {t['rule']}" for u, t in report["tolerances"].items()]
    out += ["", "## Summary", "", "| preset | " + " | ".join(VERDICTS) + " |",
            "|---|" + "---|" * len(VERDICTS)]
    for n in names:
        out.append(f"| {n} | " + " | ".join(str(report["summary"][n][v]) for v in VERDICTS) + " |")
    head = "| # | section | quantity | unit | paper | " + " | ".join(
        f"{n} | Δ | verdict" for n in names) + " |"
    out += ["", "## Reproduction table", "", head, "|" + "---|" * (5 + 3 * len(names))]
    for i, row in enumerate(report["table"], 1):
        cells = [str(i), row["section"], _md_escape(row["quantity"]), row["unit"], f"{row['paper_value']:g}"]
        for n in names:
            r = row["results"][n]
            cells += [_cell(r["value"]), _cell(r["difference"]), r["verdict"]]
        out.append("| " + " | ".join(cells) + " |")
    out += ["", "### Notes", ""]
    for i, row in enumerate(report["table"], 1):
        details = "; ".join(f"{n}: {row['results'][n]['detail']}" for n in names)
        out.append(f"{i}. **{_md_escape(row['quantity'])}** — {_md_escape(details)}")
    out += ["", "## Live checks", "", "| check | values (flipflow vs reference) | tolerance | result |",
            "|---|---|---|---|"]
    for c in report["checks"]:
        vals = "; ".join(f"{lab}: {a:.6g} vs {b:.6g} (Δ {d:.2g})" for lab, a, b, d in
                         zip(c["labels"], c["flipflow"], c["reference"], c["difference"]))
        tol = ", ".join(f"{t:.2g}" for t in c["tolerance"])
        out.append(f"| {_md_escape(c['name'])} | {_md_escape(vals)} | {tol} {c['unit']} | "
                   f"{'pass' if c['passed'] else '**FAIL**'} |")
    if report["data_issues"]:
        out += ["", "## Data issues", ""] + [f"- {_md_escape(d)}" for d in report["data_issues"]]
    out += ["", "## Observations", ""]
    out += [f"- `{n}`: {o}" for n, obs in report["observations"].items() for o in obs]
    if figure_paths:
        out += ["", "## Figures", ""] + [f"![{Path(p).stem}]({p})" for p in figure_paths]
    return "\n".join(out) + "\n"


# --------------------------------------------------------------------------- CLI

def cmd_paper(args: argparse.Namespace) -> int:
    """`flipflow paper`: table (default), --json, --markdown; --figures DIR also writes the PNGs.
    Exit status 1 when a live check fails."""
    report = build_report()
    paths: list[str] = []
    if args.figures:
        written = write_figures(args.figures, data=compute_figures(report["figures"]["preset"]))
        paths = [str(p) for p in written]
        print(f"flipflow: wrote {len(paths)} figures to {args.figures}", file=sys.stderr)
    if args.json:
        print(json.dumps(report, allow_nan=False))
    elif args.markdown:
        print(report_markdown(report, paths or None))
    else:
        print(report_table(report))
    return 0 if report["checks_passed"] else 1


def add_paper_command(subparsers: Any) -> argparse.ArgumentParser:
    """Register `flipflow paper` on the subparsers of app.cli.build_parser."""
    p = subparsers.add_parser("paper", help="reproduce the paper's figures; live validation checks")
    fmt = p.add_mutually_exclusive_group()
    fmt.add_argument("--json", action="store_true", help="print the report as JSON (GET /api/report)")
    fmt.add_argument("--markdown", action="store_true", help="print the report as Markdown")
    p.add_argument("--figures", metavar="DIR", default=None, help="write Figs 9-16 as PNG files into DIR")
    p.set_defaults(func=cmd_paper)
    return p


# --------------------------------------------------------------------------- web

_REPORT_LOCK = threading.Lock()
_REPORT_BYTES: bytes | None = None


def cached_report_bytes() -> bytes:
    """The report JSON, computed once per process (it is deterministic)."""
    global _REPORT_BYTES
    with _REPORT_LOCK:
        if _REPORT_BYTES is None:
            _REPORT_BYTES = json.dumps(build_report(), allow_nan=False, separators=(",", ":")).encode()
        return _REPORT_BYTES


def report_router() -> APIRouter:
    """GET /api/report (the JSON, cached in-process) and GET /report (static/report.html)."""
    router = APIRouter()

    @router.get("/api/report", tags=["report"], summary="reproduction table, live checks and Figs 9-16",
                response_class=Response)
    def api_report():
        return Response(cached_report_bytes(), media_type="application/json")

    @router.get("/report", include_in_schema=False, response_class=FileResponse)
    def report_page():
        return FileResponse(STATIC_DIR / "report.html", media_type="text/html")

    return router


__all__ = ["build_report", "report_markdown", "report_table", "write_figures", "add_paper_command",
           "report_router", "FIGURE_MAP", "TOLERANCES", "mapping_for", "VERDICTS", "compute_figures"]
