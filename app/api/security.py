"""Admission and security layers of the HTTP app (ASGI middlewares), installed by `install()`.

From the outside in:

- `SecurityHeaders`: every response, also the refusals written by the layers below (400, 401, 403,
  408, 413, 415, 503), carries the CSP and the other security headers, unless the response has a
  policy of its own (the 3D viewer's pages, `app.viewer.bridge`). The dashboard's CSP names 'self'
  only: the 3D viewer and its websocket are reached through this port too.
- `HostGuard`: the Host header must name an allowed host (FLIPFLOW_ALLOWED_HOSTS), else 400: a page
  that reaches the server through DNS rebinding sends its own name.
- `PostGuard`: state-changing requests (every method but GET/HEAD/OPTIONS): an Origin other than the
  request's own Host (host and port; `same_origin`) or a
  cross-site fetch is refused (403); with FLIPFLOW_API_TOKEN the request needs `Authorization: Bearer`
  (401); with FLIPFLOW_READ_ONLY every route that starts or stores a job answers 403 (previews
  stay open: `read_only_refuses`); and the request must carry a JSON
  content type or the header `X-Flipflow: 1` (415), which a cross-site simple request cannot.
- `BodyGuard`: the request body is read before the app runs, with a size cap (413) and a deadline
  per receive and for the whole body (408).
- `CpuGate`: CPU-bound routes compute at most n at once with a bounded queue, the rest answer 503 with
  Retry-After; waiting requests hold no worker thread, so /healthz, /metrics and files keep answering.

The layers match request paths below the path prefix (`route_path`: FLIPFLOW_ROOT_PATH, which uvicorn
puts in front of every path). Refusals and timeouts are logged through `events`, at most one line per kind and interval. The
deadlines below HTTP (request head, stalled writes, the connection cap) are in `app.web.server`.
"""

from __future__ import annotations

import asyncio
import hmac
import ipaddress
import json
import logging
import threading
import time
from typing import Any, Callable, Iterable

from flipflow.core.measurements import MAX_UPLOAD_BYTES
from flipflow.core.recording import API_BODY_BYTES

from .errors import error_body
from .limits import CLIENT
from .settings import Settings

log = logging.getLogger("flipflow.limits")

SAFE_METHODS = frozenset({"GET", "HEAD", "OPTIONS"})
STATE_CHANGING_METHODS = frozenset({"POST", "PUT", "PATCH", "DELETE"})
DEFAULT_PORTS = {"http": ":80", "https": ":443"}
CSRF_HEADER = "x-flipflow"  # the dashboard sends `X-Flipflow: 1` with every request
# FLIPFLOW_READ_ONLY: POSTs below these prefixes start or store a job and are refused, except previews
READ_ONLY_REFUSED = ("/api/scenarios", "/api/studies", "/api/calibrations", "/api/measurements")
READ_ONLY_ALLOWED_SUFFIX = "/preview"  # a preview parses and shows, and stores nothing
CPU_BOUND_PATHS = frozenset({"/api/solve", "/api/window", "/api/runup", "/api/viewer/scene"})


class RateLimitedLog:
    """Counts events per kind and logs at most one line per kind and interval (with the count since
    the previous line), so that a flood of refusals costs a few log lines, not one per event."""

    def __init__(self, logger: logging.Logger, interval_s: float = 10.0):
        self.logger, self.interval_s = logger, interval_s
        self._lock = threading.Lock()
        self._count: dict[str, int] = {}
        self._last: dict[str, float] = {}

    def event(self, kind: str, message: str) -> None:
        now = time.monotonic()
        with self._lock:
            n = self._count.get(kind, 0) + 1
            if now - self._last.get(kind, -1e18) < self.interval_s:
                self._count[kind] = n
                return
            self._count[kind], self._last[kind] = 0, now
        self.logger.warning("%s (%d in the last %g s)", message, n, self.interval_s)


events = RateLimitedLog(log)


