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
  closed at once, before it costs a request task;
- per-client cap (FLIPFLOW_MAX_CONNECTIONS_PER_CLIENT): one address (not a trusted proxy of
  FLIPFLOW_FORWARDED_ALLOW_IPS) holding that many connections gets, on up to `HEALTH_ONLY_EXTRA` more,
  only `GET /healthz` (anything else: 503 and closed; their heads must arrive within
  `HEALTH_ONLY_HEAD_S`); beyond those its connections are shed like the global cap's.

Body read deadlines are an ASGI layer (`app.api.security.BodyGuard`). When accept() hits the descriptor
limit (EMFILE/ENFILE), asyncio pauses accepting for a second and retries; the loop's exception
handler here logs that once per interval. (The loop is asyncio's own: uvloop drops such
connections silently, leaving nothing to log.) Every refusal, shed connection and timeout is logged via
`app.api.security.events`: at most one line per kind and FLIPFLOW_LOG_INTERVAL_S, with its count.
"""

from __future__ import annotations

import asyncio
import errno
import logging
import resource
from typing import Any

import uvicorn
from uvicorn.protocols.http.auto import AutoHTTPProtocol

from ..api.security import events, route_path, trusted_proxy
from ..api.settings import Settings

SHED_BODY = b"too many open connections"
SHED_RESPONSE = (b"HTTP/1.1 503 Service Unavailable\r\nRetry-After: 1\r\nContent-Type: text/plain\r\n"
                 b"Content-Length: %d\r\nConnection: close\r\n\r\n%s" % (len(SHED_BODY), SHED_BODY))
HEAD_TIMEOUT_RESPONSE = b"HTTP/1.1 408 Request Timeout\r\nContent-Length: 0\r\nConnection: close\r\n\r\n"
DESCRIPTOR_ERRNOS = (errno.EMFILE, errno.ENFILE)
HEALTH_ONLY_EXTRA = 8  # connections of a client at its cap that may still ask /healthz
HEALTH_ONLY_HEAD_S = 2.0  # ... and the deadline of their request heads
PEER_LIMIT_BODY = b"too many open connections from this client (FLIPFLOW_MAX_CONNECTIONS_PER_CLIENT)"


class Limits:
    """The limits a protocol instance applies, and the open connections per client (one object per server)."""

    def __init__(self, settings: Settings):
        self.header_timeout_s = settings.header_timeout_s
        self.send_timeout_s = settings.send_timeout_s
        self.max_connections = settings.max_connections
        self.per_client = settings.max_connections_per_client
        self.is_proxy = trusted_proxy(settings.forwarded_allow_ips)
        self.open: dict[str, int] = {}  # counted connections per client address
        self.health_only: dict[str, int] = {}  # connections beyond a client's cap, per address

    def admit(self, peer: str | None) -> str:
        """'free' (a trusted proxy), 'counted', 'health-only' or 'shed' for a new connection from `peer`
        (counted in its table)."""
        if peer is None or self.is_proxy(peer):
            return "free"
        if self.open.get(peer, 0) < self.per_client:
            self.open[peer] = self.open.get(peer, 0) + 1
            return "counted"
        if self.health_only.get(peer, 0) < HEALTH_ONLY_EXTRA:
            self.health_only[peer] = self.health_only.get(peer, 0) + 1
            return "health-only"
        return "shed"

    def release(self, peer: str | None, admitted: str) -> None:
        table = {"counted": self.open, "health-only": self.health_only}.get(admitted)
        if table is not None and peer is not None:
            table[peer] -= 1
            if not table[peer]:
                del table[peer]


def health_only(app: Any) -> Any:
    """The ASGI app for a connection beyond its client's cap: /healthz, else 503 and close."""
    async def asgi(scope: dict, receive: Any, send: Any) -> None:
        if scope["type"] == "http" and route_path(scope) == "/healthz":
            return await app(scope, receive, send)
        events.event("peer-limit", "refused requests of clients at FLIPFLOW_MAX_CONNECTIONS_PER_CLIENT")
        await send({"type": "http.response.start", "status": 503, "headers": [
            (b"content-type", b"text/plain"), (b"retry-after", b"1"), (b"connection", b"close"),
            (b"content-length", str(len(PEER_LIMIT_BODY)).encode())]})
        await send({"type": "http.response.body", "body": PEER_LIMIT_BODY})
    return asgi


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
            peer = transport.get_extra_info("peername")
            self._peer = peer[0] if isinstance(peer, tuple) else None
            self._admitted = "none"
            if len(self.connections) > self.guard.max_connections:
                events.event("shed", f"shed connections beyond FLIPFLOW_MAX_CONNECTIONS={self.guard.max_connections}")
                return self._shed(SHED_RESPONSE)
            self._admitted = self.guard.admit(self._peer)
            if self._admitted == "shed":
                events.event("peer-shed", "shed connections of clients beyond FLIPFLOW_MAX_CONNECTIONS_PER_CLIENT="
                                          f"{self.guard.per_client}")
                return self._shed(SHED_RESPONSE)
            if self._admitted == "health-only":
                self.app = health_only(self.app)
            self._arm_head_timer()

        def _shed(self, response: bytes) -> None:
            self.transport.write(response)
            self.transport.close()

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
            self.guard.release(self._peer, self._admitted)
            self._admitted = "none"
            super().connection_lost(exc)

        def handle_websocket_upgrade(self, *args: Any) -> None:
            """The websocket protocol takes the transport over: it releases this connection's count."""
            super().handle_websocket_upgrade(*args)
            ws = self.transport.get_protocol()
            if ws is self or self._admitted == "none":
                return
            guard, peer, admitted, lost = self.guard, self._peer, self._admitted, ws.connection_lost
            self._admitted = "none"

            def connection_lost(exc: Exception | None) -> None:
                guard.release(peer, admitted)
                lost(exc)
            ws.connection_lost = connection_lost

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
            deadline = HEALTH_ONLY_HEAD_S if self._admitted == "health-only" else self.guard.header_timeout_s
            self._head_timer = self.loop.call_later(min(deadline, self.guard.header_timeout_s), self._head_late)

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
                          proxy_headers=bool(settings.forwarded_allow_ips.strip()),
                          forwarded_allow_ips=settings.forwarded_allow_ips or None,
                          timeout_keep_alive=settings.keep_alive_s, backlog=min(2048, settings.max_connections * 2),
                          ws_max_size=settings.viewer_max_message_bytes,
                          ws_per_message_deflate=False)  # 30 frames/s of binary scene data: compression costs CPU


def run(app: Any, settings: Settings) -> None:
    """Serve `app` on settings.host:settings.port until interrupted (the `flipflow serve` command)."""
    configure_logging()
    events.interval_s = settings.log_interval_s
    check_descriptor_limit(settings)
    GuardedServer(uvicorn_config(app, settings)).run()
