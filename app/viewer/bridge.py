"""The 3D viewer through the main port: viser's client page, and a websocket bridge to viser's own
server on loopback.

viser's client connects to the websocket at its own page's URL (without query and trailing slash)
unless the page names another one in `?websocket=`. The dashboard therefore frames
`viewer/page/<token>[/<key>]` relative to its own base: that page is viser's client file (served here
with the viewer's CSP: `client_page`), and its websocket is the same path, so an http page opens ws://,
an https page wss://, under whatever path prefix the page was served.

`bridge` serves that websocket:
- a browser Origin other than the page's own (scheme://Host) is refused (403);
- one client (its address, or X-Forwarded-For from a proxy in FLIPFLOW_FORWARDED_ALLOW_IPS) holds at
  most FLIPFLOW_VIEWER_SESSIONS_PER_CLIENT of the FLIPFLOW_VIEWER_MAX_SESSIONS viewer sessions (503
  beyond). The share is counted here because viser's server sees every bridged page as one loopback
  client; its own cap (`app.viewer.guard`) still bounds all sessions, the local ones on its port too;
- it opens `/page/<token>[/<key>]` on viser's server (127.0.0.1) with the page's subprotocols and its
  Authorization header, so the limits of `app.viewer.guard` apply there exactly as on viser's own
  port: the page key or API token (401), the session cap (503); such a refusal reaches the browser
  as the same HTTP status;
- then it accepts with the subprotocol viser chose and copies messages both ways (binary as binary,
  text as text). A page's message above FLIPFLOW_VIEWER_MAX_MESSAGE_BYTES closes its socket with 1009
  (uvicorn's ws_max_size is set to the same limit, `app.web.server`); when one side closes, the other is
  closed with its close code.
"""

from __future__ import annotations

import asyncio
import gzip
from functools import cache
from typing import Any

from starlette.responses import PlainTextResponse, Response
from starlette.websockets import WebSocket, WebSocketDisconnect
from websockets.asyncio.client import ClientConnection, connect
from websockets.exceptions import ConnectionClosed, InvalidHandshake, InvalidStatus
from websockets.typing import Subprotocol

from ..api.limits import SharedLimit
from ..api.security import client_key, events, same_origin
from .guard import CLIENT_INDEX, PAGE_PATH, viewer_csp
from .pacing import with_pacing

OPEN_TIMEOUT_S = 10.0
UNSENDABLE_CLOSE_CODES = {1005, 1006, 1015}  # reported by a websocket library, never sent in a close frame


@cache
def _client_bytes(compressed: bool) -> bytes:
    raw = with_pacing(CLIENT_INDEX.read_bytes())
    return gzip.compress(raw) if compressed else raw


def client_page(accept_encoding: str) -> Response:
    """viser's client page (its single file, as viser serves it, with the frame pacing of
    `app.viewer.pacing` first) with the viewer's own CSP."""
    compressed = "gzip" in accept_encoding
    headers = {"Content-Security-Policy": viewer_csp(paced=True), "Vary": "Accept-Encoding",
               "Cache-Control": "no-cache"}
    if compressed:
        headers["Content-Encoding"] = "gzip"
    return Response(_client_bytes(compressed), media_type="text/html; charset=utf-8", headers=headers)


def viser_path(token: str | None = None, key: str | None = None) -> str | None:
    """The websocket path on viser's server for a page token (and page key); None if they are malformed."""
    if token is None:
        return "/"
    path = f"/page/{token}" + (f"/{key}" if key is not None else "")
    return path if PAGE_PATH.match(path) else None


async def deny(websocket: WebSocket, status: int, message: str) -> None:
    """Refuse the handshake with an HTTP status (the ASGI denial response; a server without it: a close
    code, 1013 "try again later" for 503, else 1008 "policy")."""
    if "websocket.http.response" in websocket.scope.get("extensions", {}):
        return await websocket.send_denial_response(PlainTextResponse(message + "\n", status_code=status))
    await websocket.close(1013 if status == 503 else 1008, message[:120])


