"""The ASGI application: the service, its routes, the dashboard's files, headers, limits, the 3D viewer."""

from __future__ import annotations

import faulthandler
import logging
import threading
from contextlib import asynccontextmanager
from typing import Any

import numpy as np
import uvicorn
from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse, Response
from starlette.exceptions import HTTPException as StarletteHTTPException

from core.measurements import MAX_UPLOAD_BYTES, schema as measurement_schema
from core.model import FlipFlowModel

from .designspace import LIMITS as STUDY_LIMITS, REQUESTS as STUDY_REQUESTS, StudyRunner
from .figures import figure_specs
from .errors import ApiError, error_body, error_response, request_validation_response
from .metrics import Metrics, MetricsMiddleware
from .calibration import LIMITS as CALIBRATION_LIMITS, CalibrationRunner
from .routes import analysis, calibration, designspace, pages, report, scenarios, streams, system
from .schema_doc import schema_document
from .serialize import NotFinite, kpis_doc
from .service import Service
from .settings import Settings
from .store import ScenarioStore
from .viewer import Viewer, viewer_router

log = logging.getLogger("flipflow")
WARM_UP_SPEEDS = np.array([0.5, 1.0])  # relative to the operating speed


UPLOAD_PATHS = ("/api/calibrations", "/api/calibrations/preview")  # bodies that carry a measurement file
UPLOAD_OVERHEAD_BYTES = 64 * 1024  # the JSON around the file


