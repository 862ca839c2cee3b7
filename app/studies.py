"""Design-space studies over HTTP: start, follow (NDJSON), fetch, cancel; stored and shareable."""

from __future__ import annotations

import json
import os
import threading
import time
from dataclasses import dataclass, field
from typing import Annotated, Any, Iterator, Literal, Optional

import numpy as np
from fastapi import APIRouter, Path
from fastapi.responses import StreamingResponse
from pydantic import BaseModel, ConfigDict, Field

from core.designspace import (METRIC_UNITS, METRICS, Distribution, StudyCancelled, grid_samples, refusal_reasons,
                              monte_carlo_samples, percentiles, run_dask, run_local)
from core.scenario import NUMERIC_FIELDS, field_range

from .api import ApiError, ScenarioRequest, Slot, SlotStreamingResponse, scenario_of, unprocessable
from .store import SCHEMA_VERSION, ScenarioStore, canonical_json, scenario_id

MAX_SAMPLES = 20_000
MAX_RUNNING = 2  # studies computing at once; more answer 503
MAX_STREAMS = 16  # open progress streams
STRICT = ConfigDict(extra="forbid", allow_inf_nan=False)


class GridAxis(BaseModel):
    model_config = STRICT
    field: str = Field(..., max_length=64)
    min: float
    max: float
    n: int = Field(11, ge=2, le=201)


class SampledField(BaseModel):
    model_config = STRICT
    field: str = Field(..., max_length=64)
    dist: Literal["uniform", "normal"] = "uniform"
    low: Optional[float] = None  # default: the field's valid range
    high: Optional[float] = None
    mean: Optional[float] = None
    std: Optional[float] = Field(None, gt=0)


class MonteCarlo(BaseModel):
    model_config = STRICT
    n: int = Field(1000, ge=1, le=MAX_SAMPLES)
    seed: int = Field(1, ge=0, le=2**32 - 1)
    fields: list[SampledField] = Field(..., min_length=1, max_length=10)


class StudySpec(ScenarioRequest):
    kind: Literal["grid", "monte_carlo"]
    grid: list[GridAxis] = Field(default_factory=list, max_length=3)
    monte_carlo: Optional[MonteCarlo] = None
    title: Optional[str] = Field(None, max_length=200)


def _check_field(name: str, where: str) -> tuple[float, float]:
    if name not in NUMERIC_FIELDS:
        raise unprocessable(where, f"{name!r} is not a numeric scenario field")
    return field_range(name)


def samples_of(spec: StudySpec) -> list[dict[str, float]]:
    """The sample overrides of a study spec, validated against the fields' ranges."""
    if spec.kind == "grid":
        if not 1 <= len(spec.grid) <= 3:
            raise unprocessable("grid", "give 1 to 3 grid axes")
        axes = []
        for a in spec.grid:
            lo, hi = _check_field(a.field, "grid.field")
            if not (lo <= a.min <= a.max <= hi):
                raise unprocessable("grid", f"{a.field}: need {lo:g} <= min <= max <= {hi:g}")
            axes.append((a.field, np.linspace(a.min, a.max, a.n).tolist()))
        total = int(np.prod([len(v) for _, v in axes]))
        if total > MAX_SAMPLES:
            raise unprocessable("grid", f"{total} samples exceed the limit of {MAX_SAMPLES}")
        return grid_samples(axes)
    if spec.monte_carlo is None:
        raise unprocessable("monte_carlo", "required for kind monte_carlo")
    dists = []
    for f in spec.monte_carlo.fields:
        lo, hi = _check_field(f.field, "monte_carlo.fields.field")
        low, high = (lo if f.low is None else f.low), (hi if f.high is None else f.high)
        if not (lo <= low <= high <= hi):
            raise unprocessable("monte_carlo", f"{f.field}: bounds must lie in [{lo:g}, {hi:g}]")
        if f.dist == "normal" and (f.mean is None or f.std is None):
            raise unprocessable("monte_carlo", f"{f.field}: a normal distribution needs mean and std")
        if f.dist == "normal" and not low <= f.mean <= high:  # else nearly every draw would be clipped
            raise unprocessable("monte_carlo.fields.mean", f"{f.field}: mean must lie in [{low:g}, {high:g}]")
        if f.dist == "normal" and f.std > high - low:
            raise unprocessable("monte_carlo.fields.std",
                                f"{f.field}: std must not exceed the width of the bounds ({high - low:g})")
        dists.append(Distribution(f.field, f.dist, low, high, f.mean, f.std))
    return monte_carlo_samples(dists, spec.monte_carlo.n, spec.monte_carlo.seed)


