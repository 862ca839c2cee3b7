"""The 3D viewer's routes: set a page's scene (POST /api/viewer/scene) and read it back, pause a page
while its dashboard tab is hidden (POST /api/viewer/shown); the viewer's
page and its websocket on the main port (GET and websocket /viewer/page/<token>[/<key>], /viewer/ and
/viewer for the default scene), bridged to viser's loopback server by `app.viewer.bridge`."""

from __future__ import annotations

import math
import re
from typing import Any, Optional

from fastapi import APIRouter, Request, WebSocket
from fastapi.responses import Response
from pydantic import BaseModel, Field

from ...api.errors import ApiError
from ...api.schemas import EXAMPLE_PARAMS, EXAMPLE_PRESET, ScenarioRequest, with_example
from ...api.security import events
from ...api.service import Gate, resolve_request, run_model
from ...api.settings import Settings
from ...viewer.viewer import TOKEN_PATTERN, Viewer
from ...viewer.bridge import bridge, client_page, refuse, viser_path
from ...viewer.session import EXAGGERATION_RANGE, MAX_PARTICLES, SPEED_RANGE, TRANSIENT_RANGE_S


class ViewerSettings(BaseModel):
    """A page's 3D view settings (None: unchanged), in the ranges of the viewer's own controls."""

    exaggeration: Optional[float] = Field(None, ge=EXAGGERATION_RANGE[0], le=EXAGGERATION_RANGE[1],
                                          description="motion exaggeration factor (None: automatic)")
    particles: Optional[int] = Field(None, ge=0, le=MAX_PARTICLES, description="number of flying particles drawn")
    trajectories: Optional[bool] = Field(None, description="draw the particles' trajectories")
    playback_speed: Optional[float] = Field(None, ge=SPEED_RANGE[0], le=SPEED_RANGE[1],
                                            description="playback speed as a fraction of real time")
    with_impact: Optional[bool] = Field(None, description="show the steady state with (or without) impact")
    transient_duration_s: Optional[float] = Field(None, ge=TRANSIENT_RANGE_S[0], le=TRANSIENT_RANGE_S[1],
                                                  description="duration of the transient from rest [s]")


class ViewerSceneRequest(ScenarioRequest, ViewerSettings):
    """POST /api/viewer/scene: the scenario (preset + params, as everywhere) of one page token, and
    optionally its view settings. Take `token` from GET /api/viewer (its page at /viewer/page/<token>
    then shows the scene); the example's made-up token sets a scene no page shows yet."""

    model_config = with_example({"token": "docs-example-page", "preset": EXAMPLE_PRESET, "params": EXAMPLE_PARAMS,
                                 "particles": 200})
    token: str = Field(..., pattern=TOKEN_PATTERN, description="page token from GET /api/viewer")


class ViewerShownRequest(BaseModel):
    """POST /api/viewer/shown: the dashboard's 3D tab of a page token was hidden (False) or shown (True)."""

    model_config = with_example({"token": "docs-example-page", "shown": False})
    token: str = Field(..., pattern=TOKEN_PATTERN, description="page token from GET /api/viewer")
    shown: bool = Field(..., description="False: pause the token's pages (no frames sent); True: resume")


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
            settings = req.model_dump(include=set(ViewerSettings.model_fields))
            return run_model(lambda: viewer.set_scenario(req.token, scenario, name, settings, client))

    @r.post("/api/viewer/shown")
    def set_shown(req: ViewerShownRequest) -> dict[str, Any]:
        """Pause or resume the 3D pages of a token (its dashboard tab hidden or shown); nothing is stored."""
        return viewer.set_shown(req.token, req.shown)

    @r.get("/api/viewer/scene/{token}")
    def get_scene(token: str) -> dict[str, Any]:
        if not re.match(TOKEN_PATTERN, token):
            raise ApiError(422, "token: must match " + TOKEN_PATTERN,
                           [{"field": "token", "reason": "must match " + TOKEN_PATTERN}])
        state = viewer.scene_state(token)
        if state is None:
            raise ApiError(404, f"no scene set for token {token!r}")
        return state

    @r.get("/viewer/", include_in_schema=False)
    @r.get("/viewer/page/{token}", include_in_schema=False)
    @r.get("/viewer/page/{token}/{key}", include_in_schema=False)
    def viewer_page(request: Request, token: Optional[str] = None, key: Optional[str] = None) -> Response:
        if viser_path(token, key) is None:
            raise ApiError(404, "no such viewer page (viewer/page/<token>[/<key>])")
        return client_page(request.headers.get("accept-encoding", ""))

    @r.websocket("/viewer")
    @r.websocket("/viewer/page/{token}")
    @r.websocket("/viewer/page/{token}/{key}")
    async def viewer_socket(websocket: WebSocket, token: Optional[str] = None, key: Optional[str] = None) -> None:
        path = viser_path(token, key)
        if path is None:
            return await refuse(websocket, 404, "no such viewer page (viewer/page/<token>[/<key>])")
        await bridge(websocket, viewer.socket_url(path), viewer.settings.viewer_max_message_bytes,
                     viewer.session_shares)

    return r
