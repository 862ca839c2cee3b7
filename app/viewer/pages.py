"""The page/token registry of the 3D view: the scenes remembered per page token, the solved-scene
cache, the connected pages and viser's connect callbacks (a mixin of `app.viewer.viewer.Viewer`)."""

from __future__ import annotations

import collections
import json
import logging
import re
import time
from dataclasses import dataclass
from typing import Any

from flipflow.core.scenario import Scenario, default_preset_name, resolve

from .scene_motion import SceneData, build_scene_data
from .guard import PAGE_PATH
from .session import PageSession
from .viser_adapter import handshake_path

log = logging.getLogger("flipflow.viewer")

TOKEN_PATTERN = r"^[A-Za-z0-9_-]{8,64}$"
MAX_TOKENS = 512
MAX_CACHED_SCENES = 32


@dataclass
class _TokenScene:
    scene: SceneData
    settings: dict[str, Any]  # the view settings requested for the token (DEFAULT_SETTINGS' keys)
    revision: int
    updated: float


class PageRegistry:
    """Scenes per page token and the connected pages; `Viewer` holds the state (`_lock`, `_sessions`,
    `_paths`, `_tokens`, `_token_client`, `_cache`, `_default`, `_revision`, `_hidden`); when a solve's
    scene is pushed and whether a page is paused: `app.viewer.delivery.PageDelivery`."""

    # scenarios --------------------------------------------------------------
    def scene_for(self, scenario: Scenario, preset: str) -> SceneData:
        """The solved scene of a scenario (cached by its full parameter set)."""
        key = json.dumps([preset, scenario.model_dump()], sort_keys=True)
        with self._lock:
            hit = self._cache.get(key)
            if hit is not None:
                self._cache.move_to_end(key)
                return hit
        data = build_scene_data(self.solve(scenario), preset)
        with self._lock:
            self._cache[key] = data
            while len(self._cache) > MAX_CACHED_SCENES:
                self._cache.popitem(last=False)
        return data

    def default_scene(self) -> SceneData:
        if self._default is None:
            name = default_preset_name()
            self._default = self.scene_for(resolve(name), name)
        return self._default

    def set_scenario(self, token: str, scenario: Scenario, preset: str, settings: dict[str, Any] | None = None,
                     client: str = "local", revision: int | None = None) -> dict[str, Any]:
        """Remember the scenario of a page token (for `client`, under its quota) and push it to the pages
        connected with it; `settings` (view settings, None: unchanged) join the token's earlier ones
        and are applied to those pages. `revision` (from `push_scenario`) was reserved earlier: a newer
        scene set for the token meanwhile wins."""
        given = {k: v for k, v in (settings or {}).items() if v is not None}
        if not re.match(TOKEN_PATTERN, token):
            raise ValueError("token must match " + TOKEN_PATTERN)
        base = self.scene_for(scenario, preset)
        if revision is None:
            revision = self._next_revision()
        scene = SceneData(base.scenario, base.preset, base.model, base.steady, base.solve, base.layout, base.tracks,
                          base.auto_exaggeration, revision)
        with self._lock:
            old = self._tokens.get(token)
            if old is not None and old.revision > revision:
                return {"token": token, "revision": old.revision, "clients": 0, "summary": old.scene.summary()}
            kept = {**(old.settings if old else {}), **given}
            self._tokens[token] = _TokenScene(scene, kept, revision, time.time())
            self._tokens.move_to_end(token)
            self._token_client[token] = client
            self._evict(client)
            targets = [s for s in self._sessions.values() if s.token == token]
        for s in targets:
            with self._lock:
                current = self._tokens.get(token)
            if current is None or current.revision != revision:
                break  # a newer request for this token has taken over
            s.apply_scene(scene, given)
        return {"token": token, "revision": revision, "clients": len(targets), "summary": scene.summary()}

    def _next_revision(self) -> int:
        with self._lock:
            self._revision += 1
            return self._revision

    def set_scene(self, token: str, preset: str | None = None, params: dict[str, Any] | None = None,
                  **settings: Any) -> dict[str, Any]:
        """`set_scenario` from a preset name, overrides and view settings (raises core's validation errors)."""
        name = preset or default_preset_name()
        return self.set_scenario(token, resolve(name, params), name, settings)

    def _evict(self, client: str) -> None:
        """Forget the oldest scenes beyond the client's quota, then beyond MAX_TOKENS the oldest of the
        client holding most; a scene a page is connected to stays (so no flood evicts an open page's scene)."""
        shown = {s.token for s in self._sessions.values()}
        by_client = collections.Counter(self._token_client[t] for t in self._tokens)

        def oldest_of(who: str) -> str | None:
            return next((t for t in self._tokens if self._token_client[t] == who and t not in shown), None)

        while by_client[client] > self.settings.viewer_tokens_per_client and (victim := oldest_of(client)):
            self._forget(victim)
            by_client[client] -= 1
        while len(self._tokens) > MAX_TOKENS:
            greediest = by_client.most_common(1)[0][0]
            victim = oldest_of(greediest) or next((t for t in self._tokens if t not in shown), None)
            if victim is None:
                return
            by_client[self._token_client[victim]] -= 1
            self._forget(victim)

    def _forget(self, token: str) -> None:
        del self._tokens[token]
        del self._token_client[token]

    def scene_state(self, token: str) -> dict[str, Any] | None:
        with self._lock:
            ts = self._tokens.get(token)
            sessions = [s for s in self._sessions.values() if s.token == token]
        if ts is None and not sessions:
            return None
        clients = [s.info() for s in sessions]
        requested = ts.settings if ts else {}
        return {"token": token, "revision": ts.revision if ts else None,
                "summary": ts.scene.summary() if ts else None,
                "exaggeration": requested.get("exaggeration"), "with_impact": requested.get("with_impact"),
                # what the page's view shows now: its first connected client's, else the requested ones
                "settings": clients[0]["settings"] if clients else dict(requested),
                "clients": clients}

    def sessions(self) -> list[dict[str, Any]]:
        with self._lock:
            sessions = list(self._sessions.values())
        return [s.info() for s in sessions]

    def session(self, client_id: int) -> PageSession | None:
        with self._lock:
            return self._sessions.get(client_id)

    # viser callbacks ----------------------------------------------------------
    def _on_raw_connect(self, conn: Any) -> None:
        path = handshake_path(self._server, conn.client_id)  # "": the default scene
        with self._lock:
            self._paths[conn.client_id] = path

    def _on_raw_disconnect(self, conn: Any) -> None:
        with self._lock:
            self._paths.pop(conn.client_id, None)
            session = self._sessions.get(conn.client_id)
        if session is not None:
            session.closed = True

    def _token_of(self, client_id: int) -> str | None:
        with self._lock:
            path = self._paths.get(client_id, "")
        m = PAGE_PATH.match(path or "")
        return m.group(1) if m else None

    def _on_client_connect(self, client: Any) -> None:
        token = self._token_of(client.client_id)
        session = PageSession(self, client, token)
        with self._lock:
            self._sessions[client.client_id] = session
        try:
            session.build_gui()
            with self._lock:
                ts = self._tokens.get(token) if token else None
            if ts is not None:
                session.apply_scene(ts.scene, ts.settings)
            else:
                session.apply_scene(self.default_scene())
        except Exception:
            log.exception("building the 3D scene for client %s failed", client.client_id)
            raise

    def _on_client_disconnect(self, client: Any) -> None:
        with self._lock:
            self._sessions.pop(client.client_id, None)