@dataclass
class StudyRun:
    id: str
    total: int
    spec: dict[str, Any] = field(default_factory=dict)
    samples: list[dict[str, float]] = field(default_factory=list)
    done: int = 0
    status: str = "running"  # running | done | cancelled | failed
    error: str | None = None
    partial: list[tuple[int, np.ndarray]] = field(default_factory=list)
    cancel: threading.Event = field(default_factory=threading.Event)
    lock: threading.Lock = field(default_factory=threading.Lock)


class StudyStore:
    """Finished studies in the same SQLite file as the scenarios (id: hash of the spec)."""

    def __init__(self, store: ScenarioStore):
        self.store = store
        store.create_table("CREATE TABLE IF NOT EXISTS studies (id TEXT PRIMARY KEY, spec TEXT NOT NULL,"
                           " results TEXT NOT NULL, created_at TEXT NOT NULL DEFAULT CURRENT_TIMESTAMP)")

    def put(self, sid: str, spec: dict[str, Any], results: dict[str, Any]) -> None:
        spec_json, results_json = canonical_json(spec), json.dumps(results, allow_nan=False)
        self.store.insert("INSERT OR IGNORE INTO studies (id, spec, results) VALUES (?, ?, ?)",
                          (sid, spec_json, results_json), len(spec_json) + len(results_json), "studies", sid)

    def get(self, sid: str) -> dict[str, Any] | None:
        row = self.store.fetch_one("SELECT spec, results FROM studies WHERE id = ?", (sid,))
        return None if row is None else {"spec": json.loads(row[0]), **json.loads(row[1])}


StudyId = Annotated[str, Path(pattern=r"^st[0-9a-f]{18}$", description="a study id from POST /api/studies")]


def results_json(samples: list[dict[str, float]], metrics: np.ndarray) -> dict[str, Any]:
    """Samples, metric columns (None where a sample was refused) and percentiles over the valid ones (SI,
    units listed); a finished study adds `refused`, the reasons for the first refused samples."""
    cols = {m: [None if not np.isfinite(v) else float(v) for v in metrics[:, j]] for j, m in enumerate(METRICS)}
    return {"samples": samples, "metrics": cols, "units": METRIC_UNITS,
            "percentiles": {m: percentiles(metrics[:, j]) for j, m in enumerate(METRICS)},
            "valid": int(np.isfinite(metrics[:, 0]).sum())}


MAX_KEPT_RUNS = 50


def prune(runs: dict[str, "StudyRun"]) -> None:
    """Forget the oldest finished runs beyond MAX_KEPT_RUNS (finished studies stay in SQLite)."""
    finished = [k for k, r in runs.items() if r.status != "running"]
    for k in finished[:max(0, len(runs) - MAX_KEPT_RUNS)]:
        del runs[k]