def bearer_matches(authorization: str | None, token: str | None) -> bool:
    """True when no token is configured or `authorization` is `Bearer <token>` (constant-time compare)."""
    if not token:
        return True
    scheme, _, given = (authorization or "").partition(" ")
    return scheme.lower() == "bearer" and hmac.compare_digest(given.strip().encode(), token.encode())


def host_of(value: str) -> str:
    """The host name of a Host header or an origin's authority, without port and brackets, lower case."""
    value = value.strip().lower()
    if value.startswith("["):
        return value[1:].partition("]")[0]
    return value.rpartition(":")[0] if value.count(":") == 1 else value


def trusted_proxy(forwarded_allow_ips: str) -> Callable[[str], bool]:
    """Whether an address is one of FLIPFLOW_FORWARDED_ALLOW_IPS (IPs or networks, "*": any)."""
    entries = [e.strip() for e in forwarded_allow_ips.split(",") if e.strip()]
    if "*" in entries:
        return lambda address: True
    networks = [ipaddress.ip_network(e, strict=False) for e in entries]

    def trusted(address: str) -> bool:
        try:
            ip = ipaddress.ip_address(address)
        except ValueError:
            return False
        return any(ip in n for n in networks)
    return trusted


def client_key(scope: dict) -> str:
    """The client a request's shares are counted for: its address (from X-Forwarded-For only when it came
    through a proxy in FLIPFLOW_FORWARDED_ALLOW_IPS: uvicorn's proxy-headers layer puts it in the scope)."""
    client = scope.get("client")
    return client[0] if client else "local"


def same_origin(origin: str | None, host: str | None) -> bool:
    """No Origin (a non-browser client) passes; a browser's must be scheme://<the Host it asked>."""
    if origin is None:
        return True
    scheme, _, authority = origin.lower().partition("://")
    default = DEFAULT_PORTS.get(scheme)
    if default is None or not host:
        return False
    return authority.removesuffix(default) == host.lower().removesuffix(default)


def url_host(name: str) -> str:
    return f"[{name}]" if ":" in name else name


def origins(settings: Settings, port: int, scheme: str = "http") -> list[str]:
    """scheme://host:port for every allowed host name (a wildcard entry adds none)."""
    return [f"{scheme}://{url_host(h)}:{port}" for h in settings.host_names if h != "*"]


DASHBOARD_CSP = ("default-src 'self'; script-src 'self'; style-src 'self' 'unsafe-inline'; img-src 'self' data: blob:; "
                 "font-src 'self' data:; connect-src 'self'; frame-src 'self'; frame-ancestors 'self'; "
                 "object-src 'none'; base-uri 'self'; form-action 'self'")  # the 3D viewer is same-origin too


def route_path(scope: dict) -> str:
    """The request path below the path prefix (scope["root_path"], which the server puts in front of it)."""
    path, root = scope.get("path", ""), scope.get("root_path", "")
    if root and (path == root or path.startswith(root + "/")):
        return path[len(root):] or "/"
    return path


def security_headers(csp: str) -> dict[str, str]:
    return {"content-security-policy": csp, "x-content-type-options": "nosniff",
            "referrer-policy": "same-origin", "x-frame-options": "SAMEORIGIN"}


async def reply(send: Any, status: int, message: str, field: str, headers: dict[str, str] | None = None) -> None:
    """A JSON error reply {message, detail: [{field, reason}]} written straight to the ASGI `send`."""
    body = json.dumps(error_body(message, [{"field": field, "reason": message}])).encode()
    raw = [(b"content-type", b"application/json"), (b"content-length", str(len(body)).encode())]
    raw += [(k.lower().encode(), v.encode()) for k, v in (headers or {}).items()]
    await send({"type": "http.response.start", "status": status, "headers": raw})
    await send({"type": "http.response.body", "body": body})


def _header(scope: dict, name: bytes) -> str | None:
    for k, v in scope.get("headers") or ():
        if k == name:
            return v.decode("latin-1")
    return None


