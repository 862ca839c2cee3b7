"""Everything flipflow does to viser beyond its public API, in one module (written against viser 1.1.1).

- **The guard on viser's websocket server.** viser starts its server with
  `websockets.asyncio.server.serve(handler, ..., max_size=50 MB, process_request=<its file server>)`
  and offers no hook for either. Its infra module (`viser.infra._infra`) calls that function through
  its module name `websockets`; it gets a stand-in for that name whose `serve` applies the guard of
  the viewer being started (`start_server`: the guard's `handler(inner)` wraps viser's handler, its
  `serve_options(kwargs)` replace the size limit and the request hook); everything else passes
  through to the real websockets package. `start_server` checks that the guard was applied, so a
  viser release that changes this path fails loudly instead of serving unguarded.
- **The handshake's path.** viser does not pass a page's URL to the server (viser issue #365); its
  websocket layer keeps each raw connection, request included (`handshake_path`, `watch_connections`).
- **viser's console output.** viser prints a panel with its own HTTP and websocket URL at start
  and "Server stopped" at the end (`rich.print`, unconditionally). That server listens on loopback
  only and is reached through flipflow's port: its address is internal, so those lines go to the
  `flipflow.viewer` log (debug) instead of the console, labelled as viser's internal server.
- **A warning.** A frame in flight while a page closes is queued on a connection viser has already
  closed; it is dropped, which is what we want, and viser's warning about it is filtered out.
"""

from __future__ import annotations

import logging
import sys
import threading
import warnings
from pathlib import Path
from typing import Any, Callable

import rich
import viser
import websockets
import websockets.asyncio.server
from viser.infra import _infra

log = logging.getLogger("flipflow.viewer")

CLIENT_INDEX = Path(viser.__file__).resolve().parent / "client" / "build" / "index.html"

warnings.filterwarnings("ignore", message=r"Queued a \w+ on a closed connection", category=UserWarning)


class _ServerModule:
    """Stands in for `websockets.asyncio.server` inside viser's infra module."""

    def __getattr__(self, name: str) -> Any:
        return getattr(websockets.asyncio.server, name)

    @staticmethod
    def serve(handler: Callable, *args: Any, **kwargs: Any) -> Any:
        guard = _Shared.guard
        if guard is None:
            return websockets.asyncio.server.serve(handler, *args, **kwargs)
        guard.applied = True
        return websockets.asyncio.server.serve(guard.handler(handler), *args, **guard.serve_options(kwargs))


class _AsyncioPackage:
    server = _ServerModule()

    def __getattr__(self, name: str) -> Any:
        return getattr(websockets.asyncio, name)


class _WebsocketsPackage:
    """Stands in for the `websockets` package inside viser's infra module (see the module docstring)."""

    asyncio = _AsyncioPackage()

    def __getattr__(self, name: str) -> Any:
        return getattr(websockets, name)


class _Shared:
    """The guard of the viewer being started (viser calls serve() from its own thread)."""

    guard: Any = None


_start_lock = threading.Lock()
_infra.websockets = _WebsocketsPackage()  # type: ignore[assignment]


def guarded_start(guard: Any, start: Callable[[], Any]) -> Any:
    """Call `start()` (which constructs a viser server) with `guard` applied to the server it starts."""
    with _start_lock:
        _Shared.guard = guard
        try:
            server = start()
        finally:
            _Shared.guard = None
    if not guard.applied:
        server.stop()
        raise RuntimeError("viser's websocket server no longer starts through websockets.asyncio.server.serve: "
                           "the viewer's limits could not be applied")
    return server


def start_server(guard: Any, host: str, port: int, label: str) -> viser.ViserServer:
    """A viser server on `host:port` (0: any free port) with `guard` applied and its console quiet."""
    return guarded_start(guard, lambda: viser.ViserServer(host=host, port=port, label=label, verbose=False))


def watch_connections(server: viser.ViserServer, connect: Callable[[Any], None],
                      disconnect: Callable[[Any], None]) -> None:
    """Call `connect(conn)` / `disconnect(conn)` for each raw websocket connection (before viser's
    clients exist: `handshake_path(server, conn.client_id)` is known then)."""
    ws = server._websock_server
    ws.on_client_connect(connect)
    ws.on_client_disconnect(disconnect)


def handshake_path(server: viser.ViserServer, client_id: int) -> str:
    """The path of a connection's websocket handshake ("" if viser's internals no longer keep it)."""
    try:
        raw = server._websock_server._live_connections.get(client_id)
        return raw.request.path if raw is not None and raw.request is not None else ""
    except Exception:  # viser internals moved: the caller falls back to the default scene
        return ""


_console_print = rich.print


def _quiet_viser_print(*objects: Any, **kwargs: Any) -> None:
    """rich.print, except for viser's own lines (see the module docstring): those are logged."""
    caller = sys._getframe(1).f_globals.get("__name__", "")
    if not caller.startswith("viser"):
        return _console_print(*objects, **kwargs)
    text = " ".join(o if isinstance(o, str) else type(o).__name__ for o in objects)
    log.debug("viser's internal server (loopback only; browsers use flipflow's port): %s", text)


rich.print = _quiet_viser_print
