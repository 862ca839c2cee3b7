"""GET /report (the page), GET /api/report (the report JSON, computed once), its summary
(GET /api/report/summary, the first screen's line) and GET /api/figures."""

from __future__ import annotations

import json
import threading
from pathlib import Path
from typing import Any

from fastapi import APIRouter, Request
from fastapi.responses import HTMLResponse, Response

from ...figures.specs import figure_specs
from ...report.build import build_report, reproduction_summary
from .pages import page_response

STATIC_DIR = Path(__file__).resolve().parents[3] / "static"

_REPORT_LOCK = threading.Lock()
_REPORT_BYTES: bytes | None = None
_SUMMARY: dict[str, Any] | None = None


def cached_report_bytes() -> bytes:
    """The report JSON, computed once per process (it is deterministic)."""
    global _REPORT_BYTES
    with _REPORT_LOCK:
        if _REPORT_BYTES is None:
            _REPORT_BYTES = json.dumps(build_report(), allow_nan=False, separators=(",", ":")).encode()
        return _REPORT_BYTES


def cached_summary() -> dict[str, Any]:
    """The reproduction summary, computed once per process (from the report when it is built already)."""
    global _SUMMARY
    with _REPORT_LOCK:
        if _SUMMARY is None:
            _SUMMARY = reproduction_summary(json.loads(_REPORT_BYTES) if _REPORT_BYTES is not None else None)
        return _SUMMARY


def report_router() -> APIRouter:
    """GET /api/report, GET /api/figures and GET /report (static/report.html)."""
    router = APIRouter()

    @router.get("/api/report", tags=["report"], summary="reproduction table, live checks and Figs 9-16",
                response_class=Response)
    def api_report() -> Response:
        return Response(cached_report_bytes(), media_type="application/json")

    @router.get("/api/report/summary", tags=["report"],
                summary="how many of the paper's figures the default preset reproduces (the report's summary)")
    def api_report_summary() -> dict[str, Any]:
        """{preset, figures, counts: {reproduced, not reproduced, contradicts the model, not computable},
        section}: the report's verdict counts; `section` is the summary's anchor on /report."""
        return cached_summary()

    @router.get("/api/figures", tags=["report"], summary="the figure definitions (Figs 9-16, dashboard views)")
    def api_figures() -> list[dict[str, Any]]:
        return figure_specs()

    @router.get("/report", include_in_schema=False, response_class=HTMLResponse)
    def report_page(request: Request) -> HTMLResponse:
        return page_response(request, STATIC_DIR / "report.html")

    return router
