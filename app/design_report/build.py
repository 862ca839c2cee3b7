"""One design report, HTML or PDF, from a scenario or a share link: what the CLI, the route and the library call.

`design_from_link(store, sid)` reads a stored scenario with what its link carries: the view state
(units, check limits, key-figure bands, tab inputs), case A, the calibration its calibrated inputs
name, the Sobol' / optimisation studies the dashboard recorded (`view.studies`) and the measurement
its Measurements tab shows (`view.measure`).
`build_report(design, units, fmt, chromium, time_limit_s)` computes and renders it within a time limit.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from pydantic import ValidationError

from flipflow.core.scenario import UnknownPreset, presets, resolve

from .content import Design, ReportRefused, Solver, checked_units, report_data
from .html import report_html
from .pdf import PAPER_SIZES, html_to_pdf, require_chromium
from ..api.errors import field_errors
from ..api.service import compute_operating_point
from ..api.store import SCHEMA_VERSION, ScenarioStore

FORMATS = {"html": "text/html; charset=utf-8", "pdf": "application/pdf"}
AMPLITUDE_NAMES = {"0-pk": "0pk", "p-p": "pp"}  # the CLI's and API's spellings of the amplitude toggle
STUDY_KINDS = ("sobol", "optimize")


class ReportTooSlow(RuntimeError):
    """The report did not finish within its time limit."""


class LinkNotFound(LookupError):
    """No stored scenario with this id."""


def display_units(units: str | None = None, freq: str | None = None, amplitude: str | None = None,
                  view: dict[str, Any] | None = None) -> dict[str, str]:
    """The display units from the flags (mm|um, Hz|rpm, 0-pk|p-p), else the link's view, else the defaults."""
    shown = dict((view or {}).get("units") or {})
    shown = {k: v for k, v in shown.items() if k in ("len", "freq", "amp")}
    if units is not None:
        shown["len"] = units
    if freq is not None:
        shown["freq"] = freq
    if amplitude is not None:
        if amplitude not in AMPLITUDE_NAMES:
            raise ReportRefused("amplitude", f"{amplitude!r} is not one of {', '.join(AMPLITUDE_NAMES)}")
        shown["amp"] = AMPLITUDE_NAMES[amplitude]
    try:
        return checked_units(shown)
    except ReportRefused:
        if units is None and freq is None and amplitude is None:  # a stored view with an odd unit: the defaults
            return checked_units({})
        raise


def _scenario(preset: str, params: dict[str, Any], where: str):
    try:
        return resolve(preset, params)
    except UnknownPreset:
        raise ReportRefused(f"{where}.preset", f"unknown preset {preset!r}; one of {', '.join(presets())}") from None
    except ValidationError as exc:
        first = field_errors(exc)[0]
        raise ReportRefused(f"{where}.{first['field']}", first["reason"]) from None


def _calibration(store: ScenarioStore, view: dict[str, Any], values: dict[str, Any]) -> dict[str, Any] | None:
    """The calibration that a calibrated input (still at its fitted value) names."""
    for name, entry in (view.get("provenance") or {}).items():
        cid = entry.get("calibration") if isinstance(entry, dict) else None
        if isinstance(cid, str) and values.get(name) == entry.get("value"):
            stored = store.get_calibration(cid)
            if stored is not None:
                return {"id": cid, "request": stored["spec"], "result": stored["results"]}
    return None


def _study(store: ScenarioStore, view: dict[str, Any], kind: str) -> dict[str, Any] | None:
    sid = (view.get("studies") or {}).get(kind)
    stored = store.get_study(sid) if isinstance(sid, str) else None
    if stored is None or stored["spec"].get("kind") != kind:
        return None
    return {"id": sid, **stored, "spec": {k: v for k, v in stored["spec"].items() if k != "executor_address"}}


def _measurement(store: ScenarioStore, view: dict[str, Any]) -> dict[str, Any] | None:
    """The stored measurement the dashboard's Measurements tab names (`view.measure.id`, its segment shown)."""
    shown = view.get("measure") if isinstance(view.get("measure"), dict) else {}
    mid = shown.get("id")
    stored = store.get_measurement(mid) if isinstance(mid, str) else None
    if stored is None:
        return None
    segment = shown.get("segment") if isinstance(shown.get("segment"), int) else 0
    return {"id": mid, **stored["results"], "segment": segment}


def design_from_link(store: ScenarioStore, sid: str, link: str | None = None) -> Design:
    """The stored scenario `sid` with what its link carries (LinkNotFound for an unknown id)."""
    payload = store.get(sid)
    if payload is None:
        raise LinkNotFound(f"no stored scenario with id {sid!r}")
    if payload.get("schema_version") != SCHEMA_VERSION:
        raise ReportRefused("scenario", f"stored with schema version {payload.get('schema_version')}, "
                                        f"this version reads {SCHEMA_VERSION}")
    view = payload.get("view") if isinstance(payload.get("view"), dict) else {}
    scenario = _scenario(payload["preset"], payload["params"], "params")
    case_a = None
    a = view.get("caseA")
    if isinstance(a, dict) and isinstance(a.get("preset"), str) and isinstance(a.get("params"), dict):
        case_a = (a["preset"], _scenario(a["preset"], a["params"], "view.caseA"))
    return Design(scenario, payload["preset"], payload.get("title") or "", link or f"/s/{sid}", view, case_a,
                  _calibration(store, view, scenario.model_dump()), _study(store, view, "sobol"),
                  _study(store, view, "optimize"), _measurement(store, view))


def build_report(design: Design, units: dict[str, str] | None, fmt: str, chromium: Path | None,
                 time_limit_s: float, paper: str = "A4", solve: Solver = compute_operating_point) -> bytes:
    """The report as `fmt` ("html" | "pdf") bytes; ReportRefused, PdfUnavailable (app/design_report/pdf.py) or
    ReportTooSlow otherwise."""
    if fmt not in FORMATS:
        raise ReportRefused("format", f"{fmt!r} is not one of {', '.join(FORMATS)}")
    if paper not in PAPER_SIZES:
        raise ReportRefused("paper", f"{paper!r} is not one of {', '.join(PAPER_SIZES)}")
    if fmt == "pdf":
        require_chromium(chromium)  # before computing anything
    start = time.monotonic()

    def remaining() -> float:
        left = time_limit_s - (time.monotonic() - start)
        if left <= 0:
            raise ReportTooSlow(f"the report took longer than its limit of {time_limit_s:g} s")
        return left

    data = report_data(design, units, solve)
    remaining()
    html = report_html(data, chromium, paper if fmt == "pdf" else None)
    if fmt == "html":
        return html.encode("utf-8")
    return html_to_pdf(html, chromium, remaining())
