"""The design report's content: one design's answers, computed by the code the dashboard calls.

`report_data(design)` gathers, for a `Design` (a scenario with its preset, title, share link, the
dashboard's view state and the optional results linked to it: case A, a calibration, Sobol' indices,
an optimisation, a measurement's orbits), everything the report shows, in the API's units (mm, Hz, g, N):

- `solve`: exactly POST /api/solve's body for the view's check limits and key-figure bands;
- `sweep`, `transient`, `window`, `campbell`: the sources of the figure specs (app/figures/specs.py)
  and POST /api/window's body, each from the same core call and serializer as its route;
- `case_a`: case A's /api/solve body (the dashboard's "Pin as A"; the design itself is case B);
- `inputs`: every input that differs from the preset, with its provenance;
- `assumptions` (static/docs/model.md by section) and `reproduction` (the paper-figure summary).

app/design_report/html.py renders it; nothing here is judged or drawn a second way.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from datetime import datetime, timezone
from importlib.metadata import PackageNotFoundError, version
from typing import Any, Callable

import numpy as np
from pydantic import ValidationError

from flipflow.core.checks import operating_window
from flipflow.core.fields import FIELDS
from flipflow.core.model import FlipFlowModel
from flipflow.core.presentation import DEFAULT_UNITS as ALL_DEFAULT_UNITS, PAGE_TOGGLES, UNIT_CHOICES as ALL_UNIT_CHOICES
from flipflow.core.scenario import Scenario, presets
from flipflow.core.transient import from_rest

from ..api import schemas as S
from .docs import model_assumptions, reproduction_summary
from ..report.paper_figures import envelope_indices
from ..api.errors import ApiError
from ..api.serialize import provenance_of, series_json, sweep_block_json, window_json
from ..api.service import OperatingPoint, compute_operating_point, run_model
from ..api.targets_request import solve_json, window_limits

TRANSIENT_BUCKETS = 400  # min/max envelope buckets per transient series drawn
VIEW_REQUESTS = {"sweep": S.SweepRequest, "time": S.TimeRequest, "window": S.WindowRequest}
UNIT_CHOICES = {k: ALL_UNIT_CHOICES[k] for k in PAGE_TOGGLES}  # the dashboard's three toggles
DEFAULT_UNITS = {k: ALL_DEFAULT_UNITS[k] for k in UNIT_CHOICES}


Solver = Callable[[Scenario], OperatingPoint]


class ReportRefused(ValueError):
    """A design report that cannot be made: `field` and `reason` (422 over HTTP, exit 2 on the CLI)."""

    def __init__(self, field_name: str, reason: str):
        super().__init__(f"{field_name}: {reason}")
        self.field, self.reason = field_name, reason


@dataclass
class Design:
    """One design and what is linked to it; the optional parts are skipped when absent."""

    scenario: Scenario
    preset: str
    title: str = ""
    link: str | None = None  # the share link (/s/<id>, or absolute)
    view: dict[str, Any] = field(default_factory=dict)  # the dashboard's view state of the link
    case_a: tuple[str, Scenario] | None = None  # (preset, scenario) of case A
    calibration: dict[str, Any] | None = None  # a stored calibration: {"id", "request", "result"}
    sobol: dict[str, Any] | None = None  # a stored study of kind sobol (GET /api/studies/<id>)
    optimize: dict[str, Any] | None = None  # a stored study of kind optimize
    measurements: dict[str, Any] | None = None  # a stored measurement (GET /api/measurements/<id>) + "segment"


def flipflow_version() -> str:
    try:
        return version("flipflow")
    except PackageNotFoundError:  # a checkout on the path without an install
        return "unknown"


def checked_units(units: dict[str, str] | None) -> dict[str, str]:
    """The display units (len mm|um, freq Hz|rpm, amp 0pk|pp); ReportRefused naming a bad one."""
    out = dict(DEFAULT_UNITS)
    for key, value in (units or {}).items():
        if key not in UNIT_CHOICES:
            raise ReportRefused("units", f"unknown unit {key!r}; one of {', '.join(UNIT_CHOICES)}")
        if value not in UNIT_CHOICES[key]:
            raise ReportRefused(key, f"{value!r} is not one of {', '.join(UNIT_CHOICES[key])}")
        out[key] = value
    return out


def view_request(view: dict[str, Any], key: str, **scenario: Any) -> Any:
    """The view's inputs of one dashboard tab validated by the API's request model (unknown keys dropped)."""
    model = VIEW_REQUESTS[key]
    given = {k: v for k, v in (view.get(key) or {}).items() if k in model.model_fields and k not in ("preset", "params")}
    try:
        return model(**given, **scenario)
    except ValidationError as exc:
        first = exc.errors()[0]
        raise ReportRefused(f"view.{key}.{'.'.join(map(str, first['loc']))}", first["msg"]) from None


def solve_request(view: dict[str, Any], **scenario: Any) -> S.SolveRequest:
    """The view's checks, key-figure bands and targets as POST /api/solve validates them."""
    given = {k: view[k] for k in ("kpi_bands", "targets") if view.get(k)}
    checks = view.get("checks") or {}
    given["checks"] = {k: v for k, v in checks.items() if k in S.ChecksInput.model_fields}
    try:
        return S.SolveRequest(**given, **scenario)
    except ValidationError as exc:
        first = exc.errors()[0]
        raise ReportRefused(f"view.{'.'.join(map(str, first['loc']))}", first["msg"]) from None


