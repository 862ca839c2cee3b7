"""The results of the public Python API (`flipflow.Model`): core results, their SI dicts and figures.

Each result wraps the core's result object (SI) and gives `to_dict()` (SI, unit-suffixed keys, JSON-ready;
its keys and the design checks' layout from core/presentation.py, as the API's view in app/api/serialize.py)
and `plot*()` methods returning a `plotly.graph_objects.Figure`. The figures are built by
`app/figures/build.py` from the one definition per figure in `app/figures/specs.py`, fed with the same JSON
the HTTP routes send (`app/api/serialize.py`), so a notebook, the dashboard and the report draw the same figures.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
import plotly.graph_objects as go

from flipflow.core.checks import DesignChecks, campbell_crossings, campbell_diagram
from flipflow.core.fields import FIELDS
from flipflow.core.modal import ModalResult
from flipflow.core.presentation import DOFS, DOF_SI_UNIT, dof_series, dof_stats, indicator_views, transmitted_sides
from flipflow.core.results import SolveResult as CoreSolveResult
from flipflow.core.scenario import Scenario
from flipflow.core.steady import DofStats, SteadyState
from flipflow.core.study import StudyMember
from flipflow.core.sweep import SweepResult as CoreSweepResult
from flipflow.core.transient import TimeResponse
from flipflow.core.targets import DEFAULT_TARGETS, Targets
from flipflow.core.verdicts import verdicts

from ..figures.specs import PAPER_STUDY_FIGURES
from ..figures.build import build_figure
from ..api.serialize import (campbell_json, hz, paper_study_member_json, provenance_of, series_json, solve_body,
                             steady_period_json, sweep_block_json)

TWO_PI = 2 * math.pi
SI_UNIT = DOF_SI_UNIT  # the older name
PAPER_STUDY_FIGURE = {field: f"fig{number}" for number, _, field, *_ in PAPER_STUDY_FIGURES}
TIME_FIGURES = ("transient", "fig10", "fig11", "fig13")  # the figures a time response draws


def si_series(q: np.ndarray) -> dict[str, list[float]]:
    """{x1_m: [...], ..., phi_rad: [...]} from q (5, n) in SI (core.presentation)."""
    return dof_series(q, si=True)


def si_dof_stats(stats: dict[str, DofStats]) -> dict[str, dict[str, float]]:
    """{x1: {amplitude_m, offset_m, max_m, min_m}, ..., phi: {amplitude_rad, ...}} (core.presentation)."""
    return dof_stats(stats, si=True)


def verdicts_dict(checks: DesignChecks, targets: Targets = DEFAULT_TARGETS) -> dict[str, dict[str, Any]]:
    """The key figures in SI with their bands under `targets` and their status (core.verdicts)."""
    return {name: {"value": v.value, "si_unit": v.si_unit, "status": v.status, "pass": list(v.pass_band),
                   "warn": list(v.warn_band), "target": v.target, **v.extras}
            for name, v in verdicts(checks, targets).items()}


def design_checks_dict(checks: DesignChecks, targets: Targets = DEFAULT_TARGETS) -> dict[str, Any]:
    """The design checks (core.checks) in SI, with each key figure's status under `targets`."""
    ind, lim = checks.indicators, checks.limits
    kpis = verdicts_dict(checks, targets)
    _, indicators = indicator_views(ind)
    indicators["indicators"]["transmitted"] = transmitted_sides(ind)
    return {
        "limits": {"resonance_margin": lim.resonance_margin, "rubber_height_m": lim.rubber_height,
                   "allowed_shear_strain": lim.allowed_shear_strain,
                   "allowed_compression_strain": lim.allowed_compression_strain},
        "resonance_margins": [{"mode": r.mode + 1, "dominant_dof": r.dominant_dof,
                               "natural_frequency_rad_s": r.natural_frequency, "harmonic": r.harmonic,
                               "excitation_frequency_rad_s": r.excitation_frequency,
                               "relative_distance": r.relative_distance, "flagged": r.flagged}
                              for r in checks.resonance_margins],
        **indicators,
        "kpis": kpis,
        "warnings": list(checks.warnings),
    }