class SecurityHeaders:
    """Adds the security headers (CSP from the settings) to every response that lacks them."""

    def __init__(self, app: Any):
        self.app = app

    async def __call__(self, scope: dict, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        headers = security_headers(DASHBOARD_CSP)

        async def send_with_headers(message: dict) -> None:
            if message["type"] == "http.response.start":
                present = {k.lower() for k, _ in message.get("headers", ())}
                extra = [(k.encode(), v.encode()) for k, v in headers.items() if k.encode() not in present]
                message = {**message, "headers": list(message.get("headers", ())) + extra}
            await send(message)

        await self.app(scope, receive, send_with_headers)


class HostGuard:
    """Refuses requests whose Host header names no allowed host (400)."""

    def __init__(self, app: Any, settings: Settings):
        self.app, self.allowed = app, set(settings.host_names)

    async def __call__(self, scope: dict, receive: Any, send: Any) -> None:
        if scope["type"] not in ("http", "websocket"):
            return await self.app(scope, receive, send)
        host = _header(scope, b"host")
        if host is None or "*" in self.allowed or host_of(host) in self.allowed:
            return await self.app(scope, receive, send)
        events.event("host", "refused requests for a host that is not in FLIPFLOW_ALLOWED_HOSTS")
        if scope["type"] == "websocket":
            return await send({"type": "websocket.close", "code": 1008})
        await reply(send, 400, "this host name is not served here (FLIPFLOW_ALLOWED_HOSTS)", "Host",
                    {"connection": "close"})


class PostGuard:
    """State-changing requests: same origin, token, read-only mode and a non-simple request (see module doc)."""

    def __init__(self, app: Any, settings: Settings):
        self.app, self.settings, self.allowed = app, settings, set(settings.host_names)

    async def __call__(self, scope: dict, receive: Any, send: Any) -> None:
        if scope["type"] != "http" or scope["method"] not in STATE_CHANGING_METHODS:
            return await self.app(scope, receive, send)  # TRACE and other methods: the router's 405
        refusal = self.refusal(scope)
        if refusal is None:
            return await self.app(scope, receive, send)
        status, message, field = refusal
        events.event(f"post-{status}", f"refused state-changing requests: {message}")
        headers = {"www-authenticate": "Bearer"} if status == 401 else {}
        await reply(send, status, message, field, headers)

    def refusal(self, scope: dict) -> tuple[int, str, str] | None:
        if not same_origin(_header(scope, b"origin"), _header(scope, b"host")):
            return 403, "requests from another origin are refused (scheme://host:port must be this server's)", "Origin"
        if _header(scope, b"sec-fetch-site") == "cross-site":
            return 403, "cross-site requests are refused", "Origin"
        if not bearer_matches(_header(scope, b"authorization"), self.settings.api_token):
            return 401, "this server needs Authorization: Bearer <FLIPFLOW_API_TOKEN> for every POST", "Authorization"
        if self.settings.read_only and read_only_refuses(route_path(scope)):
            return 403, "this server is read-only (FLIPFLOW_READ_ONLY): nothing is stored or started", "path"
        media = (_header(scope, b"content-type") or "").partition(";")[0].strip().lower()
        if media != "application/json" and _header(scope, CSRF_HEADER.encode()) != "1":
            return 415, "send a JSON body (Content-Type: application/json) or the header X-Flipflow: 1", "Content-Type"
        return None


# bodies carrying a measurement file (its text JSON-escaped in the body); the recording upload route too
UPLOAD_PATHS = frozenset({"/api/calibrations", "/api/calibrations/preview", "/api/measurements",
                          "/api/measurements/preview"})
UPLOAD_OVERHEAD_BYTES = 64 * 1024  # the JSON around the file
PATH_BODY_LIMITS = {"/api/measurements": API_BODY_BYTES}  # routes with a body limit of their own
UPLOAD_ESCAPING = 2  # JSON escaping of newlines, quotes and backslashes doubles them at most


def upload_body_limit(max_upload_bytes: int) -> int:
    """The request-body limit of an upload route: the file JSON-escaped (every byte doubled at worst, for
    newlines, quotes and backslashes) plus the JSON around it; the file's own decoded size is checked by
    the route (`decode_upload`: 413/422 naming the limit), so a file below it is never refused here."""
    return UPLOAD_ESCAPING * max_upload_bytes + UPLOAD_OVERHEAD_BYTES


def read_only_refuses(path: str) -> bool:
    """Whether FLIPFLOW_READ_ONLY refuses a POST to `path` (below the path prefix): every route that starts
    or stores a job (`READ_ONLY_REFUSED`), except previews."""
    return path.startswith(READ_ONLY_REFUSED) and not path.endswith(READ_ONLY_ALLOWED_SUFFIX)


class BodyGuard:
    """Reads the request body before the app runs: at most `limit` bytes (`upload_limit` on the upload
    routes; 413 naming the limit), each receive within `receive_s` and the whole body within `total_s`
    (408); the app then gets the body in one piece."""

    def __init__(self, app: Any, limit: int, upload_limit: int, receive_s: float, total_s: float):
        self.app, self.limit, self.upload_limit = app, limit, upload_limit
        self.receive_s, self.total_s = receive_s, total_s

    async def __call__(self, scope: dict, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        path = route_path(scope)
        limit = PATH_BODY_LIMITS.get(path) or (self.upload_limit if path in UPLOAD_PATHS else self.limit)
        declared = _header(scope, b"content-length")
        if declared is not None and (not declared.isdigit() or int(declared) > limit):
            return await self._too_large(send, limit)
        chunks, seen = [], 0
        deadline = time.monotonic() + self.total_s
        while True:
            wait = min(self.receive_s, deadline - time.monotonic())
            try:
                message = await asyncio.wait_for(receive(), max(wait, 0.0))
            except asyncio.TimeoutError:
                events.event("body-timeout", "closed requests whose body did not arrive in time "
                                             "(FLIPFLOW_BODY_TIMEOUT_S, FLIPFLOW_BODY_TOTAL_TIMEOUT_S)")
                return await reply(send, 408, "the request body did not arrive in time", "body",
                                   {"connection": "close"})
            if message["type"] != "http.request":
                return  # the client went away before its body was complete
            chunks.append(message.get("body", b""))
            seen += len(chunks[-1])
            if seen > limit:
                return await self._too_large(send, limit)
            if not message.get("more_body", False):
                break
        pending = [{"type": "http.request", "body": b"".join(chunks), "more_body": False}]

        async def replay() -> dict:
            return pending.pop() if pending else await receive()

        await self.app(scope, replay, send)

    async def _too_large(self, send: Any, limit: int) -> None:
        what = ("measurement uploads (limits.api.upload_bytes)" if limit == self.upload_limit
                else "recordings (limits.api.recording_body_bytes)" if limit in PATH_BODY_LIMITS.values()
                else "requests (limits.api.body_bytes, FLIPFLOW_MAX_BODY_BYTES)")
        events.event("body-size", f"refused request bodies above the limit of {what}")
        await reply(send, 413, f"request body exceeds {limit} bytes, the limit of {what}", "body",
                    {"connection": "close"})


class CpuGate:
    """At most `n` requests to `paths` compute at once, `queue` more wait up to `wait_s`; the rest
    answer 503 with Retry-After. Apply: `app.add_middleware(CpuGate, n=..., queue=..., wait_s=..., paths=...)`.
    `computing` and `waiting` (gauges: set(value)) report the gate's occupancy."""

    def __init__(self, app: Any, n: int, queue: int, wait_s: float, paths: Iterable[str] = CPU_BOUND_PATHS,
                 computing: Any = None, waiting: Any = None):
        self.app, self.n, self.queue, self.wait_s, self.paths = app, n, queue, wait_s, frozenset(paths)
        self._sem: asyncio.Semaphore | None = None
        self.waiting = 0
        self.computing = 0
        self._gauges = (computing, waiting)

    def _report(self) -> None:
        for gauge, value in zip(self._gauges, (self.computing, self.waiting)):
            if gauge is not None:
                gauge.set(value)

    async def __call__(self, scope: dict, receive: Any, send: Any) -> None:
        if scope["type"] != "http" or scope["method"] != "POST" or route_path(scope) not in self.paths:
            return await self.app(scope, receive, send)
        if self._sem is None:
            self._sem = asyncio.Semaphore(self.n)
        if self._sem.locked() and self.waiting >= self.queue:
            return await self._busy(send)
        self.waiting += 1
        self._report()
        try:
            await asyncio.wait_for(self._sem.acquire(), self.wait_s)
        except asyncio.TimeoutError:
            return await self._busy(send)
        finally:
            self.waiting -= 1
            self._report()
        self.computing += 1
        self._report()
        try:
            await self.app(scope, receive, send)
        finally:
            self.computing -= 1
            self._sem.release()
            self._report()

    async def _busy(self, send: Any) -> None:
        events.event("cpu-busy", f"refused CPU-bound requests: {self.n} computing, {self.queue} waiting "
                                 "(FLIPFLOW_CPU_CONCURRENCY, FLIPFLOW_CPU_QUEUE)")
        await reply(send, 503, "the server is busy with other computations; retry shortly", "server",
                    {"retry-after": "2"})


class ClientContext:
    """Names the request's client (`client_key`) in `CLIENT` for the per-client shares of the gates."""

    def __init__(self, app: Any):
        self.app = app

    async def __call__(self, scope: dict, receive: Any, send: Any) -> None:
        token = CLIENT.set(client_key(scope))
        try:
            await self.app(scope, receive, send)
        finally:
            CLIENT.reset(token)


class UnexpectedErrors:
    """An error no handler took: 500 {message, detail} if nothing was sent yet, and one log line per
    interval (kind and message, no traceback; FLIPFLOW_LOG_INTERVAL_S), never re-raised to the server."""

    def __init__(self, app: Any):
        self.app = app

    async def __call__(self, scope: dict, receive: Any, send: Any) -> None:
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        started = False

        async def tracked(message: dict) -> None:
            nonlocal started
            started = started or message["type"] == "http.response.start"
            await send(message)

        try:
            await self.app(scope, receive, tracked)
        except Exception as exc:
            events.event(f"error-{type(exc).__name__}", f"unhandled {type(exc).__name__} on {scope.get('method')} "
                                                        f"{route_path(scope)}: {str(exc)[:200]}")
            if not started:
                await reply(send, 500, "internal error", "server")


def install(app: Any, settings: Settings, metrics: Any = None) -> None:
    """Add the layers to a Starlette/FastAPI app (call after its other add_middleware calls: these go outside).
    `metrics` (optional) receives the CPU gate's occupancy in its cpu_computing / cpu_waiting gauges."""
    events.interval_s = settings.log_interval_s
    app.add_middleware(UnexpectedErrors)  # innermost of these: below the gate, the headers and the metrics
    app.add_middleware(ClientContext)
    app.add_middleware(CpuGate, n=settings.cpu_concurrency, queue=settings.cpu_queue, wait_s=settings.cpu_wait_s,
                       computing=getattr(metrics, "cpu_computing", None), waiting=getattr(metrics, "cpu_waiting", None))
    app.add_middleware(BodyGuard, limit=settings.max_body_bytes, upload_limit=upload_body_limit(MAX_UPLOAD_BYTES),
                       receive_s=settings.body_timeout_s,
                       total_s=settings.body_total_timeout_s)
    app.add_middleware(PostGuard, settings=settings)
    app.add_middleware(HostGuard, settings=settings)
    app.add_middleware(SecurityHeaders)
