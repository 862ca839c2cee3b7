"""The ASGI application: the service, its routes, the dashboard's files, headers, limits, the 3D viewer."""

from __future__ import annotations

import faulthandler
import math
import logging
import threading
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

import numpy as np
from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from flipflow.core.measurements import schema as measurement_schema
from flipflow.core.recording import schema as recording_schema
from flipflow.core.model import FlipFlowModel

from ..studies.designspace_jobs import LIMITS as STUDY_LIMITS, StudyRunner
from ..studies.study_specs import REQUESTS as STUDY_REQUESTS
from . import openapi_errors
from ..figures.specs import figure_specs
from ..api.errors import ApiError, error_body, error_response, request_validation_response
from ..api.telemetry import Metrics, MetricsMiddleware
from ..studies.calibration_jobs import LIMITS as CALIBRATION_LIMITS, CalibrationRunner
from ..measurements.service import LIMITS as MEASUREMENT_LIMITS, MeasurementService
from .routes import (analysis, calibration, design_report, designspace, measurements, pages, report, scenarios,
                     streams, system)
from .schema_doc import schema_document
from ..api.serialize import NotFinite, kpis_doc
from ..api.security import events, install as install_security
from ..api.limits import CLIENT
from ..api.targets_request import targets_schema_doc
from .server import run as run_server
from ..api.service import Service
from ..api.settings import Settings, default_data_dir
from ..api.store import ScenarioStore
from .routes.viewer import ViewerSettings, viewer_router
from ..viewer.viewer import Viewer

log = logging.getLogger("flipflow")
WARM_UP_SPEEDS = np.array([0.5, 1.0])  # relative to the operating speed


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


def api_schema(settings: Settings) -> dict[str, Any]:
    """The document of GET /api/schema for these settings (also `flipflow.schema()`, without a server)."""
    return schema_document(settings.max_body_bytes, {"api": {**STUDY_LIMITS, **CALIBRATION_LIMITS, **MEASUREMENT_LIMITS}},
                           {"figures": figure_specs(), "kpis": kpis_doc(), "targets": targets_schema_doc(),
                            "measurements": {**measurement_schema(), "recordings": recording_schema()}},
                           {**STUDY_REQUESTS, "viewer_scene": ViewerSettings})


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or Settings()
    metrics = Metrics()
    store = ScenarioStore.from_settings(settings)
    service = Service(metrics, settings.heavy_concurrency)
    viewer = Viewer.from_settings(settings, solve=service.operating_point) if settings.viewer_enabled else None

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

    def viewer_info(authorization: str | None = None) -> dict[str, Any]:
        return viewer.info(authorization) if viewer is not None else {"enabled": False}

    def update_viewer(token: str, point: Any, preset: str) -> dict[str, Any]:
        """A solve's scene for a page, under the same per-client rate limit as POST /api/viewer/scene; it is
        built and pushed on the viewer's thread (the answer names its revision): the solve never waits for it."""
        if viewer is None:
            return {"enabled": False}
        client = CLIENT.get() or "local"
        wait_s = viewer.scene_limits.take(client)
        if wait_s > 0:
            events.event("viewer-scene-rate", "refused scene posts beyond FLIPFLOW_VIEWER_SCENE_BURST/PER_S")
            return {"enabled": True, "refused": "too many scene posts from this client; retry shortly",
                    "retry_after_s": math.ceil(wait_s)}
        return viewer.push_scenario(token, point.scenario, preset, client=client)

    app.include_router(system.router(metrics, lambda: api_schema(settings), viewer_info))
    app.include_router(analysis.router(service, update_viewer))
    app.include_router(streams.router(service, settings.request_timeout_s))
    app.include_router(scenarios.router(service, store))
    app.include_router(design_report.router(service, store, settings))
    app.include_router(designspace.router(StudyRunner(store)))
    app.include_router(calibration.router(CalibrationRunner(store, service.heavy)))
    app.include_router(measurements.router(MeasurementService(store, service.heavy)))
    if viewer is not None:
        app.include_router(viewer_router(viewer, service.heavy))
    app.include_router(report.report_router())
    app.include_router(pages.router(store))
    install_error_handlers(app)
    openapi_errors.install(app)

    pages.mount_static(app)
    install_security(app, settings, metrics)
    app.add_middleware(MetricsMiddleware, metrics=metrics)  # outermost: counts the guards' refusals too
    return app


def serve(host: str | None = None, port: int | None = None, data_dir: str | None = None,
          viewer_port: int | None = None, root_path: str | None = None, forwarded_allow_ips: str | None = None) -> None:
    """Run the app under uvicorn (the `flipflow serve` command); None: the setting's FLIPFLOW_* value or default."""
    given = {"host": host, "port": port, "data_dir": data_dir, "viewer_port": viewer_port, "root_path": root_path,
             "forwarded_allow_ips": forwarded_allow_ips}
    settings = Settings(**{k: v for k, v in given.items() if v is not None})
    faulthandler.enable()  # a crash in native code leaves its stack in the log
    print(banner(settings), flush=True)
    run_server(create_app(settings), settings)


def banner(settings: Settings) -> str:
    """What `flipflow serve` prints first: the one address to open, where the data lives (and that the
    default data directory is shared by every run of this user), and that the 3D viewer needs no address."""
    where = (f"serving http://{settings.host}:{settings.port}/ to a proxy that strips {settings.root_path}/ "
             f"(users open <the proxy's address>{settings.root_path}/)" if settings.root_path
             else f"dashboard on http://{settings.host}:{settings.port}")
    shared = Path(settings.data_dir).resolve() == default_data_dir().resolve()
    data = (f"data in {settings.data_dir}: the default, shared by every flipflow run of this user "
            "(--data-dir or FLIPFLOW_DATA_DIR for another)" if shared
            else f"data in {settings.data_dir} (--data-dir / FLIPFLOW_DATA_DIR)")
    lines = [f"flipflow: {where}", f"flipflow: {data}"]
    if settings.viewer_enabled:
        lines.append("flipflow: the 3D view is served on the same address (its own server is internal, loopback only)")
    return "\n".join(lines)
