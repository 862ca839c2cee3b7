"""What the job runners (studies, calibrations) keep in memory: only what is running.

A run that ends is forgotten at once: a finished one lives in the store, a failed or cancelled one
is remembered as an `EndedRun` (id, status, reason, counts and a short tail of its progress lines),
at most `KEPT_ENDED_RUNS` of them, the oldest forgotten first. A running run's progress lines are a
`ProgressLog` that keeps the newest `PROGRESS_KEPT` lines.
"""

from __future__ import annotations

import json
import threading
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any, Iterator

KEPT_ENDED_RUNS = 256
PROGRESS_KEPT = 4096  # progress lines of a running run kept for streams that join late
PROGRESS_TAIL = 64  # of those, kept once the run has ended


@dataclass(frozen=True)
class EndedRun:
    """A failed or cancelled run (or a finished one whose last progress lines a stream may still send)."""

    id: str
    status: str
    error: str | None = None
    done: int = 0
    total: int = 0
    tail: tuple[dict[str, Any], ...] = ()
    lines: int = 0  # progress lines the run wrote; the tail is the last of them

    def since(self, n: int) -> list[dict[str, Any]]:
        """The tail's lines from number `n` on."""
        return list(self.tail[max(0, n - (self.lines - len(self.tail))):])

    def to_dict(self) -> dict[str, Any]:
        return {"id": self.id, "status": self.status, "error": self.error, "done": self.done, "total": self.total}


INTERRUPTED_REASON = "the server stopped while it ran; send the same request again to restart it"


class EndedRuns:
    """A bounded, thread-safe record of ended runs by id."""

    def __init__(self, keep: int = KEPT_ENDED_RUNS):
        self.keep = keep
        self._runs: OrderedDict[str, EndedRun] = OrderedDict()
        self._lock = threading.Lock()

    def add(self, run: EndedRun) -> None:
        with self._lock:
            self._runs.pop(run.id, None)
            self._runs[run.id] = run
            while len(self._runs) > self.keep:
                self._runs.popitem(last=False)

    def get(self, rid: str) -> EndedRun | None:
        with self._lock:
            return self._runs.get(rid)

    def forget(self, rid: str) -> None:
        with self._lock:
            self._runs.pop(rid, None)

    def __len__(self) -> int:
        return len(self._runs)


@dataclass
class ProgressLog:
    """Progress lines numbered from 0; only the newest `keep` are held (older ones are counted)."""

    keep: int = PROGRESS_KEPT
    dropped: int = 0
    items: list[dict[str, Any]] = field(default_factory=list)
    lock: threading.Lock = field(default_factory=threading.Lock)

    def append(self, item: dict[str, Any]) -> None:
        with self.lock:
            self.items.append(item)
            if len(self.items) > self.keep:
                cut = len(self.items) - self.keep // 2
                del self.items[:cut]
                self.dropped += cut

    def since(self, n: int) -> tuple[list[dict[str, Any]], int]:
        """The lines from number `n` on (those still held) and the number of the next line."""
        with self.lock:
            start = max(n - self.dropped, 0)
            return self.items[start:], self.dropped + len(self.items)

    def tail(self, k: int = PROGRESS_TAIL) -> tuple[dict[str, Any], ...]:
        with self.lock:
            return tuple(self.items[-k:])

    def __len__(self) -> int:
        return self.dropped + len(self.items)


def json_pieces(obj: Any, piece: int = 2000) -> Iterator[str]:
    """`obj` as compact JSON (allow_nan=False) in pieces: long lists are encoded `piece` items at a time,
    so that no single encoder call holds the interpreter long (the event loop keeps answering)."""
    if isinstance(obj, dict):
        yield "{"
        for i, (k, v) in enumerate(obj.items()):
            yield ("," if i else "") + json.dumps(str(k)) + ":"
            yield from json_pieces(v, piece)
        yield "}"
    elif isinstance(obj, (list, tuple)) and len(obj) > piece:
        yield "["
        for i in range(0, len(obj), piece):
            yield ("," if i else "") + json.dumps(list(obj[i:i + piece]), separators=(",", ":"), allow_nan=False)[1:-1]
        yield "]"
    else:
        yield json.dumps(obj, separators=(",", ":"), allow_nan=False)


class BodyCache:
    """Encoded bodies of finished runs (immutable), the least recently used dropped beyond `max_bytes`."""

    def __init__(self, max_bytes: int):
        self.max_bytes, self.bytes = max_bytes, 0
        self._bodies: OrderedDict[str, bytes] = OrderedDict()
        self._lock = threading.Lock()

    def get(self, key: str) -> bytes | None:
        with self._lock:
            body = self._bodies.get(key)
            if body is not None:
                self._bodies.move_to_end(key)
            return body

    def put(self, key: str, body: bytes) -> None:
        if len(body) > self.max_bytes:
            return
        with self._lock:
            if key in self._bodies:
                return
            self._bodies[key] = body
            self.bytes += len(body)
            while self.bytes > self.max_bytes:
                _, old = self._bodies.popitem(last=False)
                self.bytes -= len(old)
