"""A headless viser client for the tests and benchmarks: it connects to the 3D viewer like a page."""

from __future__ import annotations

import threading
from typing import Any

import msgspec
import viser
from viser import _messages
from websockets.exceptions import ConnectionClosed
from websockets.sync.client import connect


class HeadlessClient:
    """Connects to the viewer like a browser page does, without rendering.

    It opens the websocket of a page token with viser's subprotocol, sends one
    camera message (viser registers a client only after its first camera
    message), then reads and counts everything the server streams. `headers`
    are sent with the handshake (e.g. Origin, Authorization); `closed` is set when
    the server ends the connection, with its close code in `close_code`. `source` is the local address
    to connect from (another loopback address, e.g. 127.0.0.2, is another client to the server)."""

    def __init__(self, ws_url: str, timeout: float = 10.0, headers: dict[str, str] | None = None,
                 source: str | None = None):
        self.ws_url = ws_url
        self.source = source
        self.timeout = timeout
        self.headers = headers
        self.closed = threading.Event()
        self.close_code: int | None = None
        self.messages = 0
        self.bytes = 0
        self._stop = threading.Event()
        self._ready = threading.Event()
        self._thread: threading.Thread | None = None
        self._ws: Any = None
        self._send_lock = threading.Lock()
        self.error: BaseException | None = None

    def __enter__(self) -> "HeadlessClient":
        self.start()
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()

    def start(self) -> None:
        self._thread = threading.Thread(target=self._run, name="flipflow-headless-client", daemon=True)
        self._thread.start()
        if not self._ready.wait(self.timeout):
            raise TimeoutError(f"could not connect to {self.ws_url}")
        if self.error is not None:
            raise self.error

    def _run(self) -> None:
        try:
            ws = connect(self.ws_url, subprotocols=[f"viser-v{viser.__version__}"], max_size=None,
                         open_timeout=self.timeout, additional_headers=self.headers,
                         **({"source_address": (self.source, 0)} if self.source else {}))
        except BaseException as exc:  # noqa: BLE001 - reported to start()
            self.error = exc
            self._ready.set()
            return
        try:
            cam = _messages.ViewerCameraMessage(
                wxyz=(1.0, 0.0, 0.0, 0.0), position=(0.0, -10.0, 2.0), fov=1.0, near=0.01, far=1000.0,
                image_height=480, image_width=640, look_at=(0.0, 0.0, 0.0), up_direction=(0.0, 0.0, 1.0))
            ws.send(msgspec.msgpack.encode(cam.as_serializable_dict()))
            self._ws = ws
            self._ready.set()
            while not self._stop.is_set():
                try:
                    data = ws.recv(timeout=0.2)
                except TimeoutError:
                    continue
                self.messages += 1
                self.bytes += len(data)
        except ConnectionClosed as exc:
            self.close_code = exc.rcvd.code if exc.rcvd is not None else None
        except BaseException as exc:  # noqa: BLE001
            if not self._stop.is_set():
                self.error = exc
        finally:
            self.closed.set()
            self._ready.set()
            try:
                ws.close()
            except Exception:
                pass

    def send(self, message: Any) -> None:
        """Send one viser message (e.g. a GuiUpdateMessage) as a page would."""
        if self._ws is None:
            raise RuntimeError("not connected")
        with self._send_lock:
            self._ws.send(msgspec.msgpack.encode(message.as_serializable_dict()))

    def send_bytes(self, data: bytes) -> None:
        """Send one raw binary message (malformed or oversized ones included)."""
        if self._ws is None:
            raise RuntimeError("not connected")
        with self._send_lock:
            self._ws.send(data)

    def send_gui_value(self, handle: Any, value: Any) -> None:
        """Send a new value of a GUI input, exactly as the browser's GUI does (no range check)."""
        self.send(_messages.GuiUpdateMessage(handle._impl.uuid, {"value": value}))

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
