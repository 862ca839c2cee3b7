"""What a client or an operator reads first: health, metrics, the schema, the presets, the viewer's address."""

from __future__ import annotations

from typing import Any, Callable

from fastapi import APIRouter, Request
from fastapi.responses import Response

from flipflow.core.scenario import NUMERIC_FIELDS, Scenario, default_preset_name, field_range, presets

from ...api import schemas as S
from ...api.telemetry import Metrics


def router(metrics: Metrics, schema: Callable[[], dict[str, Any]],
           viewer_info: Callable[[], dict[str, Any]]) -> APIRouter:
    r = APIRouter()

    @r.get("/healthz")
    async def healthz() -> dict[str, str]:
        """Answered on the event loop itself, so it stays quick while the worker threads compute."""
        return {"status": "ok"}

    @r.get("/metrics", include_in_schema=False)
    async def prometheus_metrics() -> Response:
        return Response(metrics.render(), media_type=metrics.content_type)

    document = schema()  # built once: it changes only with the code

    @r.get("/api/schema")
    async def api_schema() -> dict[str, Any]:
        """Every scenario field, option, preset, request default and limit, study metric and figure."""
        return document

    presets_body = presets_document()

    @r.get("/api/presets", response_model=S.PresetsResponse)
    async def list_presets() -> dict[str, Any]:
        return presets_body

    @r.get("/api/viewer")
    def viewer(request: Request) -> dict[str, Any]:
        return viewer_info(request.headers.get("authorization"))  # the page key needs the API token

    return r


def presets_document() -> dict[str, Any]:
    """GET /api/presets: the presets with values and provenance, and every field's range or choices."""
    fields = {}
    for name, f in Scenario.model_fields.items():
        info: dict[str, Any] = {"description": f.description}
        if name in NUMERIC_FIELDS:
            info["min"], info["max"] = field_range(name)
        else:
            info["choices"] = list(f.annotation.__args__)
        fields[name] = info
    return {
        "default": default_preset_name(),
        "presets": [{"name": p.name, "title": p.title, "description": p.description,
                     "params": p.scenario.model_dump(), "provenance": p.provenance} for p in presets().values()],
        "fields": fields,
    }
