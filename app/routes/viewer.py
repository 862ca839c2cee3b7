"""The 3D viewer's HTTP routes: set a page's scene (POST /api/viewer/scene) and read it back."""

from __future__ import annotations

import math
import re
from typing import Any, Optional

from fastapi import APIRouter, Request
from pydantic import Field

from ..errors import ApiError
from ..schemas import ScenarioRequest
from ..security import events
from ..service import Gate, resolve_request, run_model
from ..settings import Settings
from ..viewer import TOKEN_PATTERN, Viewer


class ViewerSceneRequest(ScenarioRequest):
    """POST /api/viewer/scene: the scenario (preset + params, as everywhere) of one page token."""

    token: str = Field(..., pattern=TOKEN_PATTERN, description="page token from GET /api/viewer")
    exaggeration: Optional[float] = Field(None, ge=1, le=1000, description="motion exaggeration factor")
    with_impact: Optional[bool] = Field(None, description="show the steady state with (or without) impact")


def viewer_router(viewer: Viewer, gate: Gate | None = None) -> APIRouter:
    """POST /api/viewer/scene (set a page's scenario) and GET /api/viewer/scene/{token}.

    Setting a scene solves its scenario, so it passes the app's heavy-request gate like the other
    solving routes: when the gate is full it answers 503 with Retry-After instead of queueing the
    solve. Without a gate (a router built on its own) it gets one of its own, of the default size.
    Each client (remote address) may post `viewer_scene_burst` scenes at once, refilled at
    `viewer_scene_per_s`; beyond that 429 with Retry-After."""
    gate = gate or Gate(Settings.model_fields["heavy_concurrency"].default, "other computations")
    r = APIRouter()

    @r.post("/api/viewer/scene")
    def set_scene(req: ViewerSceneRequest, request: Request) -> dict[str, Any]:
        client = request.client.host if request.client else "local"
        wait_s = viewer.scene_limits.take(client)
        if wait_s > 0:
            events.event("viewer-scene-rate", "refused scene posts beyond FLIPFLOW_VIEWER_SCENE_BURST/PER_S")
            raise ApiError(429, "too many scene posts from this client; retry shortly",
                           headers={"Retry-After": str(math.ceil(wait_s))})
        scenario, name = resolve_request(req)
        with gate.held():
            return run_model(lambda: viewer.set_scenario(req.token, scenario, name, req.exaggeration,
                                                         req.with_impact, client))

    @r.get("/api/viewer/scene/{token}")
    def get_scene(token: str) -> dict[str, Any]:
        if not re.match(TOKEN_PATTERN, token):
            raise ApiError(422, "token: must match " + TOKEN_PATTERN,
                           [{"field": "token", "reason": "must match " + TOKEN_PATTERN}])
        state = viewer.scene_state(token)
        if state is None:
            raise ApiError(404, f"no scene set for token {token!r}")
        return state

    return r
