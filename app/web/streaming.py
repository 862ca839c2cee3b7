"""NDJSON streaming in one place: a held slot of a limited resource, released exactly once."""

from __future__ import annotations

import asyncio
import json
import math
import time
from typing import Any, Callable, Iterator

from fastapi.responses import StreamingResponse

from ..api.limits import CLIENT, SharedLimit, Slot  # noqa: F401 (streams hold slots; the names stay importable here)

NDJSON = "application/x-ndjson"
STREAM_TIMEOUT_S = 120.0  # a stream that computes longer than this stops with an error line
# nginx (and proxies that follow it) pass a response with this header on as it comes, unbuffered
UNBUFFERED = {"x-accel-buffering": "no", "cache-control": "no-store"}


class SlotStreamingResponse(StreamingResponse):
    """A stream that gives its slot back when the response ends, also on a client disconnect
    (the body generator itself may only be closed later by the garbage collector)."""

    def __init__(self, content: Any, slot: Slot, **kw: Any):
        super().__init__(content, media_type=NDJSON, headers=UNBUFFERED, **kw)
        self.slot = slot

    async def __call__(self, scope: Any, receive: Any, send: Any) -> None:
        try:
            await super().__call__(scope, receive, send)
        finally:
            self.slot.release()


BODY_CHUNK_BYTES = 64 * 1024


def large_json_response(body: bytes) -> StreamingResponse:
    """A large JSON body sent in BODY_CHUNK_BYTES pieces (views of `body`, never copies), each awaited as
    the client takes it, with a turn of the event loop after each: a write of many MB makes asyncio move
    the unsent rest of its buffer after every partial send, and pieces sent back to back while the
    socket takes them keep every other request (`/healthz`) waiting until the burst ends."""
    view = memoryview(body)

    async def pieces() -> Any:
        for i in range(0, len(body), BODY_CHUNK_BYTES):
            yield view[i:i + BODY_CHUNK_BYTES]
            await asyncio.sleep(0)

    return StreamingResponse(pieces(), media_type="application/json", headers={"content-length": str(len(body))})


def line(obj: dict[str, Any]) -> bytes:
    """One NDJSON line; a non-finite number is written as null (a stream never dies of one)."""
    try:
        text = json.dumps(obj, allow_nan=False)
    except ValueError:
        text = json.dumps(finite_or_null(obj), allow_nan=False)
    return (text + "\n").encode()


def finite_or_null(obj: Any) -> Any:
    """`obj` with every non-finite float replaced by None (dicts, lists and tuples followed)."""
    if isinstance(obj, float):
        return obj if math.isfinite(obj) else None
    if isinstance(obj, dict):
        return {k: finite_or_null(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [finite_or_null(v) for v in obj]
    return obj


def ndjson_stream(first: dict[str, Any], rest: Iterator[dict[str, Any]], slot: Slot,
                  errors: tuple[type[BaseException], ...], timeout_s: float = STREAM_TIMEOUT_S) -> StreamingResponse:
    """Stream `first` (already computed, so errors before it are proper 4xx) then `rest`, line by line.

    The computation advances only as the client reads, so a client that disconnects stops it; a model
    error or the time limit ends the stream with an {"error"} line."""

    def lines() -> Iterator[bytes]:
        deadline = time.monotonic() + timeout_s
        try:
            yield line(first)
            for item in rest:
                yield line(item)
                if time.monotonic() > deadline:
                    yield line({"error": f"stopped after {timeout_s:g} s"})
                    return
        except errors as exc:
            yield line({"error": str(exc)})
        finally:
            slot.release()

    return SlotStreamingResponse(lines(), slot)


class FollowStreams:
    """Progress streams that follow a background run (studies, calibrations): at most `n` open at once and
    `share` (n/4) of one client, each one's place given back when it ends or its client goes; more answer
    503 with Retry-After."""

    def __init__(self, n: int, what: str, share: int | None = None):
        self.limit, self.what = SharedLimit(n, share if share is not None else max(1, n // 4)), what

    def open(self, items: Iterator[dict[str, Any]], busy: Callable[[str], Exception]) -> StreamingResponse:
        refused, release = self.limit.acquire()
        if refused is not None:
            raise busy(f"too many open {self.what} streams: {refused}")
        slot = Slot(release)

        def lines() -> Iterator[bytes]:
            try:
                for item in items:
                    yield line(item)
            finally:
                slot.release()

        return SlotStreamingResponse(lines(), slot)
