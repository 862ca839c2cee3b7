"""Core results (SI) to JSON in the units users read (mm, Hz, rpm) — the API's and CLI's edge.

The units and keys of every DOF statistic, series and design-check indicator come from the presentation
table (core/presentation.py), which also builds the library's SI view (app/library/results.py)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from flipflow.core.checks import CampbellCrossing, CampbellDiagram, DesignChecks, OperatingWindow, RunUp
from flipflow.core.model import HARMONICS_CHECKED
from flipflow.core.modal import ModalResult
from flipflow.core.presentation import DOFS, api_unit, dof_series, dof_stats, dof_values, factor, indicator_views, transmitted_sides
from flipflow.core.ranges import PLAUSIBLE_KEY_FIGURES, implausible_fields, implausible_key_figures
from flipflow.core.results import SolveResult
from flipflow.core.scenario import Scenario, presets
from flipflow.core.speed import same_machine_speed_range
from flipflow.core.steady import DofStats, SteadyState
from flipflow.core.study import StudyMember
from flipflow.core.springs import SpringStiffness
from flipflow.core.sweep import SweepResult
from flipflow.core.targets import DEFAULT_TARGETS, TARGET_DEFS, TARGET_OF_KEY_FIGURE, TargetBand, Targets
from flipflow.core.verdicts import KEY_FIGURES, Band, KeyFigure, key_figure_values, target_status, verdicts

from ..figures.specs import CROSSING_LABEL_GAP

KEY_FIGURE_BY_NAME = {k.name: k for k in KEY_FIGURES}

MM_PER_M = factor("m", "mm")
TWO_PI = 2 * math.pi
LABEL_FITS = 0.8  # a crossing label is about this fraction of CROSSING_LABEL_GAP wide


class NotFinite(ValueError):
    """A result holds NaN or infinity and must not be sent."""


def hz(rad_s: Any) -> Any:
    return np.asarray(rad_s) / TWO_PI


def dof_stats_json(stats: dict[str, DofStats]) -> dict[str, dict[str, float]]:
    """{x1: {amplitude_mm, offset_mm, max_mm, min_mm}, ..., phi: {amplitude_rad, ...}} (core.presentation)."""
    return dof_stats(stats)


def series_json(q: np.ndarray, decimals: int | None = None) -> dict[str, list[float]]:
    """{x1_mm: [...], ..., phi_rad: [...]} from q (5, n) in SI (core.presentation)."""
    return dof_series(q)


def provenance_of(scenario: Scenario, preset_name: str) -> dict[str, str]:
    """Provenance per field: the preset's where the value is the preset's, else `user`."""
    preset = presets()[preset_name]
    base = preset.scenario.model_dump()
    return {k: (preset.provenance[k] if base[k] == v else "user") for k, v in scenario.model_dump().items()}


def solve_json(result: SolveResult, preset_name: str, series_points: int = 256) -> dict[str, Any]:
    """The body of POST /api/solve (and `flipflow solve --json`)."""
    s = result.steady
    modal = result.modal
    period = result.period_series(series_points)
    imp = result.impact
    body = {
        "preset": preset_name,
        "params": result.scenario.model_dump(),
        "provenance": provenance_of(result.scenario, preset_name),
        "natural_frequencies_hz": hz(modal.natural_frequencies_rad_s).tolist(),
        "operating_frequency_hz": s.omega / TWO_PI,
        "excitation_force_N": s.P,
        "B_m": s.B,
        "psi_rad": s.psi,
        "B_noimpact_m": s.B_noimpact,
        "psi_noimpact_rad": s.psi_noimpact,
        "panel_accel_m_s2": s.impact.inputs.T,
        "panel_work_time_s": s.impact.inputs.t1,
        "without_impact": dof_stats_json(result.without_impact),
        "with_impact": dof_stats_json(result.with_impact),
        "amplitude_change": result.amplitude_change,
        "impact_force": {
            "Fx_max_N": imp.Fx.max, "Fx_min_N": imp.Fx.min, "Fx_mean_N": imp.Fx.mean,
            "Fy_max_N": imp.Fy.max, "Fy_min_N": imp.Fy.min, "Fy_mean_N": imp.Fy.mean,
            "M1_max_N_m": imp.M1.max, "M1_min_N_m": imp.M1.min, "M1_mean_N_m": imp.M1.mean,
            "Fx_max_over_P": imp.Fx_max_over_P, "Fy_max_over_P": imp.Fy_max_over_P,
            "mean_flying_fraction": imp.mean_flying_fraction,
        },
        "impact_feedback": {"method": s.feedback_method, "iterations": s.feedback_iterations},
        "modes": [
            {
                "frequency_hz": float(hz(modal.natural_frequencies_rad_s[i])),
                "damping_ratio": float(modal.damping_ratios[i]),
                "dominant_dof": modal.dominant_dof(i),
                "shape": modal.mode_shapes[:, i].tolist(),
            }
            for i in range(len(DOFS))
        ],
        "period": {
            "t_s": period["t"].tolist(),
            "without_impact": series_json(period["without_impact"]),
            "with_impact": series_json(period["with_impact"]),
            "Fx_N": period["Fx"].tolist(),
            "Fy_N": period["Fy"].tolist(),
            "M1_N_m": period["M1"].tolist(),
        },
        "warnings": list(result.warnings),
    }
    return ensure_finite(body)


def sweep_block_json(block: SweepResult) -> dict[str, Any]:
    """One NDJSON line of /api/sweep."""
    line: dict[str, Any] = {
        "f_hz": hz(block.omega).tolist(),
        "without_impact": series_json(block.amplitude_without),
    }
    if block.amplitude_with is not None:
        line["with_impact"] = series_json(block.amplitude_with)
        line["offset_with_impact"] = series_json(block.offset_with)
    return ensure_finite(line)


def ensure_finite(obj: Any, path: str = "") -> Any:
    """Raise NotFinite naming the first NaN/infinite value; return obj unchanged otherwise."""
    if isinstance(obj, float):
        if not math.isfinite(obj):
            raise NotFinite(f"the result {path or 'value'} is not finite")
    elif isinstance(obj, dict):
        for k, v in obj.items():
            ensure_finite(v, f"{path}.{k}" if path else str(k))
    elif isinstance(obj, (list, tuple)):
        for i, v in enumerate(obj):
            if isinstance(v, float) and math.isfinite(v):
                continue
            ensure_finite(v, f"{path}[{i}]")
    return obj


def labelled_crossings(crossings: list[CampbellCrossing], s_max: float, f_max: float) -> list[bool]:
    """Per crossing, whether the diagram prints its label: the nearest to the operating speed first, each
    only where no printed label lies within CROSSING_LABEL_GAP of the spans (the labels would overlap) and
    where the label, left of its marker, stays inside the diagram."""
    gap_s, gap_f = CROSSING_LABEL_GAP["speed"] * s_max, CROSSING_LABEL_GAP["frequency"] * f_max
    shown = [False] * len(crossings)
    placed: list[tuple[float, float]] = []
    for i in sorted(range(len(crossings)), key=lambda i: abs(crossings[i].relative_distance)):
        s, f = crossings[i].speed_rad_s / TWO_PI, crossings[i].natural_frequency_rad_s / TWO_PI
        fits = s >= LABEL_FITS * gap_s  # the box (left of the marker) stays right of the axis' start
        if fits and all(abs(s - ps) >= gap_s or abs(f - pf) >= gap_f for ps, pf in placed):
            placed.append((s, f))
            shown[i] = True
    return shown


def campbell_json(diagram: CampbellDiagram) -> dict[str, Any]:
    """`design_checks.campbell` of POST /api/solve, the "campbell" figure's source: the modes (horizontal
    lines), each k× speed line up to the diagram's frequency range, the crossings at n = 60·f_n/k."""
    s_max, f_max = diagram.max_speed_rad_s / TWO_PI, diagram.max_frequency_rad_s / TWO_PI
    labelled = labelled_crossings(diagram.crossings, s_max, f_max)
    orders = {f"order_{k}_hz": {"x": [0.0, min(s_max, f_max / k)], "y": [0.0, k * min(s_max, f_max / k)]}
              for k in HARMONICS_CHECKED}
    return ensure_finite({
        "operating_frequency_hz": diagram.operating_speed_rad_s / TWO_PI, "resonance_margin": diagram.margin,
        "resonance_pass_margin": diagram.pass_margin,
        "speed_range_hz": [0.0, s_max], "frequency_range_hz": [0.0, f_max],
        "natural_frequencies_hz": [w / TWO_PI for w in diagram.natural_frequencies_rad_s],
        "dominant_dofs": list(diagram.dominant_dofs), **orders,
        "crossings": [{"mode": c.mode + 1, "dominant_dof": c.dominant_dof, "harmonic": c.harmonic,
                       "natural_frequency_hz": c.natural_frequency_rad_s / TWO_PI, "speed_hz": c.speed_rad_s / TWO_PI,
                       "speed_rpm": c.speed_rad_s * 60.0 / TWO_PI, "relative_distance": c.relative_distance,
                       "flagged": c.flagged, "label": f"f{c.mode + 1}·{c.harmonic}× {100 * c.relative_distance:+.1f} %",
                       "labelled": shown}
                      for c, shown in zip(diagram.crossings, labelled)]})


