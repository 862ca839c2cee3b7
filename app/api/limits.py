"""Shared limits without the web stack: the client a request is counted for, a limit of places with a
per-client share, and a held place released exactly once (the gates, the streams, the runners)."""

from __future__ import annotations

import threading
from contextvars import ContextVar
from typing import Callable

# the client (address) the current request is counted for; set per request by app.api.security.ClientContext
CLIENT: ContextVar[str | None] = ContextVar("flipflow_client", default=None)


class SharedLimit:
    """At most `n` holders at once, and at most `share` of them the same client's (CLIENT), so that one
    client cannot hold every place: `acquire()` answers the refusal in words, or None when a place is held."""

    def __init__(self, n: int, share: int | None = None):
        self.n, self.share = n, max(1, share if share is not None else n // 2)
        self.held: dict[str | None, int] = {}
        self._lock = threading.Lock()

    def acquire(self, client: str | None = None) -> tuple[str | None, Callable[[], None]]:
        """A place for `client` (default: the current request's, CLIENT)."""
        client = CLIENT.get() if client is None else client
        with self._lock:
            if sum(self.held.values()) >= self.n:
                return "all places are taken", lambda: None
            if client is not None and self.held.get(client, 0) >= self.share:
                return f"this client holds its share ({self.share} of {self.n})", lambda: None
            self.held[client] = self.held.get(client, 0) + 1
        return None, lambda: self._release(client)

    def _release(self, client: str | None) -> None:
        with self._lock:
            self.held[client] -= 1
            if not self.held[client]:
                del self.held[client]


class Slot:
    """One held place of a limited resource (the heavy gate, the study streams), released exactly once."""

    def __init__(self, release: Callable[[], None]):
        self._release, self._held, self._lock = release, True, threading.Lock()

    def release(self) -> None:
        with self._lock:
            if self._held:
                self._held = False
                self._release()