def sweep_source(model: FlipFlowModel, req: S.SweepRequest, body: dict[str, Any]) -> dict[str, Any]:
    """The "sweep" figure source: /api/sweep's lines in one block, the natural frequencies, the speed."""
    f_max = req.f_max_for(model.scenario.speed_rpm)
    if f_max <= req.f_min_hz:
        raise ReportRefused("view.sweep.f_max_hz", f"must exceed f_min_hz ({req.f_min_hz:g})")
    f = np.linspace(req.f_min_hz, f_max, req.n_points)
    swept = FlipFlowModel(model.scenario, req.samples_per_period) if req.samples_per_period != model.n_samples else model
    block = run_model(lambda: swept.run_sweep(2 * math.pi * f, req.with_impact))
    return {**sweep_block_json(block), "natural_frequencies_hz": body["natural_frequencies_hz"],
            "operating_frequency_hz": body["operating_frequency_hz"]}


def transient_source(point: OperatingPoint, req: S.TimeRequest) -> dict[str, Any]:
    """The "transient" source of Figs 10, 11, 13: from rest (as /api/time), min/max envelopes per series."""
    n_points = int(req.duration_s * point.scenario.speed_rpm / 60.0 * req.samples_per_period) + 1
    if n_points > S.MAX_TIME_POINTS:
        raise ReportRefused("view.time.duration_s", f"{n_points} samples exceed the limit of {S.MAX_TIME_POINTS}")
    st, sm = point.solve.steady, point.model.matrices
    out: dict[str, Any] = {}
    for case, periodic in (("with_impact", st.with_impact), ("without_impact", st.without_impact)):
        run = run_model(lambda: from_rest(sm, periodic, req.duration_s, req.samples_per_period))
        series = series_json(run.q)
        out[case] = {}
        for key, values in series.items():
            y = np.asarray(values)
            idx = envelope_indices(y, TRANSIENT_BUCKETS)
            out[case][key] = {"x": run.t[idx].tolist(), "y": y[idx].tolist()}
    return out


def window_of(point: OperatingPoint, req: S.WindowRequest) -> dict[str, Any]:
    """POST /api/window's body (the same limits and calls as the route)."""
    if req.f_max_hz <= req.f_min_hz:
        raise ReportRefused("view.window.f_max_hz", f"must exceed f_min_hz ({req.f_min_hz:g})")
    try:
        limits = window_limits(req)
    except ApiError as exc:
        raise ReportRefused(f"view.window.{exc.detail[0]['field']}", exc.detail[0]["reason"]) from None
    freqs = np.linspace(req.f_min_hz, req.f_max_hz, req.n_points)
    w = run_model(lambda: operating_window(point.model, 2 * math.pi * freqs, limits))
    return window_json(req, freqs, w, point.model.run_modal())