def _judged(band: TargetBand | None, factor: float, status: str | None, target: str | None, unit: str) -> dict[str, Any]:
    if band is None:
        return {"target": None, "unit": unit, "pass": None, "warn": None, "status": None}
    return {"target": target, "unit": unit, "pass": band_json(band.pass_, factor), "warn": band_json(band.warn, factor),
            "status": status}


def indicator_judgements(checks: DesignChecks, targets: Targets = DEFAULT_TARGETS) -> dict[str, dict[str, Any]]:
    """`design_checks.judged`: every row of the indicator table with its allowed band (in the row's unit)
    and status under the targets; a key figure's row has its verdict's status, a row without a
    target says so (target null)."""
    ind = checks.indicators
    v = verdicts(checks, targets)
    half_p_kN = ind.foundation_force / ind.foundation_force_ratio / 1e3 if ind.foundation_force_ratio else 0.0

    def kpi(name: str, factor: float, unit: str) -> dict[str, Any]:
        t = v[name].target
        return _judged(targets.band(t), factor, v[name].status, t, unit)

    def strain(name: str, value: float) -> dict[str, Any]:
        return _judged(targets.band(name), 1.0, target_status(value, name, targets), name, "-")

    return {"machine_index": kpi("machine_index", 1.0, "-"), "amplitude": kpi("main_stroke", MM_PER_M / 2, "mm"),
            "panel_accel_g": _judged(None, 1.0, None, None, "g"), "x2_pp": kpi("floating_stroke", MM_PER_M, "mm"),
            "y2_pp": _judged(None, 1.0, None, None, "mm"), "floating_accel": kpi("floating_accel", factor("m/s2", "g"), "g"),
            "shear": strain("rubber_shear_strain", ind.shear_strain),
            "compression": strain("rubber_compression_strain", ind.compression_strain),
            "isolation_ratio": _judged(None, 1.0, None, None, "-"),
            "foundation_force": kpi("foundation_force", half_p_kN, "kN"),
            "foundation_force_ratio": kpi("foundation_force", 1.0, "-"),
            "resonance_margin": kpi("resonance_margin", 1.0, "-")}