def study_router(store: ScenarioStore) -> APIRouter:
    r = APIRouter()
    studies = StudyStore(store)
    runs: dict[str, StudyRun] = {}
    starting = threading.Lock()
    streams = threading.BoundedSemaphore(MAX_STREAMS)

    def execute(run: StudyRun, spec_payload: dict[str, Any], base: dict[str, Any], samples: list[dict]) -> None:
        def on_chunk(start: int, res: np.ndarray) -> None:
            with run.lock:
                run.partial.append((start, res))
                run.done += len(res)
        try:
            address = spec_payload.get("executor_address")
            metrics = run_dask(base, samples, address, on_chunk=on_chunk, cancel=run.cancel) if address \
                else run_local(base, samples, on_chunk=on_chunk, cancel=run.cancel, threads=1)
            studies.put(run.id, spec_payload, {**results_json(samples, metrics),
                                               "refused": refusal_reasons(base, samples, metrics)})
            run.status = "done"
        except StudyCancelled:
            run.status = "cancelled"
        except Exception as exc:  # reported to the client, never a silent result
            run.status, run.error = "failed", str(exc)

    @r.post("/api/studies")
    def start(spec: StudySpec) -> dict[str, Any]:
        """Start a grid or Monte Carlo study; the id is the hash of the spec (same spec, same id)."""
        scenario, name = scenario_of(spec)
        samples = samples_of(spec)
        payload = {"schema_version": SCHEMA_VERSION, "preset": name, "params": scenario.model_dump(),
                   "kind": spec.kind, "grid": [a.model_dump() for a in spec.grid],
                   "monte_carlo": spec.monte_carlo.model_dump() if spec.monte_carlo else None, "title": spec.title}
        sid = "st" + scenario_id(payload)[:18]
        address = os.environ.get("FLIPFLOW_DASK_SCHEDULER") or None
        with starting:
            active = runs.get(sid)
            if studies.get(sid) is None and (active is None or active.status in ("cancelled", "failed")):
                if sum(r.status == "running" for r in runs.values()) >= MAX_RUNNING:
                    raise ApiError(503, "two studies are already running; retry when one has finished",
                                   headers={"Retry-After": "5"})
                run = StudyRun(sid, len(samples), payload, samples)
                runs[sid] = run
                prune(runs)
                threading.Thread(target=execute, args=(run, {**payload, "executor_address": address},
                                                       scenario.model_dump(), samples), daemon=True).start()
        return {"id": sid, "url": f"/?study={sid}", "total": len(samples),
                "executor": "dask" if address else "local"}

    def status_of(sid: str) -> dict[str, Any]:
        stored = studies.get(sid)
        if stored is not None:
            return {"id": sid, "status": "done", "done": len(stored["samples"]), "total": len(stored["samples"])}
        run = runs.get(sid)
        if run is None:
            raise ApiError(404, f"no study with id {sid!r}")
        return {"id": sid, "status": run.status, "done": run.done, "total": run.total, "error": run.error}

    @r.get("/api/studies/{sid}")
    def get(sid: StudyId) -> dict[str, Any]:
        """The study's status and spec; its results once done, the finished part while running or cancelled."""
        stored = studies.get(sid)
        if stored is not None:
            spec = {k: v for k, v in stored["spec"].items() if k != "executor_address"}
            return {**status_of(sid), **stored, "spec": spec}
        status = status_of(sid)
        run = runs[sid]
        with run.lock:
            metrics = np.full((run.total, len(METRICS)), np.nan)
            for start, res in run.partial:
                metrics[start:start + len(res)] = res
        return {**status, "spec": run.spec, **{"partial": True}, **results_json(run.samples, metrics)}

    @r.get("/api/studies/{sid}/stream", response_class=StreamingResponse)
    def stream(sid: StudyId) -> StreamingResponse:
        """NDJSON: progress with the metrics of each finished chunk, until done, cancelled or failed."""
        status_of(sid)
        if not streams.acquire(blocking=False):
            raise ApiError(503, "too many study streams are open; retry shortly", headers={"Retry-After": "2"})
        slot = Slot(streams.release)

        def lines() -> Iterator[bytes]:
            try:
                yield from follow()
            finally:
                slot.release()

        def follow() -> Iterator[bytes]:
            sent = 0
            deadline = time.monotonic() + 3600
            while time.monotonic() < deadline:
                run = runs.get(sid)
                chunks: list[tuple[int, np.ndarray]] = []
                if run is not None:
                    with run.lock:
                        chunks, sent = run.partial[sent:], len(run.partial)
                for start, res in chunks:
                    rows = {m: [None if not np.isfinite(v) else float(v) for v in res[:, j]]
                            for j, m in enumerate(METRICS)}
                    yield (json.dumps({"kind": "partial", "start": start, "metrics": rows}) + "\n").encode()
                st = status_of(sid)
                yield (json.dumps({"kind": "progress", **st}) + "\n").encode()
                if st["status"] != "running":
                    return
                time.sleep(0.25)

        return SlotStreamingResponse(lines(), slot, media_type="application/x-ndjson")

    @r.post("/api/studies/{sid}/cancel")
    def cancel(sid: StudyId) -> dict[str, Any]:
        run = runs.get(sid)
        if run is None:
            status_of(sid)  # 404 for unknown ids; a finished study cannot be cancelled
            return {"id": sid, "status": "done"}
        run.cancel.set()
        return {"id": sid, "status": "cancelling"}

    return r