def field_provenance(design: Design) -> dict[str, str]:
    """Each field's provenance: the preset's, `user` where changed, or the calibration's text while the
    field keeps its calibrated value (the dashboard's rule)."""
    out = provenance_of(design.scenario, design.preset)
    values = design.scenario.model_dump()
    for name, entry in (design.view.get("provenance") or {}).items():
        if isinstance(entry, dict) and name in values and entry.get("value") == values[name] and entry.get("text"):
            out[name] = str(entry["text"])
    return out


def changed_inputs(design: Design) -> list[dict[str, Any]]:
    """Every input that differs from the preset: name, label, unit, preset value, value, provenance."""
    base = presets()[design.preset].scenario.model_dump()
    prov = field_provenance(design)
    rows = []
    for name, value in design.scenario.model_dump().items():
        if base[name] != value:
            info = FIELDS.get(name)
            rows.append({"name": name, "label": info.label if info else name, "unit": info.unit if info else "",
                         "preset_value": base[name], "value": value, "provenance": prov[name]})
    return rows


def assumed_inputs(design: Design) -> list[dict[str, Any]]:
    """The inputs whose value is an assumption beyond the paper (provenance `assumed: why`)."""
    prov = field_provenance(design)
    values = design.scenario.model_dump()
    return [{"name": k, "label": FIELDS[k].label if k in FIELDS else k, "unit": FIELDS[k].unit if k in FIELDS else "",
             "value": values[k], "provenance": p} for k, p in prov.items() if p.startswith("assumed")]


def case_a_of(design: Design, req: S.SolveRequest, solve: Solver) -> dict[str, Any] | None:
    if design.case_a is None:
        return None
    preset, scenario = design.case_a
    body = solve_json(solve(scenario), preset, req)
    base = design.scenario.model_dump()
    differs = [k for k, v in scenario.model_dump().items() if base[k] != v]
    return {"preset": preset, "solve": body, "differs": differs}


def report_data(design: Design, units: dict[str, str] | None = None,
                solve: Solver = compute_operating_point) -> dict[str, Any]:
    """Everything the design report shows (API units; `units` are the display units it is printed in);
    `solve` gives a scenario's operating point (the server passes its cache, Service.operating_point)."""
    shown = checked_units(units)
    view = design.view or {}
    scenario_req = {"preset": design.preset, "params": design.scenario.model_dump()}
    solve_req = solve_request(view, **scenario_req)
    sweep_req = view_request(view, "sweep", **scenario_req)
    time_req = view_request(view, "time", **scenario_req)
    window_req = view_request(view, "window", **scenario_req)
    point = solve(design.scenario)
    body = solve_json(point, design.preset, solve_req)
    return {
        "title": design.title or f"{design.preset} design", "preset": design.preset,
        "preset_title": presets()[design.preset].title, "link": design.link,
        "date": datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC"), "version": flipflow_version(),
        "units": shown, "inputs": changed_inputs(design), "assumed_inputs": assumed_inputs(design),
        "options": {k: v for k, v in design.scenario.model_dump().items() if isinstance(v, str)},
        "solve": body,
        "sweep": sweep_source(point.model, sweep_req, body),
        "transient": transient_source(point, time_req),
        "time": {"duration_s": time_req.duration_s, "samples_per_period": time_req.samples_per_period},
        "window": window_of(point, window_req),
        "case_a": case_a_of(design, solve_req, solve),
        "calibration": design.calibration, "sobol": design.sobol, "optimize": design.optimize,
        "measurements": design.measurements,
        "assumptions": model_assumptions(design.scenario, design.preset, measured=design.measurements is not None),
        "reproduction": reproduction_summary(),
    }
