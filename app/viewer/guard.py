"""Limits of the 3D viewer's own port: viser's websocket server (loopback only), as flipflow runs it.
Browsers reach it through the main port (`app.viewer.bridge`), which connects here from loopback.
viser offers no hook for them: `app.viewer.viser_adapter` (the one module that reaches into viser's
internals) applies the guard's `handler` and `serve_options` to the server it starts.

The guard:
- answers only allowed Host names and the loopback names (400) and, for the websocket, only the
  viewer's own Origin (its page is served by viser; 403); no Origin (the bridge, a non-browser client) passes;
- with FLIPFLOW_API_TOKEN, needs `Authorization: Bearer` or the page key that GET /api/viewer puts in
  the websocket path of an authorised page (401);
- caps open sessions (FLIPFLOW_VIEWER_MAX_SESSIONS, 503) and each message (FLIPFLOW_VIEWER_MAX_MESSAGE_BYTES:
  a bigger one closes that socket with 1009);
- closes a socket whose message viser cannot decode with 1007 and one rate-limited log line (viser
  itself let the exception escape: a 13-line traceback per frame);
- gives viser's HTTP responses a CSP of their own: the hashes of viser's inline bootstrap script and
  of the client bundle it inserts (no other script runs), 'wasm-unsafe-eval' for its WebAssembly
  (the zstd decoder) and 'unsafe-eval' because the bundle's embind glue builds its WebAssembly call
  wrappers with `Function(...)` (`viewer_csp`, which the bridged pages carry too).
"""

from __future__ import annotations

import base64
import hashlib
import hmac
import http
import re
from functools import cache
from typing import Any, Callable

import zstandard

from ..api.security import bearer_matches, events, host_of
from ..api.settings import LOOPBACK
from .pacing import pacing_source
from .viser_adapter import CLIENT_INDEX
BASE88 = "!#$%()*+,-./0123456789:;=?@ABCDEFGHIJKLMNOPQRSTUVWXYZ[\\]^_abcdefghijklmnopqrstuvwxyz{|}~"
KEY_LENGTH = 32


def base88_decode(text: str) -> bytes:
    """The decoder of viser's bootstrap script: 5 characters -> 4 bytes, a tail of r characters -> r-1 bytes."""
    digit = {c: i for i, c in enumerate(BASE88)}
    out = bytearray()
    full = len(text) - len(text) % 5
    for i in range(0, full, 5):
        v = 0
        for c in text[i:i + 5]:
            v = v * 88 + digit[c]
        out += (v & 0xFFFFFFFF).to_bytes(4, "big")
    tail = text[full:]
    if tail:
        v = 0
        for c in tail:
            v = v * 88 + digit[c]
        out += (v % 256 ** (len(tail) - 1)).to_bytes(len(tail) - 1, "big")
    return bytes(out)


def client_script_hashes(index_html: str) -> list[str]:
    """CSP sources of viser's client: its inline bootstrap script, and the module script that script
    inserts (the bundle in its data-p attribute: base-88, zstd, `data-ss` bytes of CSS first)."""
    match = re.search(r"<script([^>]*)>(.*?)</script>", index_html, re.S)
    if match is None:
        raise ValueError("viser's index.html has no inline script")
    attrs = dict(re.findall(r'data-(\w+)="([^"]*)"', match.group(1)))
    sources = [match.group(2).encode()]
    if "p" in attrs:
        style, code = int(attrs["ss"]), int(attrs["cs"])
        bundle = zstandard.ZstdDecompressor().decompress(base88_decode(attrs["p"]), max_output_size=style + code)
        sources.append(bundle[style:style + code])
    return ["'sha256-" + base64.b64encode(hashlib.sha256(s).digest()).decode() + "'" for s in sources]


@cache
def client_script_sources() -> str:
    """The CSP script sources of the installed viser's client page (read once)."""
    return " ".join(client_script_hashes(CLIENT_INDEX.read_text(encoding="utf-8")))


