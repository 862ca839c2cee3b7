"""Share links: store a scenario with its view state, read it back by its content-addressed id."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from ...api import schemas as S
from ...api.errors import ApiError, unprocessable
from ...api.service import Service
from ...api.store import SCHEMA_VERSION, ScenarioStore, StoreRefused, check_view

MAX_VIEW_DEPTH = 32


def json_depth(obj: Any, limit: int = MAX_VIEW_DEPTH + 1) -> int:
    """Nesting depth of a JSON value, counted up to `limit`."""
    if limit <= 0 or not isinstance(obj, (dict, list)):
        return 0
    children = obj.values() if isinstance(obj, dict) else obj
    return 1 + max((json_depth(c, limit - 1) for c in children), default=0)


def migrate(payload: dict[str, Any]) -> dict[str, Any]:
    """Bring a stored payload to the current schema (version 1 is current)."""
    version = payload.get("schema_version")
    if version != SCHEMA_VERSION:
        raise ApiError(422, f"stored scenario has schema version {version}, this server reads {SCHEMA_VERSION}")
    return payload


def check_calibrations(store: ScenarioStore, view: dict[str, Any]) -> None:
    """A calibrated value's provenance names its calibration, whose stored record holds the data set:
    refuse a link to one that does not exist (the share link must carry both)."""
    provenance = view.get("provenance")
    if not isinstance(provenance, dict):
        return
    checked: set[str] = set()  # one lookup per distinct id, however many fields name it
    for name, entry in provenance.items():
        cid = entry.get("calibration") if isinstance(entry, dict) else None
        if cid is None or cid in checked:
            continue
        if not isinstance(cid, str) or not store.has_calibration(cid):
            raise unprocessable(f"view.provenance.{name}.calibration", f"no finished calibration with id {cid!r}")
        checked.add(cid)


def router(service: Service, store: ScenarioStore) -> APIRouter:
    r = APIRouter()

    @r.post("/api/scenarios", response_model=S.ScenarioSaved)
    def save_scenario(req: S.ScenarioSave) -> dict[str, str]:
        scenario, name = service.resolve(req)
        if json_depth(req.view) > MAX_VIEW_DEPTH:
            raise unprocessable("view", f"nested deeper than {MAX_VIEW_DEPTH} levels")
        payload = {"schema_version": SCHEMA_VERSION, "preset": name, "params": scenario.model_dump(),
                   "title": req.title, "view": req.view}
        try:
            check_view(req.view, store.max_view_bytes)  # the size limit first: it bounds the lookups below
            check_calibrations(store, req.view)
            sid = store.put(payload, private=req.private)
        except StoreRefused as exc:  # view too large or mistyped, store full
            raise ApiError(exc.status, str(exc), [{"field": exc.field, "reason": exc.reason}]) from None
        except ValueError as exc:  # e.g. NaN inside the view state
            raise unprocessable("view", str(exc)) from None
        return {"id": sid, "url": f"/s/{sid}"}

    @r.get("/api/scenarios/{sid}", response_model=S.StoredScenario)
    def get_scenario(sid: str) -> dict[str, Any]:
        payload = store.get(sid)
        if payload is None:
            raise ApiError(404, f"no stored scenario with id {sid!r}")
        return {"id": sid, **migrate(payload)}

    return r
