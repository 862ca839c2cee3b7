"""A request's design targets: the defaults (core.targets), today's single-number knobs as views of
them (`checks.resonance_margin` and the allowed strains, `kpi_bands` in API units), then the request's
own `targets` (SI, each key naming its unit) on top."""

from __future__ import annotations

from typing import Any

from flipflow.core.checks import CheckLimits, WindowLimits, run_design_checks
from flipflow.core.targets import DEFAULT_TARGETS, TARGET_DEFS, Targets, targets_doc

from .errors import unprocessable
from .serialize import KPI_UNITS, MM_PER_M, solve_body, targets_of_kpi_bands
from .operating_point import run_model


def api_unit(si_unit: str) -> tuple[str, float]:
    """The API unit a target of this SI unit is shown in (mm, g) and the factor from SI."""
    return KPI_UNITS[si_unit]


def with_checks(targets: Targets, checks: Any) -> Targets:
    """The targets with the design checks' knobs that were given (ChecksInput's fields set) applied."""
    given = checks.model_fields_set
    if "resonance_margin" in given:
        targets = targets.with_resonance_flag_margin(checks.resonance_margin)
    if given & {"allowed_shear_strain", "allowed_compression_strain"}:
        targets = targets.with_strain_limits(checks.allowed_shear_strain, checks.allowed_compression_strain)
    return targets


def request_targets(req: Any, base: Targets = DEFAULT_TARGETS) -> Targets:
    """The targets a request is judged under (see the module docstring); a request model without one
    of the knobs skips it, so every request model can use it."""
    targets = base
    checks = getattr(req, "checks", None)
    if checks is not None:
        targets = with_checks(targets, checks)
    kpi_bands = getattr(req, "kpi_bands", None) or {}
    if kpi_bands:
        targets = targets_of_kpi_bands(kpi_bands, targets)
    own = getattr(req, "targets", None)
    if own is not None:
        targets = targets.with_bands({k: own.band(k) for k in own.model_fields_set})
    return targets


def targets_json(targets: Targets) -> dict[str, dict[str, list[float | None]]]:
    """Targets as JSON (SI), in the shape a request's `targets` takes."""
    return {t.name: targets.band(t.name).as_json() for t in TARGET_DEFS}


def targets_schema_doc() -> list[dict[str, Any]]:
    """GET /api/schema's `targets`: each target, its SI unit, the API unit the dashboard shows it in and
    the factor from SI, its default bands and provenance."""
    out = []
    for doc in targets_doc():
        unit, factor = api_unit(doc["unit"])
        out.append({**doc, "api_unit": unit, "api_factor": factor})
    return out


def solve_json(point: Any, preset_name: str, req: Any) -> dict[str, Any]:
    """POST /api/solve's body for an operating point under the request's checks and targets (the route
    and the design report both answer with it)."""
    targets = request_targets(req)
    limits = CheckLimits.of(targets, req.checks.rubber_height_m)
    result = point.with_margin(limits.resonance_margin)
    checks = run_model(lambda: run_design_checks(point.model, limits, result))
    return run_model(lambda: solve_body(result, preset_name, checks, targets))


def window_limits(req: Any) -> WindowLimits:
    """The window's limits: the given 0-peak amplitudes and margin, the others from the request's targets."""
    derived = WindowLimits.of(request_targets(req))
    given = [None if v is None else v / MM_PER_M
             for v in (req.main_amplitude_min_mm, req.main_amplitude_max_mm, req.relative_amplitude_max_mm)]
    limits = WindowLimits(*[d if g is None else g for g, d in zip(given, (derived.main_amplitude_min,
                                                                       derived.main_amplitude_max,
                                                                       derived.relative_amplitude_max))],
                          derived.resonance_margin if req.resonance_margin is None else req.resonance_margin)
    if limits.main_amplitude_max < limits.main_amplitude_min:
        raise unprocessable("main_amplitude_max_mm", f"must not be below main_amplitude_min_mm "
                                                     f"({limits.main_amplitude_min * MM_PER_M:g})")
    return limits
