"""Calibration to measurements over HTTP: preview a file, start a fit, follow it (NDJSON), fetch, cancel."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Path
from fastapi.responses import StreamingResponse

from ...studies.calibration_jobs import (CALIBRATION_ID_PATTERN, CalibrationRequest, CalibrationRunner, PreviewRequest,
                                         measurements_of)
from ...api.errors import busy
from ..streaming import NDJSON, FollowStreams

MAX_STREAMS = 16  # open progress streams

CalibrationId = Annotated[str, Path(pattern=CALIBRATION_ID_PATTERN, description="an id from POST /api/calibrations")]


def router(runner: CalibrationRunner) -> APIRouter:
    r = APIRouter()
    streams = FollowStreams(MAX_STREAMS, "calibration progress")

    @r.post("/api/calibrations/preview")
    def preview(req: PreviewRequest) -> dict[str, Any]:
        """The rows as parsed (SI values, conversions, notes) before anything is fitted."""
        return measurements_of(req).preview()

    @r.post("/api/calibrations")
    def start(req: CalibrationRequest) -> dict[str, Any]:
        """Start a fit; the id is the hash of the request (the same request is fitted and stored once)."""
        return runner.start(req)

    @r.get("/api/calibrations/{cid}")
    def get(cid: CalibrationId) -> dict[str, Any]:
        return runner.get(cid)

    @r.get("/api/calibrations/{cid}/stream", response_class=StreamingResponse, responses={200: {"content": {NDJSON: {}}}})
    def stream(cid: CalibrationId) -> StreamingResponse:
        runner.status(cid)
        return streams.open(runner.follow(cid), busy)

    @r.post("/api/calibrations/{cid}/cancel")
    def cancel(cid: CalibrationId) -> dict[str, Any]:
        return runner.cancel(cid)

    return r
