"""When a page's scene is delivered: a solve's scene pushed on the viewer's own thread (never the
request's), and the pages paused while their dashboard tab is hidden (a mixin of
`app.viewer.viewer.Viewer`, which holds `_lock`, `_sessions`, `_pending`, `_pusher`, `_hidden`)."""

from __future__ import annotations

import logging
import re
from typing import Any

from flipflow.core.scenario import Scenario

from .pages import MAX_TOKENS, TOKEN_PATTERN

log = logging.getLogger("flipflow.viewer")

MAX_PENDING = 64  # tokens whose solve's scene waits for the viewer's thread


class PageDelivery:
    """Scene pushes off the request's thread and pausing hidden pages."""

    def push_scenario(self, token: str, scenario: Scenario, preset: str, client: str = "local") -> dict[str, Any]:
        """`set_scenario` on the viewer's own thread (a solve's scene: the request does not wait for the 3D
        scene, and a 3D failure is logged, never the solve's). The revision is reserved now; pushes
        waiting for the same token are replaced by the newest; beyond MAX_PENDING tokens waiting it is refused."""
        if not re.match(TOKEN_PATTERN, token):
            raise ValueError("token must match " + TOKEN_PATTERN)
        with self._lock:
            if token not in self._pending and len(self._pending) >= MAX_PENDING:
                return {"token": token, "refused": "the 3D viewer is busy; the scene follows the next solve"}
            revision = self._next_revision()
            queued = token in self._pending
            self._pending[token] = (scenario, preset, client, revision)
        if not queued:
            self._pusher.submit(self._push_pending, token)
        return {"token": token, "revision": revision, "pending": True}

    def _push_pending(self, token: str) -> None:
        with self._lock:
            job = self._pending.pop(token, None)
        if job is None:
            return
        scenario, preset, client, revision = job
        try:
            self.set_scenario(token, scenario, preset, client=client, revision=revision)
        except Exception:
            log.exception("the 3D scene of revision %s could not be shown", revision)

    def set_shown(self, token: str, shown: bool) -> dict[str, Any]:
        """Pause (False) or resume the pages of a token: the dashboard says when its 3D tab is hidden or
        shown, so a hidden viewer costs the browser nothing. Remembered for the token (a page that
        connects meanwhile starts paused), under the same bound as the scenes."""
        with self._lock:
            self._hidden.pop(token, None)
            if not shown:
                self._hidden[token] = None
                while len(self._hidden) > MAX_TOKENS:
                    self._hidden.pop(next(iter(self._hidden)))
            targets = [s for s in self._sessions.values() if s.token == token]
        for s in targets:
            s.set_shown(shown)
        return {"token": token, "shown": shown, "clients": len(targets)}

    def token_shown(self, token: str | None) -> bool:
        with self._lock:
            return token not in self._hidden
