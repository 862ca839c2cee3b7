"""GET /report (the page), GET /api/report (the report JSON, computed once) and GET /api/figures."""

from __future__ import annotations

import json
import threading
from pathlib import Path
from typing import Any

from fastapi import APIRouter, Request
from fastapi.responses import HTMLResponse, Response

from ..figure_specs import figure_specs
from ..report_build import build_report
from .pages import page_response

STATIC_DIR = Path(__file__).resolve().parent.parent.parent / "static"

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
    """GET /api/report, GET /api/figures and GET /report (static/report.html)."""
    router = APIRouter()

    @router.get("/api/report", tags=["report"], summary="reproduction table, live checks and Figs 9-16",
                response_class=Response)
    def api_report() -> Response:
        return Response(cached_report_bytes(), media_type="application/json")

    @router.get("/api/figures", tags=["report"], summary="the figure definitions (Figs 9-16, dashboard views)")
    def api_figures() -> list[dict[str, Any]]:
        return figure_specs()

    @router.get("/report", include_in_schema=False, response_class=HTMLResponse)
    def report_page(request: Request) -> HTMLResponse:
        return page_response(request, STATIC_DIR / "report.html")

    return router