@dataclass(frozen=True)
class SolveResult:
    """The operating point: modes, both steady states, impact force and design checks (`Model.solve`)."""

    core: CoreSolveResult
    design_checks: DesignChecks
    preset: str
    targets: Targets = DEFAULT_TARGETS  # what the design checks were judged under

    @property
    def scenario(self) -> Scenario:
        return self.core.scenario

    @property
    def with_impact(self) -> dict[str, DofStats]:
        """Per DOF: amplitude, offset, max, min of the steady state with impact [m, rad]."""
        return self.core.with_impact

    @property
    def without_impact(self) -> dict[str, DofStats]:
        return self.core.without_impact

    @property
    def amplitude_change(self) -> dict[str, float | None]:
        """amplitude with impact / without - 1 per DOF (None where the DOF does not move without impact)."""
        return self.core.amplitude_change

    @property
    def natural_frequencies_hz(self) -> list[float]:
        return hz(self.core.modal.natural_frequencies_rad_s).tolist()

    @property
    def warnings(self) -> list[str]:
        return list(self.core.warnings)

    @cached_property
    def api_body(self) -> dict[str, Any]:
        """Exactly the body POST /api/solve answers for this scenario and these checks (mm, Hz, g)."""
        return solve_body(self.core, self.preset, self.design_checks, self.targets)

    def verdicts(self) -> dict[str, dict[str, Any]]:
        """The six key figures (SI) with their bands under the targets and pass / warn / fail."""
        return verdicts_dict(self.design_checks, self.targets)

    def to_dict(self) -> dict[str, Any]:
        """Everything in SI: the core's summary, per-DOF stats, provenance and the design checks."""
        return {**self.core.to_dict(), "preset": self.preset, "params": self.scenario.model_dump(),
                "provenance": provenance_of(self.scenario, self.preset),
                "without_impact": si_dof_stats(self.without_impact), "with_impact": si_dof_stats(self.with_impact),
                "design_checks": design_checks_dict(self.design_checks, self.targets)}

    def _plot(self, spec_id: str, source: str, units: dict[str, str] | None, options: dict[str, Any]) -> go.Figure:
        return build_figure(spec_id, {source: self.api_body["period"]}, units, **options)

    def plot_period(self, units: dict[str, str] | None = None, **options: Any) -> go.Figure:
        """The five DOFs over one steady period with and without impact (the steady column of Figs 10, 11, 13)."""
        return self._plot("period", "steady", units, options)

    def plot_impact(self, units: dict[str, str] | None = None, **options: Any) -> go.Figure:
        """Impact force F_x, F_y and moment M_1 over one period (Fig 9)."""
        return self._plot("fig9", "impact", units, options)

    def plot_trajectory(self, units: dict[str, str] | None = None, **options: Any) -> go.Figure:
        """Centroid trajectories of the floating and the main frame (Fig 12)."""
        return self._plot("fig12", "steady", units, options)


def sweep_source(sweep: CoreSweepResult, modal: ModalResult, scenario: Scenario) -> dict[str, Any]:
    """The "sweep" figure source: /api/sweep's lines in one, with its closing line's markers."""
    return {**sweep_block_json(sweep), "natural_frequencies_hz": hz(modal.natural_frequencies_rad_s).tolist(),
            "operating_frequency_hz": scenario.speed_rpm / 60.0}


def sweep_dict(sweep: CoreSweepResult) -> dict[str, Any]:
    """A sweep in SI: frequencies, 0-peak amplitudes per DOF, offsets with impact, B and ψ."""
    return {"f_hz": hz(sweep.omega).tolist(), "omega_rad_s": sweep.omega.tolist(),
            "amplitude_without_impact": si_series(sweep.amplitude_without),
            "amplitude_with_impact": None if sweep.amplitude_with is None else si_series(sweep.amplitude_with),
            "offset_with_impact": None if sweep.offset_with is None else si_series(sweep.offset_with),
            "B_m": sweep.B.tolist(), "psi_rad": sweep.psi.tolist()}


@dataclass(frozen=True)
class SweepResult:
    """Amplitude-frequency curves with and without impact (`Model.sweep`)."""

    core: CoreSweepResult
    modal: ModalResult
    scenario: Scenario

    @property
    def f_hz(self) -> np.ndarray:
        return hz(self.core.omega)

    def amplitude(self, dof: str, with_impact: bool = True) -> np.ndarray:
        """The 0-peak amplitude of one DOF over the frequencies [m, rad]."""
        return self.core.curve(dof, with_impact)

    def to_dict(self) -> dict[str, Any]:
        return sweep_dict(self.core)

    def plot(self, units: dict[str, str] | None = None, **options: Any) -> go.Figure:
        """Amplitudes of x1, y1, x2, y2 over frequency, natural frequencies and the operating speed marked."""
        f = self.f_hz
        options.setdefault("x_range", [float(f.min()), float(f.max())])
        return build_figure("sweep", {"sweep": sweep_source(self.core, self.modal, self.scenario)}, units, **options)


@dataclass(frozen=True)
class TransientResult:
    """The motion from rest with and without impact, and the steady state it tends to (`Model.transient`)."""

    with_impact: TimeResponse
    without_impact: TimeResponse
    steady: SteadyState
    duration_s: float
    samples_per_period: int

    def to_dict(self) -> dict[str, Any]:
        return {"duration_s": self.duration_s, "samples_per_period": self.samples_per_period,
                "t_s": self.with_impact.t.tolist(), "with_impact": si_series(self.with_impact.q),
                "without_impact": si_series(self.without_impact.q)}

    def sources(self) -> dict[str, Any]:
        """The figure sources: /api/time's transient lines in one, and its steady period."""
        transient = {"t_s": self.with_impact.t.tolist(), "with_impact": series_json(self.with_impact.q),
                     "without_impact": series_json(self.without_impact.q)}
        return {"transient": transient, "steady": steady_period_json(self.steady)}

    def plot(self, figure: str = "transient", units: dict[str, str] | None = None, **options: Any) -> go.Figure:
        """The five DOFs from rest ("transient"), or the paper's Fig 10 ("fig10": x1, y1), 11 (x2, y2), 13 (φ)."""
        if figure not in TIME_FIGURES:
            raise ValueError(f"figure: one of {', '.join(TIME_FIGURES)}, not {figure!r}")
        if figure == "transient":
            options.setdefault("x_range", [0.0, self.duration_s])
        return build_figure(figure, self.sources(), units, **options)


