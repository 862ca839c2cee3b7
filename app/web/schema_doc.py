"""GET /api/schema: every scenario field, option, preset, request default and limit, and study metric.

The dashboard builds its sliders, boxes, pickers and validation from this document and the command
line validates through the same pydantic models, so no bound or default is written twice.
"""

from __future__ import annotations

import typing
from typing import Any

import annotated_types as at
from pydantic import BaseModel

from flipflow.core.calibration import DEFAULT_WIDENING
from flipflow.core.metrics import METRIC_TABLE
from flipflow.core.fields import FIELDS, GROUPS, OPTIONS, PLAUSIBLE
from flipflow.core.model import HARMONICS_CHECKED
from flipflow.core.presentation import dofs_doc, schema_doc as presentation_doc
from flipflow.core.ranges import design_ranges
from flipflow.core.scenario import NUMERIC_FIELDS, OPTION_FIELDS, Scenario, default_preset_name, field_range, presets
from flipflow.core.study import PAPER_STUDY_VALUES

from ..api import schemas as S
from ..studies.calibration_jobs import CalibrationRequest
from ..figures.specs import PAPER_STUDY_FIGURES

LOG_DECADES = 100.0  # a positive field spanning more than this ratio gets a log slider


def field_doc(name: str) -> dict[str, Any]:
    lo, hi = field_range(name)
    info = FIELDS[name]
    log = (lo > 0 and hi / lo > LOG_DECADES) or (lo == 0 and hi >= 1e6)
    p = PLAUSIBLE[name]
    return {"name": name, "symbol": info.symbol, "label": info.label, "unit": info.unit, "min": lo, "max": hi,
            "log": log, "group": info.group, "help": info.help,
            "plausible": {"min": p.lo, "max": p.hi, "reason": p.reason}}


def option_doc(name: str) -> dict[str, Any]:
    info = OPTIONS[name]
    values = list(typing.get_args(Scenario.model_fields[name].annotation))
    return {"values": values, "default": presets()[default_preset_name()].scenario.model_dump()[name],
            "label": info.label, "help": info.help, "group": info.group}


def _bounds(metadata: list[Any]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for m in metadata:
        if isinstance(m, at.Ge):
            out["min"] = m.ge
        elif isinstance(m, at.Gt):
            out["min"], out["exclusive_min"] = m.gt, True
        elif isinstance(m, at.Le):
            out["max"] = m.le
        elif isinstance(m, at.Lt):
            out["max"], out["exclusive_max"] = m.lt, True
        elif isinstance(m, at.MaxLen):
            out["max_length"] = m.max_length
    return out


def request_doc(model: type[BaseModel]) -> dict[str, dict[str, Any]]:
    """{field: {default, min, max, exclusive_min, values, help, of_speed?}} of a request model's own fields."""
    out = {}
    for name, f in model.model_fields.items():
        if name in ("preset", "params") or not f.is_required() and f.default_factory is not None:
            continue
        doc: dict[str, Any] = {"default": None if f.is_required() else f.default, **_bounds(f.metadata)}
        args = typing.get_args(f.annotation)
        if typing.get_origin(f.annotation) is typing.Literal:
            doc["values"] = list(args)
        if f.description:
            doc["help"] = f.description
        if isinstance(f.json_schema_extra, dict) and "of_speed" in f.json_schema_extra:
            doc["of_speed"] = f.json_schema_extra["of_speed"]  # a null default: this multiple of n/60
        out[name] = doc
    return out


REQUESTS: dict[str, type[BaseModel]] = {
    "checks": S.ChecksInput, "sweep": S.SweepRequest, "time": S.TimeRequest, "study": S.StudyRequest,
    "window": S.WindowRequest, "runup": S.RunUpRequest, "springs": S.SpringsRequest, "calibrations": CalibrationRequest,
}


def limits_doc(max_body_bytes: int, extra: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
    api = {"body_bytes": max_body_bytes, "sweep_points": S.MAX_SWEEP_POINTS,
           "sweep_samples_per_period": list(S.SWEEP_SAMPLES), "time_duration_s": S.MAX_DURATION_S,
           "time_points": S.MAX_TIME_POINTS, "study_values": S.MAX_STUDY_VALUES, "study_points": S.MAX_STUDY_POINTS,
           "window_points": S.MAX_WINDOW_POINTS}
    cli = {"sweep_points": S.CLI_MAX_SWEEP_POINTS, "sweep_samples_per_period": list(S.CLI_SWEEP_SAMPLES)}
    return {"api": {**api, **extra.get("api", {})}, "cli": {**cli, **extra.get("cli", {})}}


def presets_doc() -> dict[str, Any]:
    return {name: {"title": p.title, "description": p.description, "values": p.scenario.model_dump(),
                   "provenance": p.provenance,
                   "design_ranges": {k: list(v) for k, v in design_ranges(p.scenario).items()}}
            for name, p in presets().items()}


def paper_studies_doc() -> list[dict[str, Any]]:
    """Section 5's studies: the field and the paper's values, or factors of the scenario's value; the paper's figure."""
    figure = {name: number for number, name, *_ in PAPER_STUDY_FIGURES}
    return [{"name": name, "field": field, kind: list(numbers), "figure": figure.get(name)}
            for name, (field, kind, numbers) in PAPER_STUDY_VALUES.items()]


def metrics_doc() -> list[dict[str, str]]:
    return [{"name": m.name, "unit": m.unit, "help": m.help} for m in METRIC_TABLE]


def schema_document(max_body_bytes: int, extra_limits: dict[str, dict[str, Any]] | None = None,
                    extra: dict[str, Any] | None = None,
                    extra_requests: dict[str, type[BaseModel]] | None = None) -> dict[str, Any]:
    """The whole document of GET /api/schema (`extra`: sections other modules own, e.g. figures, kpis)."""
    return {
        "fields": [field_doc(n) for n in NUMERIC_FIELDS],
        "groups": [{"id": gid, "title": title} for gid, title in GROUPS],
        "options": {n: option_doc(n) for n in OPTION_FIELDS},
        "presets": presets_doc(),
        "default_preset": default_preset_name(),
        "dofs": dofs_doc(),
        "presentation": presentation_doc(),
        "requests": {k: request_doc(m) for k, m in {**REQUESTS, **(extra_requests or {})}.items()},
        "limits": limits_doc(max_body_bytes, extra_limits or {}),
        "metrics": metrics_doc(),
        "paper_studies": paper_studies_doc(),
        "harmonics_checked": list(HARMONICS_CHECKED),
        "calibration": {"default_widening": DEFAULT_WIDENING},
        **(extra or {}),
    }
