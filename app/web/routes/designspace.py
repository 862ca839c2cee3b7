"""Design-space studies over HTTP: start, follow (NDJSON), fetch, cancel; stored and shareable."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Path
from fastapi.responses import StreamingResponse

from ...studies.designspace_jobs import STUDY_ID_PATTERN, StudyRunner
from ...studies.study_specs import StudySpec
from ...api.errors import busy
from ..streaming import NDJSON, FollowStreams, large_json_response

MAX_STREAMS = 16  # open progress streams
JSON = "application/json"
StudyId = Annotated[str, Path(pattern=STUDY_ID_PATTERN, description="a study id from POST /api/studies")]


def router(runner: StudyRunner) -> APIRouter:
    r = APIRouter()
    streams = FollowStreams(MAX_STREAMS, "study progress")

    @r.post("/api/studies")
    def start(spec: StudySpec) -> dict[str, Any]:
        """Start a grid or Monte Carlo study; the id is the hash of the spec (same spec, same id)."""
        return runner.start(spec)

    @r.get("/api/studies/{sid}", response_class=StreamingResponse, responses={200: {"content": {JSON: {}}}})
    def get(sid: StudyId) -> StreamingResponse:
        """The study's status and spec; its results once done, the finished part while running; only the
        status of a failed or cancelled one. Built in a worker thread, a finished study's body once."""
        return large_json_response(runner.body(sid))

    @r.get("/api/studies/{sid}/status")
    def status(sid: StudyId) -> dict[str, Any]:
        """id, status (running | done | cancelled | failed), done, total, error: light, for polling."""
        return runner.status(sid)

    @r.get("/api/studies/{sid}/stream", response_class=StreamingResponse, responses={200: {"content": {NDJSON: {}}}})
    def stream(sid: StudyId) -> StreamingResponse:
        """NDJSON: progress with the metrics of each finished chunk, until done, cancelled or failed."""
        runner.status(sid)
        return streams.open(runner.follow(sid), busy)

    @r.post("/api/studies/{sid}/cancel")
    def cancel(sid: StudyId) -> dict[str, Any]:
        return runner.cancel(sid)

    return r
