"""The ASGI application: API, dashboard files, security headers, limits, the 3D viewer's lifetime."""

from __future__ import annotations

import logging
import threading
from contextlib import asynccontextmanager
from pathlib import Path
from typing import Any

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import FileResponse, JSONResponse, Response
from fastapi.staticfiles import StaticFiles
from starlette.exceptions import HTTPException as StarletteHTTPException

from .api import ApiError, HeavyGate, build_router, error_response
from .errors import request_field
from .report import report_router
from .security import bounded_error_body, install as install_security
from .server import run as run_server
from .studies import study_router
from .viewer import Viewer, viewer_router
from .serialize import NotFinite
from .settings import Settings
from .store import ScenarioStore

log = logging.getLogger("flipflow")
STATIC_DIR = Path(__file__).resolve().parent.parent / "static"


def plotly_js_path() -> Path:
    """Plotly.js as shipped inside the installed plotly package (served locally, no CDN)."""
    import plotly

    return Path(plotly.__file__).resolve().parent / "package_data" / "plotly.min.js"


def warm_up() -> None:
    """Solve the default preset once and sweep two frequencies, so that the compiled kernels are
    loaded (or, after a fresh install, compiled) before the first page asks for them."""
    import math

    import numpy as np

    from core.model import FlipFlowModel

    try:
        model = FlipFlowModel.example()
        model.run_solve()
        model.run_sweep(2 * math.pi * np.array([5.0, 10.0]))
    except Exception:  # a failed warm-up only costs the first request its compile time
        log.exception("warm-up failed")


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or Settings()
    store = ScenarioStore.from_settings(settings)
    gate = HeavyGate(settings.heavy_concurrency)
    viewer = _make_viewer(settings)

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

    app = FastAPI(title="flipflow", version="0.1.0", lifespan=lifespan,
                  description="Vibrating flip-flow screens with material impact: solve, sweep, study, share.")
    app.state.settings, app.state.store, app.state.viewer = settings, store, viewer

    def viewer_info(authorization: str | None = None) -> dict[str, Any]:
        return viewer.info(authorization) if viewer is not None else {"enabled": False}

    app.include_router(build_router(store, gate, viewer_info, settings.request_timeout_s))
    if viewer is not None:
        app.include_router(viewer_router(viewer, gate))  # the same heavy gate as every solving route
    app.include_router(report_router())
    app.include_router(study_router(store))

    @app.exception_handler(ApiError)
    async def _api_error(request: Request, exc: ApiError) -> JSONResponse:
        return error_response(exc)

    @app.exception_handler(RequestValidationError)
    async def _validation_error(request: Request, exc: RequestValidationError) -> JSONResponse:
        items = []
        for err in exc.errors():
            items.append({"field": request_field(tuple(err.get("loc", ()))), "reason": str(err.get("msg", "invalid"))})
        return JSONResponse(bounded_error_body(items), status_code=422)

    @app.exception_handler(StarletteHTTPException)
    async def _http_error(request: Request, exc: StarletteHTTPException) -> JSONResponse:
        return JSONResponse({"message": str(exc.detail), "detail": []}, status_code=exc.status_code,
                            headers=getattr(exc, "headers", None))

    @app.exception_handler(NotFinite)
    async def _not_finite(request: Request, exc: NotFinite) -> JSONResponse:
        return error_response(ApiError(422, f"scenario: {exc}", [{"field": "scenario", "reason": str(exc)}]))

    @app.exception_handler(Exception)
    async def _unexpected(request: Request, exc: Exception) -> JSONResponse:
        log.error("unhandled error on %s %s", request.method, request.url.path, exc_info=exc)
        return JSONResponse({"message": "internal error", "detail": []}, status_code=500)

    index = STATIC_DIR / "index.html"

    @app.get("/", include_in_schema=False)
    def dashboard() -> FileResponse:
        return FileResponse(index)

    @app.get("/s/{sid}", include_in_schema=False)
    def shared(sid: str) -> Response:
        if store.get(sid) is None:
            return JSONResponse({"message": f"no stored scenario with id {sid!r}", "detail": []}, status_code=404)
        return FileResponse(index)

    @app.get("/favicon.ico", include_in_schema=False)
    def favicon() -> FileResponse:
        return FileResponse(STATIC_DIR / "favicon.svg", media_type="image/svg+xml")

    @app.get("/vendor/plotly.min.js", include_in_schema=False)
    def plotly_js() -> FileResponse:
        return FileResponse(plotly_js_path(), media_type="text/javascript")

    app.mount("/static", StaticFiles(directory=STATIC_DIR), name="static")
    install_security(app, settings, lambda: viewer.port if viewer is not None and viewer.running else None)
    return app


def _make_viewer(settings: Settings) -> Viewer | None:
    return Viewer.from_settings(settings) if settings.viewer_enabled else None


def serve(host: str | None = None, port: int | None = None, data_dir: str | None = None,
          viewer_port: int | None = None) -> None:
    """Run the app under uvicorn (the `flipflow serve` command)."""
    import faulthandler

    faulthandler.enable()  # a crash in native code leaves its stack in the log
    overrides: dict[str, Any] = {k: v for k, v in
                                 {"host": host, "port": port, "data_dir": data_dir, "viewer_port": viewer_port}.items()
                                 if v is not None}
    settings = Settings(**overrides)
    print(f"flipflow: dashboard on http://{settings.host}:{settings.port}  (data in {settings.data_dir})", flush=True)
    run_server(create_app(settings), settings)