async def refuse(websocket: WebSocket, status: int, message: str) -> None:
    events.event(f"viewer-{status}", f"viewer refused: {message}")
    await deny(websocket, status, message)


async def bridge(websocket: WebSocket, socket_url: str, max_message_bytes: int, shares: SharedLimit) -> None:
    """Serve a page's websocket by relaying it to viser's websocket at `socket_url`, holding one of the
    client's `shares` of the viewer sessions meanwhile (module docstring)."""
    headers = websocket.headers
    if not same_origin(headers.get("origin"), headers.get("host")):
        return await refuse(websocket, 403, "websocket from another origin refused")
    refused, release = shares.acquire(client_key(websocket.scope))
    if refused is not None:
        return await refuse(websocket, 503, f"too many viewer sessions: {refused} "
                                            "(FLIPFLOW_VIEWER_SESSIONS_PER_CLIENT, FLIPFLOW_VIEWER_MAX_SESSIONS)")
    try:
        await _open_and_relay(websocket, socket_url, max_message_bytes)
    finally:
        release()


async def _open_and_relay(websocket: WebSocket, socket_url: str, max_message_bytes: int) -> None:
    headers = websocket.headers
    forwarded = {"Authorization": headers["authorization"]} if "authorization" in headers else None
    offered = [Subprotocol(p) for p in websocket.scope.get("subprotocols", [])]
    try:
        inner = await connect(socket_url, subprotocols=offered or None, additional_headers=forwarded,
                              max_size=None, compression=None, open_timeout=OPEN_TIMEOUT_S, proxy=None)
    except InvalidStatus as exc:
        reason = exc.response.body.decode("utf-8", "replace").strip() if exc.response.body else ""
        return await deny(websocket, exc.response.status_code, reason)  # viser's guard logged it
    except (OSError, TimeoutError, InvalidHandshake):
        return await refuse(websocket, 503, "the 3D viewer is not running")
    async with inner:
        await websocket.accept(subprotocol=inner.subprotocol)
        await _relay(websocket, inner, max_message_bytes)


async def _relay(websocket: WebSocket, inner: ClientConnection, max_message_bytes: int) -> None:
    tasks = [asyncio.create_task(_to_viser(websocket, inner, max_message_bytes)),
             asyncio.create_task(_to_page(websocket, inner))]
    _, pending = await asyncio.wait(tasks, return_when=asyncio.FIRST_COMPLETED)
    for task in pending:
        task.cancel()
    await asyncio.gather(*tasks, return_exceptions=True)


async def _to_viser(websocket: WebSocket, inner: ClientConnection, max_message_bytes: int) -> None:
    """The page's messages to viser, until the page leaves or sends one above the limit."""
    while True:
        message = await websocket.receive()
        if message["type"] == "websocket.disconnect":
            return
        data: Any = message.get("bytes")
        if data is None:
            data = message.get("text")
        if data is None:
            continue
        if len(data if isinstance(data, bytes) else data.encode()) > max_message_bytes:
            events.event("viewer-1009", "viewer closed websockets whose message exceeded "
                                        "FLIPFLOW_VIEWER_MAX_MESSAGE_BYTES")
            await _close(websocket, 1009, "message too big")
            return
        try:
            await inner.send(data)
        except ConnectionClosed:
            return


async def _to_page(websocket: WebSocket, inner: ClientConnection) -> None:
    """viser's messages to the page; when viser closes, the page's socket is closed with its code."""
    try:
        async for data in inner:
            if isinstance(data, bytes):
                await websocket.send_bytes(data)
            else:
                await websocket.send_text(data)
    except ConnectionClosed:
        pass
    except (WebSocketDisconnect, OSError):
        return  # the page has gone
    code = inner.close_code if inner.close_code not in (None, *UNSENDABLE_CLOSE_CODES) else 1011
    await _close(websocket, code, inner.close_reason or "")


async def _close(websocket: WebSocket, code: int, reason: str) -> None:
    try:
        await websocket.close(code, reason)
    except (RuntimeError, OSError):
        pass  # already closed by the page
