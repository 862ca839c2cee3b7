"""The public Python API, re-exported by the package top (`import flipflow`).

    import flipflow, numpy
    s = flipflow.load_preset("paper-calibrated", material_mass_kg=7000)  # a validated Scenario
    m = flipflow.Model(s)
    r = m.solve()                                    # flipflow.SolveResult
    r.plot_period()                                  # plotly Figure
    m.sweep(f_hz=numpy.linspace(1, 30, 400)).plot()

A facade above the core (the physics, SI) and the service layer: it validates through the same
pydantic models as the HTTP API, computes with the core and draws with the figure definitions
of app/figures/specs.py. Results are in SI; figures in the dashboard's units.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Iterable

import numpy as np
from pydantic import ValidationError

from flipflow.core.checks import RUBBER_HEIGHT_M, CheckLimits, run_design_checks
from flipflow.core.model import FlipFlowModel
from flipflow.core.scenario import NUMERIC_FIELDS, Scenario, UnknownPreset, default_preset_name, resolve
from flipflow.core.scenario import presets as core_presets
from flipflow.core.study import PAPER_STUDIES, iter_study
from flipflow.core.sweep import default_sweep_max_hz
from flipflow.core.targets import DEFAULT_TARGETS, Targets
from flipflow.core.transient import from_rest

from ..api import schemas as S
from ..api.errors import field_errors
from .results import ModalAnalysis, SolveResult, StudyResult, SweepResult, TransientResult
from ..api.operating_point import OperatingPoint, operating_point_key
from ..api.targets_request import with_checks

PAPER_STUDY_VALUES = dict(PAPER_STUDIES.values())
REPORT_TIME_LIMIT_S = 600.0  # field -> the paper's values for a base scenario


SWEEP_BOUND_NAMES = {"f_min_hz": "the lowest frequency", "f_max_hz": "the highest frequency",
                     "n_points": "the number of frequencies"}


class InvalidInput(ValueError):
    """Values the model refuses, each named: 'material_mass_kg: 200000 is outside the valid range [0, 100000]'.

    `errors` lists them as [{"field", "reason"}], as the HTTP API's 422 detail does."""

    def __init__(self, errors: list[dict[str, str]]):
        super().__init__("; ".join(f"{e['field']}: {e['reason']}" for e in errors))
        self.errors = errors


def invalid(field: str, reason: str) -> InvalidInput:
    return InvalidInput([{"field": field, "reason": reason}])


def invalid_values(exc: ValidationError) -> InvalidInput:
    """The problems of a pydantic validation, each on its field (app.api.errors.field_errors)."""
    return InvalidInput(field_errors(exc))


def default_frequencies(request: type[S.ScenarioRequest], speed_rpm: float) -> np.ndarray:
    """The frequency grid [Hz] a request model of the API uses by default at the speed (f_min_hz, f_max_hz,
    n_points; a sweep's f_max_hz null: the default of the speed)."""
    f = request.model_fields
    f_max = f["f_max_hz"].default
    return np.linspace(f["f_min_hz"].default, default_sweep_max_hz(speed_rpm) if f_max is None else f_max,
                       f["n_points"].default)


def load_preset(name: str | None = None, **overrides: Any) -> Scenario:
    """A shipped preset (default: the default preset) with some fields overridden, validated as a whole.

    Raises InvalidInput naming the field and the reason for an unknown preset, field or bad value."""
    try:
        return resolve(name, overrides)
    except UnknownPreset:
        raise invalid("preset", f"unknown {name!r}; one of {', '.join(core_presets())}") from None
    except ValidationError as exc:
        raise invalid_values(exc) from exc


def presets() -> dict[str, dict[str, Any]]:
    """The shipped presets by name: title, description, values and each value's provenance
    (the "presets" section of `schema()`)."""
    from ..web.schema_doc import presets_doc  # with the request models of every route: loaded when asked for

    return presets_doc()


def schema() -> dict[str, Any]:
    """The document GET /api/schema serves (fields with units, ranges and help, options, presets with
    provenance, request limits, key figures, figure definitions), built without a server (the app's
    modules, not its web stack, load when it is asked for)."""
    from ..web.main import api_schema
    from ..api.settings import Settings

    return api_schema(Settings.model_construct())  # a server's defaults; the environment's FLIPFLOW_* are not read


def preset_of(scenario: Scenario) -> str:
    """The preset the scenario differs from in the fewest fields (the default preset on a tie):
    the provenance of its values is that preset's, or `user` where they differ."""
    values = scenario.model_dump()
    names = sorted(core_presets(), key=lambda n: n != default_preset_name())

    def differing(name: str) -> int:
        base = core_presets()[name].scenario.model_dump()
        return sum(base[k] != v for k, v in values.items())

    return min(names, key=differing)