def design_checks_json(checks: DesignChecks, targets: Targets = DEFAULT_TARGETS) -> dict[str, Any]:
    """The `design_checks` object of POST /api/solve (core.checks.DesignChecks), its indicators judged
    under `targets`."""
    ind = checks.indicators
    indicators, _ = indicator_views(ind)
    indicators["transmitted_force"] = {
        "sides": transmitted_sides(ind),
        **indicators["transmitted_force"]}
    return ensure_finite({
        "limits": {"resonance_margin": checks.limits.resonance_margin,
                   "rubber_height_m": checks.limits.rubber_height,
                   "allowed_shear_strain": checks.limits.allowed_shear_strain,
                   "allowed_compression_strain": checks.limits.allowed_compression_strain,
                   "resonance_pass_margin": checks.limits.resonance_pass_margin},
        "judged": indicator_judgements(checks, targets),
        "resonance_margins": [
            {"mode": r.mode + 1, "dominant_dof": r.dominant_dof, "natural_frequency_hz": r.natural_frequency / TWO_PI,
             "harmonic": r.harmonic, "excitation_frequency_hz": r.excitation_frequency / TWO_PI,
             "relative_distance": r.relative_distance, "flagged": r.flagged}
            for r in checks.resonance_margins],
        **indicators,
        "warnings": list(checks.warnings),
        "campbell": campbell_json(checks.campbell),
    })


PA_PER_MPA = 1e6
PAPER_PRINTED_SPRING = {"kx_one_kN_per_m": 296.68, "ky_one_kN_per_m": 2529.2, "ratio_ky_over_kx": 8.525}


