"""The scenario store: content-addressed, immutable records in SQLite (WAL mode), with a quota.

Ids are the hash of the record (the same design saved twice keeps its id); a save marked private
gets a random id of the same form instead, so that nobody can tell from a guessed design whether
it was stored. Scenarios and studies (app.studies, same file) count against one quota of rows and
bytes; beyond it a save is refused with 507. The dashboard's view state saved with a scenario is
checked here: at most FLIPFLOW_MAX_VIEW_BYTES as JSON (413), and the known keys of `VIEW_TYPES` must
have their type (422 naming the key); unknown keys are kept, for newer dashboards.
"""

from __future__ import annotations

import json
import re
import secrets
import sqlite3
import threading
from pathlib import Path
from typing import Any

from .ids import ID_LENGTH, canonical_json, scenario_id  # noqa: F401 (the store's ids)
from .security import events
from .settings import Settings

SCHEMA_VERSION = 1
RESULT_TABLES = ("studies", "calibrations", "measurements")  # finished runs: id, spec, results
EVICTABLE = "calibrations"  # evicted, oldest first, before a share link is refused for the quota
ID_PATTERN = re.compile(rf"^[0-9a-f]{{{ID_LENGTH}}}$")
NUMBER = (int, float)
# the view keys the dashboard reads, with the JSON types it needs; None: null allowed
VIEW_TYPES: dict[str, tuple] = {
    "units": (dict,), "tab": (str,), "sweep": (dict,), "time": (dict,), "study": (dict,), "checks": (dict,),
    "window": (dict,), "runup": (dict,), "springs": (dict,), "space": (dict,), "collapsed": (list,),
    "viewer": (dict,), "caseA": (dict, type(None)),
}
VIEW_MEMBER_TYPES: dict[str, dict[str, tuple]] = {
    "units": {"len": (str,), "freq": (str,), "amp": (str,)},
    "study": {"field": (str,), "values": (list,)},
    "space": {"kind": (str,), "axes": (list,), "hist": (list,), "metric": (str,), "mc": (dict,)},
}
DEFAULTS = Settings.model_fields


class StoreRefused(Exception):
    """A save the store does not take: status (413, 422, 507), the field and the reason."""

    def __init__(self, status: int, field: str, reason: str):
        super().__init__(f"{field}: {reason}")
        self.status, self.field, self.reason = status, field, reason


def valid_id(candidate: str) -> bool:
    return bool(ID_PATTERN.match(candidate))


def _type_names(types: tuple) -> str:
    names = {dict: "an object", list: "an array", str: "a string", type(None): "null", int: "a number"}
    return " or ".join(names[t] for t in types if t is not float)


def check_view(view: Any, max_bytes: int) -> None:
    """Raise StoreRefused unless `view` fits FLIPFLOW_MAX_VIEW_BYTES and its known keys have their types."""
    size = len(canonical_json({"v": view})) - 6
    if size > max_bytes:
        raise StoreRefused(413, "view", f"{size} bytes exceed FLIPFLOW_MAX_VIEW_BYTES={max_bytes}")
    if not isinstance(view, dict):
        raise StoreRefused(422, "view", "must be an object")
    for key, types in VIEW_TYPES.items():
        if key in view and not isinstance(view[key], types):
            raise StoreRefused(422, f"view.{key}", f"must be {_type_names(types)}")
        for member, mtypes in VIEW_MEMBER_TYPES.get(key, {}).items():
            value = view.get(key) or {}
            if member in value and not isinstance(value[member], mtypes):
                raise StoreRefused(422, f"view.{key}.{member}", f"must be {_type_names(mtypes)}")
    values = (view.get("study") or {}).get("values", [])
    if not all(isinstance(v, NUMBER) and not isinstance(v, bool) for v in values):
        raise StoreRefused(422, "view.study.values", "must be an array of numbers")