def frequencies(f_hz: Iterable[float], samples_per_period: int = 2048) -> np.ndarray:
    """The sweep's frequencies [Hz], checked against the command line's sweep limits (limits.cli)."""
    f = np.asarray(f_hz, dtype=float)
    if f.ndim != 1 or f.size < 2:
        raise invalid("f_hz", "give a one-dimensional sequence of at least two frequencies [Hz]")
    if not np.isfinite(f).all():
        raise invalid("f_hz", "every frequency must be a finite number [Hz]")
    try:
        S.CliSweepRequest(f_min_hz=float(f.min()), f_max_hz=float(f.max()), n_points=int(f.size),
                          samples_per_period=samples_per_period)
    except ValidationError as exc:
        raise InvalidInput([{"field": "f_hz", "reason": f"{SWEEP_BOUND_NAMES[e['field']]}: {e['reason']}"}
                            if e["field"] in SWEEP_BOUND_NAMES else e for e in field_errors(exc)]) from exc
    return f


class Model:
    """A flip-flow screen: `Model(flipflow.load_preset(...))`, then solve, sweep, transient, modal, study.

    `preset` names the preset the scenario's provenance refers to (default: the one it differs least from);
    without a scenario, `Model(preset=name)` is that preset as shipped."""

    def __init__(self, scenario: Scenario | None = None, preset: str | None = None,
                 targets: Targets | dict[str, Any] | None = None):
        if scenario is not None and not isinstance(scenario, Scenario):
            raise TypeError("scenario: give a flipflow.Scenario (flipflow.load_preset(name, **overrides))")
        if preset is not None and preset not in core_presets():
            raise invalid("preset", f"unknown {preset!r}; one of {', '.join(core_presets())}")
        self.scenario = scenario if scenario is not None else load_preset(preset)
        self.preset = preset or preset_of(self.scenario)
        self.core = FlipFlowModel(self.scenario)
        self._point: OperatingPoint | None = None
        self.targets = targets

    @property
    def targets(self) -> Targets:
        """The design targets this model is judged under (`solve`, `verdicts`, `modal`'s band); set a
        `flipflow.Targets` or a dict in its JSON shape (SI, partial: unnamed targets keep their defaults)."""
        return self._targets

    @targets.setter
    def targets(self, value: Targets | dict[str, Any] | None) -> None:
        if value is None or isinstance(value, Targets):
            self._targets = value or DEFAULT_TARGETS
            return
        try:
            self._targets = Targets.model_validate(value)
        except ValidationError as exc:
            raise invalid_values(exc) from exc

    def __repr__(self) -> str:
        return f"flipflow.Model(preset={self.preset!r}, speed_rpm={self.scenario.speed_rpm:g})"

    @property
    def operating_point(self) -> OperatingPoint:
        """Modes and both steady states at the operating speed, computed once (the service's OperatingPoint)."""
        if self._point is None:
            self._point = OperatingPoint(operating_point_key(self.scenario), self.core, self.core.run_solve())
        return self._point

    def solve(self, resonance_margin: float | None = None, rubber_height_m: float = RUBBER_HEIGHT_M,
              allowed_shear_strain: float | None = None, allowed_compression_strain: float | None = None) -> SolveResult:
        """The operating point and its design checks judged under `targets`, as POST /api/solve computes
        them; resonance_margin (the fail threshold) and the allowed strains, when given, override the
        targets for this solve, as the request's `checks` do."""
        given = {k: v for k, v in (("resonance_margin", resonance_margin), ("allowed_shear_strain", allowed_shear_strain),
                                   ("allowed_compression_strain", allowed_compression_strain)) if v is not None}
        if "allowed_shear_strain" in given or "allowed_compression_strain" in given:
            given.setdefault("allowed_shear_strain", self.targets.allowed_shear_strain)
            given.setdefault("allowed_compression_strain", self.targets.allowed_compression_strain)
        try:
            c = S.ChecksInput(rubber_height_m=rubber_height_m, **given)
        except ValidationError as exc:
            raise invalid_values(exc) from exc
        targets = with_checks(self.targets, c)
        limits = CheckLimits.of(targets, c.rubber_height_m)
        result = self.operating_point.with_margin(limits.resonance_margin)
        return SolveResult(result, run_design_checks(self.core, limits, result), self.preset, targets)

    def verdicts(self) -> dict[str, dict[str, Any]]:
        """The six key figures (SI) with their bands under `targets` and pass / warn / fail:
        {name: {value, si_unit, status, pass, warn, target}} (the verdict row of the dashboard)."""
        return self.solve().verdicts()

    def sweep(self, f_hz: Iterable[float] | None = None, with_impact: bool = True,
              samples_per_period: int = 2048) -> SweepResult:
        """Amplitude-frequency curves at the frequencies f_hz [Hz] (default: /api/sweep's grid); the machine's
        T and t1 follow the speed as the scenario's panel_scaling says."""
        grid = default_frequencies(S.SweepRequest, self.scenario.speed_rpm) if f_hz is None else f_hz
        f = frequencies(grid, samples_per_period)
        model = self.core if samples_per_period == self.core.n_samples else FlipFlowModel(self.scenario,
                                                                                          samples_per_period)
        return SweepResult(model.run_sweep(2 * math.pi * f, with_impact), self.core.run_modal(), self.scenario)

    def transient(self, duration_s: float = 5.0, samples_per_period: int = 64) -> TransientResult:
        """The motion from rest over duration_s, with and without impact (as /api/time, same limits)."""
        try:
            req = S.TimeRequest(duration_s=duration_s, samples_per_period=samples_per_period)
        except ValidationError as exc:
            raise invalid_values(exc) from exc
        n_points = int(req.duration_s * self.scenario.speed_rpm / 60.0 * req.samples_per_period) + 1
        if n_points > S.MAX_TIME_POINTS:
            raise invalid("duration_s", f"{n_points} samples exceed the limit of {S.MAX_TIME_POINTS}; "
                                        "shorten the duration or lower samples_per_period")
        st = self.operating_point.solve.steady
        sm = self.core.matrices
        return TransientResult(from_rest(sm, st.with_impact, req.duration_s, req.samples_per_period),
                               from_rest(sm, st.without_impact, req.duration_s, req.samples_per_period),
                               st, req.duration_s, req.samples_per_period)

    def modal(self, resonance_margin: float | None = None) -> ModalAnalysis:
        """Natural frequencies, damping ratios, mode shapes and the Campbell diagram's crossings; the band
        is the targets' resonance margin (fail threshold flagged, pass threshold shaded) unless given."""
        margin = self.targets.resonance_flag_margin if resonance_margin is None else resonance_margin
        try:
            margin = S.ChecksInput(resonance_margin=margin).resonance_margin
        except ValidationError as exc:
            raise invalid_values(exc) from exc
        return ModalAnalysis(self.core.run_modal(), self.core.machine.omega, margin,
                             max(margin, self.targets.resonance_pass_margin))

    def study(self, field: str, values: Iterable[float] | None = None,
              f_hz: Iterable[float] | None = None) -> StudyResult:
        """One numeric field over `values` (default for material_mass_kg, binding_coefficient and
        panel_accel_g: the paper's, section 5): each value's solve and amplitude-frequency curves at
        f_hz [Hz] (default: /api/study's grid)."""
        if field not in NUMERIC_FIELDS:
            raise invalid("field", f"{field!r} is not a numeric scenario field")
        if values is None:
            if field not in PAPER_STUDY_VALUES:
                raise invalid("values", f"give the values of {field} (the paper studies only "
                                        f"{', '.join(PAPER_STUDY_VALUES)})")
            values = PAPER_STUDY_VALUES[field](self.scenario)
        try:
            values = [float(v) for v in values]
        except (TypeError, ValueError):
            raise invalid("values", f"give numbers (values of {field})") from None
        if not values:
            raise invalid("values", "give at least one value")
        for v in values:
            try:
                self.scenario.with_changes(**{field: v})
            except ValidationError as exc:
                raise invalid_values(exc) from exc
        grid = default_frequencies(S.StudyRequest, self.scenario.speed_rpm) if f_hz is None else f_hz
        omegas = 2 * math.pi * frequencies(grid)
        return StudyResult(list(iter_study(self.scenario, field, values, omegas)), self.scenario, self.preset)

    def report(self, path: str | Path, units: dict[str, str] | None = None, title: str = "",
               chromium: str | Path | None = None, paper: str = "A4") -> Path:
        """The design report (`flipflow design-report`) written to `path`: HTML or PDF by its suffix; units as
        the plots' (len mm|um, freq Hz|rpm, amp 0pk|pp); figures and PDF by the Chromium at `chromium`
        (default FLIPFLOW_CHROMIUM_PATH or /usr/bin/chromium; without one: HTML with plainly drawn figures)."""
        from ..design_report.content import Design, ReportRefused  # the report's stack loads when a report is asked for
        from ..design_report.build import build_report
        from ..api.settings import Settings

        out = Path(path)
        fmt = {".html": "html", ".htm": "html", ".pdf": "pdf"}.get(out.suffix.lower())
        if fmt is None:
            raise invalid("path", f"{str(path)!r} must end in .html or .pdf (the report's format)")
        browser = Path(chromium) if chromium is not None else Settings().chromium_path
        try:
            body = build_report(Design(self.scenario, self.preset, title), units, fmt, browser, REPORT_TIME_LIMIT_S, paper)
        except ReportRefused as exc:
            raise invalid(exc.field, exc.reason) from None
        out.write_bytes(body)
        return out


__all__ = ["InvalidInput", "Model", "ModalAnalysis", "Scenario", "SolveResult", "StudyResult", "SweepResult",
           "Targets", "TransientResult", "load_preset", "presets", "schema"]