class BodyLimit:
    """ASGI middleware: refuse request bodies above `limit` bytes (uploads: `upload_limit`) with 413."""

    def __init__(self, app: Any, limit: int, upload_limit: int):
        self.app, self.default_limit, self.upload_limit = app, limit, upload_limit

    async def __call__(self, scope: dict, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        limit = self.upload_limit if scope.get("path") in UPLOAD_PATHS else self.default_limit
        declared = dict(scope.get("headers") or []).get(b"content-length")
        if declared is not None and (not declared.isdigit() or int(declared) > limit):
            return await self._too_large(send, limit)
        if declared is not None:
            return await self.app(scope, receive, send)
        # no Content-Length (chunked): read the body first, refuse it whole if too large
        messages, seen = [], 0
        while True:
            message = await receive()
            messages.append(message)
            seen += len(message.get("body", b""))
            if seen > limit:
                return await self._too_large(send, limit)
            if message["type"] != "http.request" or not message.get("more_body", False):
                break

        async def replay() -> dict:
            return messages.pop(0) if messages else await receive()

        await self.app(scope, replay, send)

    async def _too_large(self, send: Any, limit: int) -> None:
        what = "measurement uploads (upload_bytes)" if limit == self.upload_limit else "requests (body_bytes)"
        await JSONResponse(error_body(f"request body exceeds {limit} bytes, the limit of {what}", []),
                           status_code=413)({"type": "http"}, None, send)


def viewer_origins(viewer: "Viewer | None", request_host: str | None) -> list[str]:
    """The viewer's own origin and the same port on the host the page was opened with."""
    if viewer is None:
        return []
    origins = [viewer.origin()]
    if request_host and f"//{request_host}:" not in origins[0]:
        host = f"[{request_host}]" if ":" in request_host else request_host
        origins.append(f"http://{host}:{viewer.port}")
    return origins


def security_headers(viewer_origins: list[str]) -> dict[str, str]:
    frame = "".join(f" {o}" for o in viewer_origins)
    ws = "".join(f" {o.replace('http://', 'ws://', 1)}" for o in viewer_origins)
    csp = ("default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data: blob:; "
           f"font-src 'self' data:; connect-src 'self'{ws}; frame-src 'self'{frame}; frame-ancestors 'self'; "
           "object-src 'none'; base-uri 'self'; form-action 'self'")
    return {"Content-Security-Policy": csp, "X-Content-Type-Options": "nosniff",
            "Referrer-Policy": "same-origin", "X-Frame-Options": "SAMEORIGIN"}


def warm_up() -> None:
    """Solve the default preset once and sweep two frequencies, so that the compiled kernels are
    loaded (or, after a fresh install, compiled) before the first page asks for them."""
    try:
        model = FlipFlowModel.example()
        model.run_solve()
        model.run_sweep(model.machine.omega * WARM_UP_SPEEDS)
    except Exception:  # a failed warm-up only costs the first request its compile time
        log.exception("warm-up failed")


def install_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(ApiError)
    async def _api_error(request: Request, exc: ApiError) -> JSONResponse:
        return error_response(exc)

    @app.exception_handler(RequestValidationError)
    async def _validation_error(request: Request, exc: RequestValidationError) -> JSONResponse:
        return request_validation_response(list(exc.errors()))

    @app.exception_handler(StarletteHTTPException)
    async def _http_error(request: Request, exc: StarletteHTTPException) -> JSONResponse:
        return JSONResponse(error_body(str(exc.detail), []), status_code=exc.status_code,
                            headers=getattr(exc, "headers", None))

    @app.exception_handler(NotFinite)
    async def _not_finite(request: Request, exc: NotFinite) -> JSONResponse:
        return error_response(ApiError(422, f"scenario: {exc}", [{"field": "scenario", "reason": str(exc)}]))

    @app.exception_handler(Exception)
    async def _unexpected(request: Request, exc: Exception) -> JSONResponse:
        log.error("unhandled error on %s %s", request.method, request.url.path, exc_info=exc)
        return JSONResponse(error_body("internal error", []), status_code=500)


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or Settings()
    metrics = Metrics()
    store = ScenarioStore(settings.database_path)
    service = Service(metrics, settings.heavy_concurrency, settings.solve_concurrency, settings.solve_wait_s)
    viewer = Viewer(settings.viewer_host, settings.viewer_port, solve=service.operating_point) \
        if settings.viewer_enabled else None

    @asynccontextmanager
    async def lifespan(app: FastAPI):
        threading.Thread(target=warm_up, name="flipflow-warm-up", daemon=True).start()
        if viewer is not None:
            viewer.start()
        try:
            yield
        finally:
            if viewer is not None:
                viewer.stop()

    app = FastAPI(title="flipflow", version="0.1.0", lifespan=lifespan, docs_url=None, redoc_url=None,
                  description="Vibrating flip-flow screens with material impact: solve, sweep, study, share.")
    app.state.settings, app.state.store, app.state.viewer, app.state.service = settings, store, viewer, service

    def viewer_info() -> dict[str, Any]:
        return viewer.info() if viewer is not None else {"enabled": False}

    def update_viewer(token: str, point: Any, preset: str) -> dict[str, Any]:
        return viewer.set_scenario(token, point.scenario, preset) if viewer is not None else {"enabled": False}

    def schema() -> dict[str, Any]:
        return schema_document(settings.max_body_bytes, {"api": {**STUDY_LIMITS, **CALIBRATION_LIMITS}}, {"figures": figure_specs(), "kpis": kpis_doc(),
                                                                   "measurements": measurement_schema()},
                               STUDY_REQUESTS)

    app.include_router(system.router(metrics, schema, viewer_info))
    app.include_router(analysis.router(service, update_viewer))
    app.include_router(streams.router(service, settings.request_timeout_s))
    app.include_router(scenarios.router(service, store))
    app.include_router(designspace.router(StudyRunner(store)))
    app.include_router(calibration.router(CalibrationRunner(store, service.heavy)))
    if viewer is not None:
        app.include_router(viewer_router(viewer, service.solves))
    app.include_router(report.report_router())
    app.include_router(pages.router(store))
    install_error_handlers(app)

    @app.middleware("http")
    async def _headers(request: Request, call_next: Any) -> Response:
        response = await call_next(request)
        for k, v in security_headers(viewer_origins(viewer, request.url.hostname)).items():
            response.headers.setdefault(k, v)
        return response

    pages.mount_static(app)
    app.add_middleware(BodyLimit, limit=settings.max_body_bytes, upload_limit=MAX_UPLOAD_BYTES + UPLOAD_OVERHEAD_BYTES)
    app.add_middleware(MetricsMiddleware, metrics=metrics)
    return app


def serve(host: str | None = None, port: int | None = None, data_dir: str | None = None,
          viewer_port: int | None = None) -> None:
    """Run the app under uvicorn (the `flipflow serve` command)."""
    faulthandler.enable()  # a crash in native code leaves its stack in the log
    overrides: dict[str, Any] = {k: v for k, v in
                                 {"host": host, "port": port, "data_dir": data_dir, "viewer_port": viewer_port}.items()
                                 if v is not None}
    settings = Settings(**overrides)
    print(f"flipflow: dashboard on http://{settings.host}:{settings.port}  (data in {settings.data_dir})", flush=True)
    uvicorn.run(create_app(settings), host=settings.host, port=settings.port, log_level="info")