def springs_json(res: SpringStiffness, a_mm: float) -> dict[str, Any]:
    """The rubber-spring calculator's result (eqs 1-9) in the API's units: POST /api/springs and
    `flipflow springs --json` give the same body; a_mm is the block length used (a matched one)."""
    return ensure_finite({
        "E_MPa": res.E / PA_PER_MPA, "G_MPa": res.G / PA_PER_MPA, "shape_coefficient_q": res.shape_coefficient_q,
        "area_ratio_phi": res.area_ratio_phi, "compression_factor_K": res.compression_factor_K,
        "kx_one_kN_per_m": res.kx_one / 1e3, "ky_one_kN_per_m": res.ky_one / 1e3,
        "ratio_ky_over_kx": res.ratio, "count": res.count, "a_mm": a_mm,
        "k2x_N_per_m": res.kx_total, "k2y_N_per_m": res.ky_total,
        "paper_printed": PAPER_PRINTED_SPRING,
    })


def targets_of_kpi_bands(bands: dict[str, Any], base: Targets = DEFAULT_TARGETS) -> Targets:
    """The targets with key-figure bands in API units (`kpi_bands`: KpiBand by key figure) applied."""
    out = {}
    for name, band in bands.items():
        t = TARGET_OF_KEY_FIGURE[name]
        f = 1.0 / KPI_UNITS[t.si_unit][1]
        out[t.name] = TargetBand(pass_=tuple(band_json(band.pass_, f)), warn=tuple(band_json(band.warn, f)))
    return base.with_bands(out)


def solve_body(result: SolveResult, preset_name: str, checks: DesignChecks,
               targets: Targets | dict[str, Any] = DEFAULT_TARGETS) -> dict[str, Any]:
    """POST /api/solve's body (and `flipflow solve --json`): the solve plus its design checks judged
    under `targets` (their key figures, `kpis`, and the targets themselves, SI); a dict is the older
    `kpi_bands` (API units) over the default targets."""
    if isinstance(targets, dict):
        targets = targets_of_kpi_bands(targets)
    design = {**design_checks_json(checks, targets), "kpis": kpis_json(checks, targets),
              "targets": {t.name: targets.band(t.name).as_json() for t in TARGET_DEFS}}
    return {**solve_json(result, preset_name), "design_checks": design,
            "plausibility": plausibility_json(result.scenario, checks),
            "same_machine_speed_rpm": list(same_machine_speed_range(result.scenario))}


def plausibility_json(scenario: Scenario, checks: DesignChecks) -> list[dict[str, Any]]:
    """The inputs and key figures outside their plausible range (core.ranges), key figures in their API unit."""
    values = {k: v.value for k, v in key_figure_values(checks).items()}
    out = []
    for f in implausible_fields(scenario) + implausible_key_figures(values):
        factor = KPI_UNITS[KEY_FIGURE_BY_NAME[f.name].si_unit][1] if f.kind == "key_figure" else 1.0
        out.append({"name": f.name, "kind": f.kind, "value": f.value * factor, "min": band_json((f.plausible.lo,), factor)[0],
                    "max": band_json((f.plausible.hi,), factor)[0], "reason": f.plausible.reason})
    return ensure_finite(out)


def rpm(rad_s: Any) -> Any:
    return np.asarray(rad_s) * 60.0 / TWO_PI


def window_json(req: Any, freqs: np.ndarray, w: OperatingWindow, modal: ModalResult) -> dict[str, Any]:
    """POST /api/window's body: the limits used (0-peak, `w.limits`: the request's or its targets'), the
    scanned speeds, amplitudes and the recommended speed."""
    lim = w.limits
    return ensure_finite({
        "limits": {"main_amplitude_min_mm": float(f"{lim.main_amplitude_min * MM_PER_M:.12g}"),
                   "main_amplitude_max_mm": float(f"{lim.main_amplitude_max * MM_PER_M:.12g}"),
                   "relative_amplitude_max_mm": float(f"{lim.relative_amplitude_max * MM_PER_M:.12g}"),
                   "resonance_margin": lim.resonance_margin},
        "natural_frequencies_hz": hz(modal.natural_frequencies_rad_s).tolist(),
        "f_hz": freqs.tolist(), "main_amplitude_mm": (w.main_amplitude * MM_PER_M).tolist(),
        "relative_amplitude_mm": (w.relative_amplitude * MM_PER_M).tolist(),
        "resonance_clear": w.resonance_clear.tolist(), "inside": w.inside.tolist(),
        "recommended_hz": None if w.recommended is None else float(hz(w.recommended)),
        "recommended_rpm": None if w.recommended is None else float(rpm(w.recommended)),
        "recommended_params": None if w.recommended_scenario is None else w.recommended_scenario.model_dump(),
        "recommended_refusal": w.recommended_refusal,
        "movable": w.movable.tolist(),
    })


