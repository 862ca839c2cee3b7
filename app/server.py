"""How `flipflow serve` runs uvicorn: read and write deadlines, a connection cap, rate-limited logging.

uvicorn has a keep-alive timeout (`timeout_keep_alive`, FLIPFLOW_KEEP_ALIVE_S) but no deadline for
reading a request head, none for a client that stops reading, and its `limit_concurrency` answers
only once the head has arrived (and logs every refusal). flipflow therefore runs uvicorn with a
subclassed HTTP protocol (`guarded_protocol`: uvicorn's httptools protocol, or h11 without httptools,
the same choice as uvicorn's "auto") that puts timers on the asyncio transport:

- head deadline (FLIPFLOW_HEADER_TIMEOUT_S): from a connection's opening, and from the first byte of
  each further request on it, until the request head is parsed; a trickled head is answered 408 and
  closed (a connection that sent nothing, such as a browser's preconnect, is closed silently);
- write deadline (FLIPFLOW_SEND_TIMEOUT_S): when the transport's buffer is full (`pause_writing`) and
  does not drain within the deadline, the connection is aborted: the app sees a disconnect, so a
  stream stops computing and gives its gate slot back;
- connection cap (FLIPFLOW_MAX_CONNECTIONS): a connection beyond it gets `503` + Retry-After and is
  closed at once, before it costs a request task.

Body read deadlines are an ASGI layer (`app.security.BodyGuard`). When accept() hits the descriptor
limit (EMFILE/ENFILE), asyncio pauses accepting for a second and retries; the loop's exception
handler here logs that once per interval. (The loop is asyncio's own: uvloop drops such
connections silently, leaving nothing to log.) Every refusal, shed connection and timeout is logged via
`app.security.events`: at most one line per kind and FLIPFLOW_LOG_INTERVAL_S, with its count.
"""

from __future__ import annotations

import asyncio
import errno
import logging
import resource
from typing import Any

import uvicorn
from uvicorn.protocols.http.auto import AutoHTTPProtocol

from .security import events
from .settings import Settings

SHED_BODY = b"too many open connections"
SHED_RESPONSE = (b"HTTP/1.1 503 Service Unavailable\r\nRetry-After: 1\r\nContent-Type: text/plain\r\n"
                 b"Content-Length: %d\r\nConnection: close\r\n\r\n%s" % (len(SHED_BODY), SHED_BODY))
HEAD_TIMEOUT_RESPONSE = b"HTTP/1.1 408 Request Timeout\r\nContent-Length: 0\r\nConnection: close\r\n\r\n"
DESCRIPTOR_ERRNOS = (errno.EMFILE, errno.ENFILE)


class Limits:
    """The limits a protocol instance applies (one object per server)."""

    def __init__(self, settings: Settings):
        self.header_timeout_s = settings.header_timeout_s
        self.send_timeout_s = settings.send_timeout_s
        self.max_connections = settings.max_connections


def guarded_protocol(base: type = AutoHTTPProtocol, limits: Limits | None = None) -> type:
    """A subclass of uvicorn's HTTP protocol `base` with the head deadline, the write deadline and the
    connection cap of `limits` (see the module docstring)."""

    class GuardedHTTPProtocol(base):  # type: ignore[misc, valid-type]
        guard = limits

        def connection_made(self, transport: Any) -> None:
            super().connection_made(transport)
            self._head_timer: asyncio.TimerHandle | None = None
            self._write_timer: asyncio.TimerHandle | None = None
            self._got_bytes = False
            if len(self.connections) > self.guard.max_connections:
                events.event("shed", f"shed connections beyond FLIPFLOW_MAX_CONNECTIONS={self.guard.max_connections}")
                transport.write(SHED_RESPONSE)
                transport.close()
                return
            self._arm_head_timer()

        def data_received(self, data: bytes) -> None:
            self._got_bytes = True
            if self._head_timer is None and self._awaiting_head():
                self._arm_head_timer()
            super().data_received(data)
            if self._head_timer is not None and not self._awaiting_head():
                self._head_timer.cancel()
                self._head_timer = None

        def connection_lost(self, exc: Exception | None) -> None:
            for timer in (self._head_timer, self._write_timer):
                if timer is not None:
                    timer.cancel()
            self._head_timer = self._write_timer = None
            super().connection_lost(exc)

        def pause_writing(self) -> None:
            super().pause_writing()
            if self._write_timer is None:
                self._write_timer = self.loop.call_later(self.guard.send_timeout_s, self._write_stalled)

        def resume_writing(self) -> None:
            super().resume_writing()
            if self._write_timer is not None:
                self._write_timer.cancel()
                self._write_timer = None

        def _awaiting_head(self) -> bool:
            return self.cycle is None or self.cycle.response_complete

        def _arm_head_timer(self) -> None:
            self._head_timer = self.loop.call_later(self.guard.header_timeout_s, self._head_late)

        def _head_late(self) -> None:
            self._head_timer = None
            if not self._awaiting_head() or self.transport.is_closing() or self.transport.get_protocol() is not self:
                return  # the head arrived, the connection is closing, or it became a websocket
            if self._got_bytes:
                events.event("head-timeout", "closed connections whose request head did not arrive within "
                                             f"FLIPFLOW_HEADER_TIMEOUT_S={self.guard.header_timeout_s:g}")
                self.transport.write(HEAD_TIMEOUT_RESPONSE)
            self.transport.close()

        def _write_stalled(self) -> None:
            self._write_timer = None
            events.event("send-timeout", "dropped clients that stopped reading for "
                                         f"FLIPFLOW_SEND_TIMEOUT_S={self.guard.send_timeout_s:g}")
            self.transport.abort()

    return GuardedHTTPProtocol