def viewer_csp(connect: str = "", paced: bool = False) -> str:
    """The policy of viser's client page: its scripts' hashes, WebAssembly, `connect` (websocket origins
    beyond 'self'); only pages of its own origin may frame it. `paced`: the page carries the frame pacing
    script (`app.viewer.pacing`, the bridged page's)."""
    scripts = client_script_sources() + (f" {pacing_source()}" if paced else "")
    return (f"default-src 'self'; script-src {scripts} 'wasm-unsafe-eval' 'unsafe-eval'; "
            "style-src 'self' 'unsafe-inline'; img-src 'self' data: blob:; font-src 'self' data:; "
            f"connect-src 'self' data: blob:{connect}; worker-src 'self' blob:; frame-ancestors 'self'; "
            "object-src 'none'; base-uri 'self'; form-action 'none'")


def page_key(api_token: str, page_token: str) -> str:
    """The key that lets a page's websocket in when FLIPFLOW_API_TOKEN is set (HMAC of the page token)."""
    return hmac.new(api_token.encode(), page_token.encode(), hashlib.sha256).hexdigest()[:KEY_LENGTH]


PAGE_PATH = re.compile(rf"^/page/([A-Za-z0-9_-]{{8,64}})(?:/([0-9a-f]{{{KEY_LENGTH}}}))?/?(?:\?.*)?$")


class ViewerGuard:
    """The limits of one viewer port (see the module docstring)."""

    def __init__(self, hosts: list[str], page_origins: Callable[[], set[str]], max_message_bytes: int,
                 max_sessions: int, api_token: str | None):
        self.hosts, self.page_origins = {*hosts, *LOOPBACK}, page_origins
        self.max_message_bytes, self.max_sessions, self.api_token = max_message_bytes, max_sessions, api_token
        self.sessions = 0
        self.applied = False

    def csp(self) -> str:
        ws = "".join(f" {o.replace('http://', 'ws://', 1)}" for o in sorted(self.page_origins()) if "[" not in o)
        return viewer_csp(ws)

    def serve_options(self, kwargs: dict[str, Any]) -> dict[str, Any]:
        inner = kwargs.get("process_request")
        return {**kwargs, "max_size": self.max_message_bytes, "process_request": self.process_request(inner)}

    def refusal(self, request: Any) -> tuple[http.HTTPStatus, str] | None:
        host = request.headers.get("Host")
        if host is not None and "*" not in self.hosts and host_of(host) not in self.hosts:
            return http.HTTPStatus.BAD_REQUEST, "this host name is not served here (FLIPFLOW_ALLOWED_HOSTS)"
        if (request.headers.get("Upgrade") or "").lower() != "websocket":
            return None
        origin = request.headers.get("Origin")
        if origin is not None and origin not in self.page_origins():
            return http.HTTPStatus.FORBIDDEN, "websocket from another origin refused"
        if self.api_token and not self._authorised(request):
            return http.HTTPStatus.UNAUTHORIZED, "this viewer needs the page key or Authorization: Bearer"
        if self.sessions >= self.max_sessions:
            return http.HTTPStatus.SERVICE_UNAVAILABLE, "too many viewer sessions (FLIPFLOW_VIEWER_MAX_SESSIONS)"
        return None

    def _authorised(self, request: Any) -> bool:
        if bearer_matches(request.headers.get("Authorization"), self.api_token):
            return True
        m = PAGE_PATH.match(request.path)
        return bool(m and m.group(2) and hmac.compare_digest(m.group(2), page_key(self.api_token, m.group(1))))

    def process_request(self, inner: Callable | None) -> Callable:
        def guarded(connection: Any, request: Any) -> Any:
            refused = self.refusal(request)
            if refused is not None:
                events.event(f"viewer-{refused[0].value}", f"viewer refused: {refused[1]}")
                return connection.respond(refused[0], refused[1] + "\n")
            if (request.headers.get("Upgrade") or "").lower() == "websocket" or inner is None:
                return None
            response = inner(connection, request)
            if response is not None:
                response.headers["Content-Security-Policy"] = self.csp()
                response.headers["X-Content-Type-Options"] = "nosniff"
                response.headers["Referrer-Policy"] = "same-origin"
            return response

        return guarded

    def handler(self, inner: Callable) -> Callable:
        async def guarded(connection: Any) -> None:
            self.sessions += 1
            try:
                await inner(connection)
            except Exception as exc:  # viser could not decode a message: close this socket, one log line
                events.event("viewer-frame", f"viewer closed websockets after an undecodable message "
                                             f"({type(exc).__name__})")
                await connection.close(1007, "malformed message")
            finally:
                self.sessions -= 1

        return guarded