def runup_json(res: RunUp) -> dict[str, Any]:
    """POST /api/runup's body: the run's time series, peaks and the speeds where they occur."""
    return ensure_finite({
        "t_s": res.t.tolist(), "speed_rpm": rpm(res.omega).tolist(),
        "series": series_json(res.q), "transmitted_vertical_N": res.transmitted_vertical.tolist(),
        "peak_amplitude": dof_values(res.peak_amplitude),
        "peak_speed_rpm": {k: float(rpm(v)) for k, v in res.peak_speed.items()},
        "peak_transmitted_vertical_N": res.peak_transmitted,
        "peak_transmitted_vertical_speed_rpm": float(rpm(res.omega[int(np.argmax(np.abs(res.transmitted_vertical)))])),
        "with_impact": res.with_impact,
        "direction": res.direction,
    })


def steady_period_json(st: SteadyState, n: int = 2048, every: int = 8) -> dict[str, Any]:
    """The `steady_period` line of /api/time: one period of both steady states."""
    t, q_with = st.with_impact.waveform(n)
    _, q_without = st.without_impact.waveform(n)
    return ensure_finite({"kind": "steady_period", "t_s": t[::every].tolist(),
                          "without_impact": series_json(q_without[:, ::every]),
                          "with_impact": series_json(q_with[:, ::every])})


def paper_study_member_json(member: StudyMember, preset_name: str) -> dict[str, Any]:
    """One line of /api/study: a value of the varied field, its headline figures and curves."""
    sol = solve_json(member.solve, preset_name, series_points=2)
    return ensure_finite({
        "field": member.field, "value": member.value,
        "amplitude_change": sol["amplitude_change"],
        "without_impact": sol["without_impact"], "with_impact": sol["with_impact"],
        "natural_frequencies_hz": sol["natural_frequencies_hz"],
        "impact_force": sol["impact_force"],
        "sweep": sweep_block_json(member.sweep),
    })


# key figures at the API's edge: SI unit -> (API unit, factor), from core.presentation
KPI_UNITS = {u: (api_unit(u), factor(u, api_unit(u))) for u in ("m", "m/s2", "-")}


def kpi_unit(fig: KeyFigure) -> tuple[str, float]:
    return KPI_UNITS[fig.si_unit]


def band_json(band: Band, factor: float) -> list[float | None]:
    """A band in the API's unit (12 significant digits: no 9.999999999999998 for 10 g)."""
    return [None if v is None else float(f"{v * factor:.12g}") for v in band]


def kpis_doc() -> list[dict[str, Any]]:
    """The schema's `kpis`: each key figure with its API unit and default bands in that unit."""
    out = []
    for k in KEY_FIGURES:
        unit, f = kpi_unit(k)
        doc = {"name": k.name, "target": TARGET_OF_KEY_FIGURE[k.name].name, "label": k.label, "unit": unit, "help": k.help, "source": k.source,
               "bands": {"pass": band_json(k.pass_band, f), "warn": band_json(k.warn_band, f)}}
        p = PLAUSIBLE_KEY_FIGURES.get(k.name)
        if p is not None:
            lo, hi = band_json((p.lo, p.hi), f)
            doc["plausible"] = {"min": lo, "max": hi, "reason": p.reason}
        out.append(doc)
    return out


def kpis_json(checks: DesignChecks, targets: Targets = DEFAULT_TARGETS) -> dict[str, dict[str, Any]]:
    """design_checks.kpis: each key figure's value in its API unit, its bands under `targets` and its status."""
    out = {}
    for name, v in verdicts(checks, targets).items():
        unit, f = KPI_UNITS[v.si_unit]
        extras = {("force_kN" if e == "force_N" else e): (x / 1e3 if e == "force_N" else x) for e, x in v.extras.items()}
        out[name] = {"value": v.value * f, "unit": unit, "status": v.status, "target": v.target,
                     "pass": band_json(v.pass_band, f), "warn": band_json(v.warn_band, f), **extras}
    return ensure_finite(out)