class ScenarioStore:
    """put(payload) -> id (idempotent); get(id) -> payload or None; one quota over all its tables."""

    def __init__(self, path: Path, max_rows: int = DEFAULTS["store_max_rows"].default,
                 max_bytes: int = DEFAULTS["store_max_bytes"].default,
                 max_view_bytes: int = DEFAULTS["max_view_bytes"].default):
        self.path = Path(path)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.max_rows, self.max_bytes, self.max_view_bytes = max_rows, max_bytes, max_view_bytes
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
            # runs started and not yet ended (ids only); at start-up every one left is 'interrupted'
            db.execute("CREATE TABLE IF NOT EXISTS runs (id TEXT PRIMARY KEY, status TEXT NOT NULL,"
                       " created_at TEXT NOT NULL DEFAULT CURRENT_TIMESTAMP)")
            db.execute("UPDATE runs SET status = 'interrupted'")
        self.rows, self.bytes = self._usage()

    @classmethod
    def from_settings(cls, settings: Settings) -> "ScenarioStore":
        return cls(settings.database_path, settings.store_max_rows, settings.store_max_bytes,
                   settings.max_view_bytes)

    def _connect(self) -> sqlite3.Connection:
        db = sqlite3.connect(self.path, timeout=30, isolation_level=None)
        db.execute("PRAGMA synchronous=FULL")
        return db

    def _usage(self) -> tuple[int, int]:
        """(rows, bytes of JSON) over the scenarios and the finished runs."""
        with self._connect() as db:
            rows, size = db.execute("SELECT COUNT(*), COALESCE(SUM(LENGTH(body)), 0) FROM scenarios").fetchone()
            for table in RESULT_TABLES:
                r, n = db.execute(f"SELECT COUNT(*), COALESCE(SUM(LENGTH(spec) + LENGTH(results)), 0)"
                                  f" FROM {table}").fetchone()
                rows, size = rows + r, size + n
        return int(rows), int(size)

    def _admit(self, nbytes: int) -> None:
        """Refuse (507, one log line per interval) a new row that would exceed the quota."""
        if self.rows + 1 > self.max_rows:
            reason = f"the store holds {self.rows} records, the limit FLIPFLOW_STORE_MAX_ROWS={self.max_rows}"
        elif self.bytes + nbytes > self.max_bytes:
            reason = (f"the store holds {self.bytes} bytes, {nbytes} more exceed "
                      f"FLIPFLOW_STORE_MAX_BYTES={self.max_bytes}")
        else:
            return
        events.event("store-full", f"refused saves: {reason}")
        raise StoreRefused(507, "store", reason)

    def put(self, payload: dict[str, Any], private: bool = False) -> str:
        """Store the payload (it must carry schema_version); the same payload keeps its id, a private
        one gets a random id. Raises StoreRefused (view too large or mistyped, store full)."""
        check_view(payload.get("view", {}), self.max_view_bytes)
        body = canonical_json(payload)
        sid = secrets.token_hex(ID_LENGTH // 2) if private else scenario_id(payload)
        self.insert("INSERT OR IGNORE INTO scenarios (id, schema_version, body) VALUES (?, ?, ?)",
                    (sid, int(payload["schema_version"]), body), len(body), "scenarios", sid)
        return sid

    def get(self, sid: str) -> dict[str, Any] | None:
        if not valid_id(sid):
            return None
        row = self.fetch_one("SELECT body FROM scenarios WHERE id = ?", (sid,))
        return json.loads(row[0]) if row else None

    def insert(self, sql: str, params: tuple, nbytes: int, table: str, row_id: str) -> None:
        """Insert one row of `nbytes` under the quota (an id already present costs nothing). A scenario
        (a share link) that does not fit first evicts the oldest finished calibrations (`EVICTABLE`)."""
        with self._lock, self._connect() as db:
            if db.execute(f"SELECT 1 FROM {table} WHERE id = ?", (row_id,)).fetchone():
                return
            if table == "scenarios":
                self._evict_for(db, nbytes)
            self._admit(nbytes)
            db.execute(sql, params)
            self.rows, self.bytes = self.rows + 1, self.bytes + nbytes

    def _evict_for(self, db: sqlite3.Connection, nbytes: int) -> None:
        """Delete the oldest finished calibrations (recomputable from their request) until `nbytes` fit."""
        while self.rows + 1 > self.max_rows or self.bytes + nbytes > self.max_bytes:
            row = db.execute(f"SELECT id, LENGTH(spec) + LENGTH(results) FROM {EVICTABLE}"
                             " ORDER BY created_at, rowid LIMIT 1").fetchone()
            if row is None:
                return
            db.execute(f"DELETE FROM {EVICTABLE} WHERE id = ?", (row[0],))
            self.rows, self.bytes = self.rows - 1, self.bytes - int(row[1])
            events.event("store-evicted", "evicted finished calibrations to store share links (store quota)")

    def _put_result(self, table: str, rid: str, spec: dict[str, Any], results: dict[str, Any]) -> None:
        """Keep one finished run under the quota."""
        spec_json, results_json = canonical_json(spec), json.dumps(results, allow_nan=False)
        self.insert(f"INSERT INTO {table} (id, spec, results) VALUES (?, ?, ?)", (rid, spec_json, results_json),
                    len(spec_json) + len(results_json), table, rid)

    def _get_result(self, table: str, rid: str) -> tuple[dict[str, Any], dict[str, Any]] | None:
        row = self.fetch_one(f"SELECT spec, results FROM {table} WHERE id = ?", (rid,))
        return None if row is None else (json.loads(row[0]), json.loads(row[1]))

    def put_study(self, sid: str, spec: dict[str, Any], results: dict[str, Any]) -> None:
        """Keep a finished design-space study (id: the hash of its spec) beside the scenarios."""
        self._put_result("studies", sid, spec, results)

    def get_study(self, sid: str) -> dict[str, Any] | None:
        got = self._get_result("studies", sid)
        return None if got is None else {"spec": got[0], **got[1]}

    def study_total(self, sid: str) -> int | None:
        """The run count of a stored study (None: not stored), read by SQLite without decoding the results."""
        row = self.fetch_one("SELECT COALESCE(json_extract(results, '$.total'), json_array_length(results, '$.samples'),"
                             " 0) FROM studies WHERE id = ?", (sid,))
        return None if row is None else int(row[0])

    def study_text(self, sid: str) -> tuple[str, str, int, bool] | None:
        """A stored study as its JSON texts (spec, results), its run count and whether the results name
        it (`total`), read without decoding the results."""
        row = self.fetch_one("SELECT spec, results, COALESCE(json_extract(results, '$.total'),"
                             " json_array_length(results, '$.samples'), 0), json_type(results, '$.total') IS NOT NULL"
                             " FROM studies WHERE id = ?", (sid,))
        return None if row is None else (row[0], row[1], int(row[2]), bool(row[3]))

    def study_metrics(self, sid: str) -> dict[str, Any] | None:
        """The metric columns of a stored grid or Monte Carlo study (None for other kinds or none stored)."""
        row = self.fetch_one("SELECT json_extract(results, '$.metrics') FROM studies WHERE id = ?", (sid,))
        return json.loads(row[0]) if row and row[0] else None

    def put_calibration(self, cid: str, request: dict[str, Any], result: dict[str, Any]) -> None:
        """Keep a finished calibration (id: the hash of its request, data set included)."""
        self._put_result("calibrations", cid, request, result)

    def get_calibration(self, cid: str) -> dict[str, Any] | None:
        got = self._get_result("calibrations", cid)
        return None if got is None else {"spec": got[0], "results": got[1]}

    def has_calibration(self, cid: str) -> bool:
        """Whether a finished calibration is stored (its record is not read)."""
        return self.fetch_one("SELECT 1 FROM calibrations WHERE id = ?", (cid,)) is not None

    def put_measurement(self, mid: str, spec: dict[str, Any], result: dict[str, Any]) -> None:
        """Keep a processed recording (its orbits and the recording's hash, not its samples)."""
        self._put_result("measurements", mid, spec, result)

    def get_measurement(self, mid: str) -> dict[str, Any] | None:
        got = self._get_result("measurements", mid)
        return None if got is None else {"spec": got[0], "results": got[1]}

    def run_started(self, rid: str) -> None:
        """Note a run as running (its id only), so that a crash leaves it readable as interrupted."""
        with self._connect() as db:
            db.execute("INSERT OR REPLACE INTO runs (id, status) VALUES (?, 'running')", (rid,))

    def run_ended(self, rid: str) -> None:
        with self._connect() as db:
            db.execute("DELETE FROM runs WHERE id = ?", (rid,))

    def interrupted(self, rid: str) -> bool:
        """Whether the run was running when an earlier server process stopped."""
        return self.fetch_one("SELECT 1 FROM runs WHERE id = ? AND status = 'interrupted'", (rid,)) is not None

    def fetch_one(self, sql: str, params: tuple) -> tuple | None:
        with self._connect() as db:
            return db.execute(sql, params).fetchone()

    def integrity_ok(self) -> bool:
        return self.fetch_one("PRAGMA integrity_check", ())[0] == "ok"
