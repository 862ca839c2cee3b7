"""Design-space studies over HTTP: start, follow (NDJSON), fetch, cancel; stored and shareable."""

from __future__ import annotations

import threading
from typing import Annotated, Any

from fastapi import APIRouter, Path
from fastapi.responses import StreamingResponse

from ..designspace import STUDY_ID_PATTERN, StudyRunner, StudySpec
from ..errors import busy
from ..streaming import NDJSON, Slot, SlotStreamingResponse, line

MAX_STREAMS = 16  # open progress streams
StudyId = Annotated[str, Path(pattern=STUDY_ID_PATTERN, description="a study id from POST /api/studies")]


def router(runner: StudyRunner) -> APIRouter:
    r = APIRouter()
    streams = threading.BoundedSemaphore(MAX_STREAMS)

    @r.post("/api/studies")
    def start(spec: StudySpec) -> dict[str, Any]:
        """Start a grid or Monte Carlo study; the id is the hash of the spec (same spec, same id)."""
        return runner.start(spec)

    @r.get("/api/studies/{sid}")
    def get(sid: StudyId) -> dict[str, Any]:
        """The study's status and spec; its results once done, the finished part while running or cancelled."""
        return runner.get(sid)

    @r.get("/api/studies/{sid}/stream", response_class=StreamingResponse, responses={200: {"content": {NDJSON: {}}}})
    def stream(sid: StudyId) -> StreamingResponse:
        """NDJSON: progress with the metrics of each finished chunk, until done, cancelled or failed."""
        runner.status(sid)
        if not streams.acquire(blocking=False):
            raise busy("too many open study streams")
        slot = Slot(streams.release)

        def lines():
            try:
                for item in runner.follow(sid):
                    yield line(item)
            finally:
                slot.release()

        return SlotStreamingResponse(lines(), slot)

    @r.post("/api/studies/{sid}/cancel")
    def cancel(sid: StudyId) -> dict[str, Any]:
        return runner.cancel(sid)

    return r