def loop_exception_handler(loop: asyncio.AbstractEventLoop, context: dict[str, Any]) -> None:
    """Descriptor exhaustion in accept() logged once per interval; everything else as asyncio does."""
    exc = context.get("exception")
    if isinstance(exc, OSError) and exc.errno in DESCRIPTOR_ERRNOS:
        events.event("descriptors", f"out of file descriptors ({errno.errorcode[exc.errno]}): new connections "
                                    "wait; lower FLIPFLOW_MAX_CONNECTIONS or raise the limit (ulimit -n)")
        return
    loop.default_exception_handler(context)


class GuardedServer(uvicorn.Server):
    """uvicorn's server with the descriptor-limit handler installed on its loop."""

    async def serve(self, sockets: Any = None) -> None:
        asyncio.get_running_loop().set_exception_handler(loop_exception_handler)
        await super().serve(sockets)


def configure_logging() -> None:
    """flipflow's own log lines (refusals, errors) go to stderr next to uvicorn's."""
    logger = logging.getLogger("flipflow")
    if not logger.handlers:
        handler = logging.StreamHandler()
        handler.setFormatter(logging.Formatter("%(levelname)s:     %(name)s: %(message)s"))
        logger.addHandler(handler)
        logger.setLevel(logging.INFO)
        logger.propagate = False


def check_descriptor_limit(settings: Settings) -> None:
    soft, _ = resource.getrlimit(resource.RLIMIT_NOFILE)
    need = settings.max_connections + settings.viewer_max_sessions + 64
    if soft != resource.RLIM_INFINITY and soft < need:
        logging.getLogger("flipflow").warning(
            "the descriptor limit (%d) is below FLIPFLOW_MAX_CONNECTIONS + FLIPFLOW_VIEWER_MAX_SESSIONS + 64 = %d",
            soft, need)


def uvicorn_config(app: Any, settings: Settings) -> uvicorn.Config:
    """How flipflow runs uvicorn: the guarded HTTP protocol, the path prefix a proxy strips (root_path:
    uvicorn puts it in front of every request path, Starlette routes below it and FastAPI names it in
    openapi.json), and the 3D viewer's websocket limit (its messages are capped like on viser's own port)."""
    return uvicorn.Config(app, host=settings.host, port=settings.port, log_level="info", loop="asyncio",
                          http=guarded_protocol(AutoHTTPProtocol, Limits(settings)), root_path=settings.root_path,
                          timeout_keep_alive=settings.keep_alive_s, backlog=min(2048, settings.max_connections * 2),
                          ws_max_size=settings.viewer_max_message_bytes,
                          ws_per_message_deflate=False)  # 30 frames/s of binary scene data: compression costs CPU


def run(app: Any, settings: Settings) -> None:
    """Serve `app` on settings.host:settings.port until interrupted (the `flipflow serve` command)."""
    configure_logging()
    events.interval_s = settings.log_interval_s
    check_descriptor_limit(settings)
    GuardedServer(uvicorn_config(app, settings)).run()
