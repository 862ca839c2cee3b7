"""The scenario store: content-addressed, immutable records in SQLite (WAL mode)."""

from __future__ import annotations

import hashlib
import json
import re
import sqlite3
import threading
from pathlib import Path
from typing import Any

SCHEMA_VERSION = 1
ID_LENGTH = 20
RESULT_TABLES = ("studies", "calibrations")  # finished runs: id, spec, results
ID_PATTERN = re.compile(rf"^[0-9a-f]{{{ID_LENGTH}}}$")


def canonical_json(payload: dict[str, Any]) -> str:
    """Sorted keys, compact separators, floats in shortest round-trip form (Python's repr)."""
    return json.dumps(payload, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)


def scenario_id(payload: dict[str, Any]) -> str:
    """The id of a stored payload: the first 20 hex digits of the SHA-256 of its canonical JSON."""
    return hashlib.sha256(canonical_json(payload).encode("utf-8")).hexdigest()[:ID_LENGTH]


def valid_id(candidate: str) -> bool:
    return bool(ID_PATTERN.match(candidate))


class ScenarioStore:
    """put(payload) -> id (idempotent); get(id) -> payload or None."""

    def __init__(self, path: Path):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self._lock = threading.Lock()
        with self._connect() as db:
            db.execute("PRAGMA journal_mode=WAL")
            db.execute(
                "CREATE TABLE IF NOT EXISTS scenarios (id TEXT PRIMARY KEY, schema_version INTEGER NOT NULL,"
                " body TEXT NOT NULL, created_at TEXT NOT NULL DEFAULT CURRENT_TIMESTAMP)"
            )
            for table in RESULT_TABLES:
                db.execute(f"CREATE TABLE IF NOT EXISTS {table} (id TEXT PRIMARY KEY, spec TEXT NOT NULL,"
                           " results TEXT NOT NULL, created_at TEXT NOT NULL DEFAULT CURRENT_TIMESTAMP)")

    def _connect(self) -> sqlite3.Connection:
        db = sqlite3.connect(self.path, timeout=30, isolation_level=None)
        db.execute("PRAGMA synchronous=FULL")
        return db

    def put(self, payload: dict[str, Any]) -> str:
        """Store the payload (it must carry schema_version); the same payload keeps its id."""
        sid = scenario_id(payload)
        body = canonical_json(payload)
        with self._lock, self._connect() as db:
            db.execute("INSERT OR IGNORE INTO scenarios (id, schema_version, body) VALUES (?, ?, ?)",
                       (sid, int(payload["schema_version"]), body))
        return sid

    def get(self, sid: str) -> dict[str, Any] | None:
        if not valid_id(sid):
            return None
        with self._connect() as db:
            row = db.execute("SELECT body FROM scenarios WHERE id = ?", (sid,)).fetchone()
        return json.loads(row[0]) if row else None

    def _put_result(self, table: str, rid: str, spec: dict[str, Any], results: dict[str, Any]) -> None:
        with self._lock, self._connect() as db:
            db.execute(f"INSERT OR IGNORE INTO {table} (id, spec, results) VALUES (?, ?, ?)",
                       (rid, canonical_json(spec), json.dumps(results, allow_nan=False)))

    def _get_result(self, table: str, rid: str) -> tuple[dict[str, Any], dict[str, Any]] | None:
        with self._connect() as db:
            row = db.execute(f"SELECT spec, results FROM {table} WHERE id = ?", (rid,)).fetchone()
        return None if row is None else (json.loads(row[0]), json.loads(row[1]))

    def put_study(self, sid: str, spec: dict[str, Any], results: dict[str, Any]) -> None:
        """Keep a finished design-space study (id: the hash of its spec) beside the scenarios."""
        self._put_result("studies", sid, spec, results)

    def get_study(self, sid: str) -> dict[str, Any] | None:
        got = self._get_result("studies", sid)
        return None if got is None else {"spec": got[0], **got[1]}

    def put_calibration(self, cid: str, request: dict[str, Any], result: dict[str, Any]) -> None:
        """Keep a finished calibration (id: the hash of its request, data set included)."""
        self._put_result("calibrations", cid, request, result)

    def get_calibration(self, cid: str) -> dict[str, Any] | None:
        got = self._get_result("calibrations", cid)
        return None if got is None else {"spec": got[0], "results": got[1]}

    def integrity_ok(self) -> bool:
        with self._connect() as db:
            return db.execute("PRAGMA integrity_check").fetchone()[0] == "ok"
