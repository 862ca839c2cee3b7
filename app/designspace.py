"""Design-space studies of the service: specs, their samples, runs in threads (or on Dask), stored results.

The routes (app/routes/designspace.py) translate HTTP into calls of `StudyRunner`.
"""

from __future__ import annotations

import os
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Iterator, Literal, Optional

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from core.designspace import (METRIC_UNITS, METRICS, Distribution, StudyCancelled, grid_samples, refusal_reasons,
                              monte_carlo_samples, percentiles, run_dask, run_local)
from core.scenario import NUMERIC_FIELDS, field_range

from .errors import ApiError, busy, unprocessable
from .schemas import ScenarioRequest
from .service import resolve_request
from .store import SCHEMA_VERSION, ScenarioStore, scenario_id

MAX_SAMPLES = 20_000
MAX_RUNNING = 2  # studies computing at once; more answer 503
MAX_STREAMS = 16  # open progress streams
STRICT = ConfigDict(extra="forbid", allow_inf_nan=False)


class GridAxis(BaseModel):
    model_config = STRICT
    field: str = Field(..., max_length=64)
    min: float
    max: float
    n: int = Field(11, ge=2, le=201)  # LIMITS["grid_points_per_axis"]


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


STUDY_ID_PATTERN = r"^st[0-9a-f]{18}$"
LIMITS = {"grid_axes": 3, "grid_points_per_axis": 201, "study_samples": MAX_SAMPLES, "mc_fields": 10,
          "studies_running": MAX_RUNNING}


def results_json(samples: list[dict[str, float]], metrics: np.ndarray) -> dict[str, Any]:
    """Samples, metric columns (None where a sample was refused) and percentiles over the valid ones (SI,
    units listed); a finished study adds `refused`, the reasons for the first refused samples."""
    cols = {m: [None if not np.isfinite(v) else float(v) for v in metrics[:, j]] for j, m in enumerate(METRICS)}
    return {"samples": samples, "metrics": cols, "units": METRIC_UNITS,
            "percentiles": {m: percentiles(metrics[:, j]) for j, m in enumerate(METRICS)},
            "valid": int(np.isfinite(metrics[:, 0]).sum())}


MAX_KEPT_RUNS = 50
STREAM_POLL_S = 0.25
STREAM_MAX_S = 3600.0


def study_payload(spec: StudySpec) -> tuple[dict[str, Any], list[dict[str, float]]]:
    """The stored spec (resolved scenario, kind, axes or distributions) and its samples."""
    scenario, name = resolve_request(spec)
    samples = samples_of(spec)
    payload = {"schema_version": SCHEMA_VERSION, "preset": name, "params": scenario.model_dump(),
               "kind": spec.kind, "grid": [a.model_dump() for a in spec.grid],
               "monte_carlo": spec.monte_carlo.model_dump() if spec.monte_carlo else None, "title": spec.title}
    return payload, samples


def metric_rows(res: np.ndarray) -> dict[str, list[float | None]]:
    return {m: [None if not np.isfinite(v) else float(v) for v in res[:, j]] for j, m in enumerate(METRICS)}


class StudyRunner:
    """Starts studies (one per spec hash), follows and cancels them; finished ones live in the store."""

    def __init__(self, store: ScenarioStore):
        self.store = store
        self.runs: dict[str, StudyRun] = {}
        self._starting = threading.Lock()

    def start(self, spec: StudySpec) -> dict[str, Any]:
        """Start a grid or Monte Carlo study; the id is the hash of the spec (same spec, same id)."""
        payload, samples = study_payload(spec)
        sid = "st" + scenario_id(payload)[:18]
        address = os.environ.get("FLIPFLOW_DASK_SCHEDULER") or None
        with self._starting:
            active = self.runs.get(sid)
            if self.store.get_study(sid) is None and (active is None or active.status in ("cancelled", "failed")):
                if sum(r.status == "running" for r in self.runs.values()) >= MAX_RUNNING:
                    raise busy("two running studies; retry when one has finished", 5)
                run = StudyRun(sid, len(samples), payload, samples)
                self.runs[sid] = run
                prune(self.runs)
                threading.Thread(target=self._execute, args=(run, address), daemon=True).start()
        return {"id": sid, "url": f"/?study={sid}", "total": len(samples), "executor": "dask" if address else "local"}

    def _execute(self, run: StudyRun, address: str | None) -> None:
        def on_chunk(start: int, res: np.ndarray) -> None:
            with run.lock:
                run.partial.append((start, res))
                run.done += len(res)
        base = run.spec["params"]
        try:
            metrics = run_dask(base, run.samples, address, on_chunk=on_chunk, cancel=run.cancel) if address \
                else run_local(base, run.samples, on_chunk=on_chunk, cancel=run.cancel, threads=1)
            self.store.put_study(run.id, {**run.spec, "executor_address": address},
                                 {**results_json(run.samples, metrics),
                                  "refused": refusal_reasons(base, run.samples, metrics)})
            run.status = "done"
        except StudyCancelled:
            run.status = "cancelled"
        except Exception as exc:  # reported to the client, never a silent result
            run.status, run.error = "failed", str(exc)

    def status(self, sid: str) -> dict[str, Any]:
        stored = self.store.get_study(sid)
        if stored is not None:
            return {"id": sid, "status": "done", "done": len(stored["samples"]), "total": len(stored["samples"])}
        run = self.runs.get(sid)
        if run is None:
            raise ApiError(404, f"no study with id {sid!r}")
        return {"id": sid, "status": run.status, "done": run.done, "total": run.total, "error": run.error}

    def get(self, sid: str) -> dict[str, Any]:
        """The study's status and spec; its results once done, the finished part while running or cancelled."""
        stored = self.store.get_study(sid)
        if stored is not None:
            spec = {k: v for k, v in stored["spec"].items() if k != "executor_address"}
            return {**self.status(sid), **stored, "spec": spec}
        status = self.status(sid)
        run = self.runs[sid]
        with run.lock:
            metrics = np.full((run.total, len(METRICS)), np.nan)
            for start, res in run.partial:
                metrics[start:start + len(res)] = res
        return {**status, "spec": run.spec, "partial": True, **results_json(run.samples, metrics)}

    def follow(self, sid: str) -> Iterator[dict[str, Any]]:
        """Progress lines with the metrics of each finished chunk, until done, cancelled or failed."""
        sent = 0
        deadline = time.monotonic() + STREAM_MAX_S
        while time.monotonic() < deadline:
            run = self.runs.get(sid)
            chunks: list[tuple[int, np.ndarray]] = []
            if run is not None:
                with run.lock:
                    chunks, sent = run.partial[sent:], len(run.partial)
            for start, res in chunks:
                yield {"kind": "partial", "start": start, "metrics": metric_rows(res)}
            st = self.status(sid)
            yield {"kind": "progress", **st}
            if st["status"] != "running":
                return
            time.sleep(STREAM_POLL_S)

    def cancel(self, sid: str) -> dict[str, Any]:
        run = self.runs.get(sid)
        if run is None:
            self.status(sid)  # 404 for unknown ids; a finished study cannot be cancelled
            return {"id": sid, "status": "done"}
        run.cancel.set()
        return {"id": sid, "status": "cancelling"}


def prune(runs: dict[str, StudyRun]) -> None:
    """Forget the oldest finished runs beyond MAX_KEPT_RUNS (finished studies stay in SQLite)."""
    finished = [k for k, r in runs.items() if r.status != "running"]
    for k in finished[:max(0, len(runs) - MAX_KEPT_RUNS)]:
        del runs[k]