@dataclass(frozen=True)
class ModalAnalysis:
    """Natural frequencies, damping and mode shapes, and their resonance crossings (`Model.modal`)."""

    core: ModalResult
    operating_speed_rad_s: float
    resonance_margin: float  # the fail threshold: closer crossings are flagged
    resonance_pass_margin: float = DEFAULT_TARGETS.resonance_pass_margin  # the band a margin must clear to pass

    @property
    def natural_frequencies_hz(self) -> list[float]:
        return hz(self.core.natural_frequencies_rad_s).tolist()

    @property
    def damping_ratios(self) -> list[float]:
        return self.core.damping_ratios.tolist()

    def campbell(self) -> list[dict[str, Any]]:
        """The Campbell diagram's crossings: mode n meets the k× speed line at the speed ω_n/k (k = 1, 2, 3);
        the distance (ω_n - k·ω)/(k·ω) from the operating speed ω, flagged within the resonance margin."""
        return [{"mode": c.mode + 1, "dominant_dof": c.dominant_dof, "harmonic": c.harmonic,
                 "natural_frequency_rad_s": c.natural_frequency_rad_s, "crossing_speed_rad_s": c.speed_rad_s,
                 "crossing_speed_rpm": c.speed_rad_s * 60.0 / TWO_PI,
                 "relative_distance": c.relative_distance, "flagged": c.flagged}
                for c in campbell_crossings(self.core, self.operating_speed_rad_s, self.resonance_margin)]

    def plot_campbell(self, units: dict[str, str] | None = None, **options: Any) -> go.Figure:
        """The Campbell diagram (the dashboard's): the modes against speed up to twice the operating speed, the
        1×, 2×, 3× speed lines, their crossings at n = 60·f_n/k labelled with the mode, k and the distance from
        the operating speed, and the band of `resonance_margin` around it."""
        source = campbell_json(campbell_diagram(self.core, self.operating_speed_rad_s, self.resonance_margin,
                                                self.resonance_pass_margin))
        options.setdefault("x_range", source["speed_range_hz"])
        return build_figure("campbell", {"campbell": source}, units, **options)

    def to_dict(self) -> dict[str, Any]:
        m = self.core
        return {"natural_frequencies_rad_s": m.natural_frequencies_rad_s.tolist(),
                "damped_frequencies_rad_s": m.damped_frequencies_rad_s.tolist(),
                "damping_ratios": m.damping_ratios.tolist(),
                "modes": [{"dominant_dof": m.dominant_dof(i), "shape": m.mode_shapes[:, i].tolist()}
                          for i in range(len(DOFS))],
                "operating_speed_rad_s": self.operating_speed_rad_s, "resonance_margin": self.resonance_margin,
                "campbell": self.campbell()}


@dataclass(frozen=True)
class StudyResult:
    """One field over a list of values: the solve and the amplitude-frequency curves of each (`Model.study`)."""

    members: list[StudyMember]
    scenario: Scenario
    preset: str

    @property
    def field(self) -> str:
        return self.members[0].field

    @property
    def values(self) -> list[float]:
        return [m.value for m in self.members]

    def to_dict(self) -> dict[str, Any]:
        return {"field": self.field, "values": self.values,
                "members": [{"value": m.value, "amplitude_change": m.solve.amplitude_change,
                             "sweep": sweep_dict(m.sweep)} for m in self.members]}

    def source(self) -> dict[str, Any]:
        """The "study" figure source: /api/study's lines, the baseline (the scenario's own value) and the labels."""
        lines = [paper_study_member_json(m, self.preset) for m in self.members]
        own = getattr(self.scenario, self.field)
        base = next((line for line in lines if math.isclose(line["value"], own, rel_tol=1e-9)), None)
        info = FIELDS[self.field]
        return {"members": lines, "baseline": None if base is None else {"value": own, "sweep": base["sweep"]},
                "label": info.symbol, "unit": info.unit, "operating_frequency_hz": self.scenario.speed_rpm / 60.0}

    def plot(self, figure: str | None = None, units: dict[str, str] | None = None, **options: Any) -> go.Figure:
        """The paper's Fig 14, 15 or 16 for its field (material_mass_kg, binding_coefficient, panel_accel_g),
        the dashboard's "study" figure for any other (or when figure="study")."""
        spec_id = figure or PAPER_STUDY_FIGURE.get(self.field, "study")
        source = self.source()
        if spec_id != "study":  # the paper's figures name the values as the paper does
            source = {k: v for k, v in source.items() if k not in ("label", "unit")}
        f = hz(self.members[0].sweep.omega)
        options.setdefault("x_range", [float(f.min()), float(f.max())])
        return build_figure(spec_id, {"study": source}, units, **options)
