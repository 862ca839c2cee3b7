"""GET /api/scenarios/<id>/report: a stored design's report as HTML or PDF (app/design_report/build.py)."""

from __future__ import annotations

from typing import Literal, Optional

from fastapi import APIRouter, Query, Request
from fastapi.responses import Response

from ...design_report.content import UNIT_CHOICES, ReportRefused
from ...design_report.build import (AMPLITUDE_NAMES, FORMATS, LinkNotFound, ReportTooSlow, build_report,
                                    design_from_link, display_units)
from ...design_report.pdf import PAPER_SIZES, PdfUnavailable
from ...api.errors import ApiError, unprocessable
from ...api.service import Service
from ...api.settings import Settings
from ...api.store import ScenarioStore


def router(service: Service, store: ScenarioStore, settings: Settings) -> APIRouter:
    r = APIRouter()

    @r.get("/api/scenarios/{sid}/report", tags=["scenarios"], response_class=Response,
           summary="the design report of a stored scenario (HTML or PDF)",
           responses={200: {"content": {"text/html": {}, "application/pdf": {}}}})
    def design_report(request: Request, sid: str, format: Literal[tuple(FORMATS)] = "html",
                      units: Optional[Literal[UNIT_CHOICES["len"]]] = Query(None, description="lengths (default: the link's)"),
                      freq: Optional[Literal[UNIT_CHOICES["freq"]]] = Query(None, description="frequencies (default: the link's)"),
                      amplitude: Optional[Literal[tuple(AMPLITUDE_NAMES)]] = Query(
                          None, description="amplitudes 0-peak or peak-to-peak (default: the link's)"),
                      paper: Literal[PAPER_SIZES] = "A4") -> Response:
        """Built in a worker thread under the heavy-work gate, within the request time limit; the figures
        and the PDF come from the server's Chromium (FLIPFLOW_CHROMIUM_PATH): without it HTML only. The
        share link it prints is absolute, on the host and path prefix the request came through."""
        try:
            design = design_from_link(store, sid, f"{str(request.base_url).rstrip('/')}/s/{sid}")
            shown = display_units(units, freq, amplitude, design.view)
            with service.heavy.held():
                body = build_report(design, shown, format, settings.chromium_path, settings.request_timeout_s, paper,
                                    service.operating_point)
        except LinkNotFound as exc:
            raise ApiError(404, str(exc)) from None
        except ReportRefused as exc:
            raise unprocessable(exc.field, exc.reason) from None
        except PdfUnavailable as exc:
            raise ApiError(501, f"no PDF on this server: {exc}", [{"field": "format", "reason": str(exc)}]) from None
        except ReportTooSlow as exc:
            raise ApiError(503, str(exc), headers={"Retry-After": "10"}) from None
        name = f"flipflow-design-{sid}.{format}"
        return Response(body, media_type=FORMATS[format],
                        headers={"Content-Disposition": f'inline; filename="{name}"', "Cache-Control": "no-store"})

    return r
