"""Design-space studies of the service: specs, their samples, runs in threads (or on Dask), stored results.

The routes (app/routes/designspace.py) translate HTTP into calls of `StudyRunner`.
"""

from __future__ import annotations

import json
import os
import threading
import time
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator, Literal, Optional

import numpy as np
from pydantic import BaseModel, ConfigDict, Field

from flipflow.core.designspace import (Distribution, StudyCancelled, grid_samples, monte_carlo_samples, percentiles,
                              refusal_reasons, run_dask, run_local)
from flipflow.core.metrics import METRIC_UNITS, METRICS
from flipflow.core.optimize import Constraint, Decision, Objective, check_problem, optimize, target_constraints
from flipflow.core.sensitivity import SOBOL_MAX_RUNS, analyse, field_distribution, run_tornado, sobol_samples
from flipflow.core.scenario import NUMERIC_FIELDS, Scenario, field_range
from flipflow.core.targets import Targets

from .errors import ApiError, busy, unprocessable
from .runs import INTERRUPTED_REASON, BodyCache, EndedRun, EndedRuns, json_pieces
from .schemas import EXAMPLE_PRESET, EXAMPLE_STUDY_FIELD, EXAMPLE_STUDY_VALUES, ScenarioRequest, with_example
from .service import resolve_request
from .store import SCHEMA_VERSION, ScenarioStore, scenario_id
from .targets_request import request_targets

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


class SobolField(BaseModel):
    model_config = STRICT
    field: str = Field(..., max_length=64)
    dist: Literal["uniform", "normal", "loguniform"] = "uniform"
    a: float = Field(..., description="uniform/loguniform: LOW; normal: MEAN")
    b: float = Field(..., description="uniform/loguniform: HIGH; normal: STD (truncated to the field's range)")


class Sobol(BaseModel):
    """Sobol' indices: N base points (a power of 2), N·(D + 2) model runs (N·(2D + 2) with second order)."""

    model_config = STRICT
    n: int = Field(256, ge=2, le=SOBOL_MAX_RUNS)
    seed: int = Field(1, ge=0, le=2**32 - 1)
    second_order: bool = False
    fields: list[SobolField] = Field(..., min_length=1, max_length=20)


class Vary(BaseModel):
    model_config = STRICT
    field: str = Field(..., max_length=64)
    min: float
    max: float


class Goal(BaseModel):
    model_config = STRICT
    metric: str = Field(..., max_length=64)
    sense: Literal["maximize", "minimize", "target"]
    target: Optional[float] = None


class Limit(BaseModel):
    model_config = STRICT
    metric: str = Field(..., max_length=64)
    sense: Literal[">=", "<="]
    limit: float


class Optimize(BaseModel):
    """Constrained optimisation (differential evolution, seeded); two objectives give a Pareto front."""

    model_config = STRICT
    vary: list[Vary] = Field(..., min_length=1, max_length=10)
    objectives: list[Goal] = Field(..., min_length=1, max_length=2)
    constraints: list[Limit] = Field(default_factory=list, max_length=20)
    seed: int = Field(1, ge=0, le=2**32 - 1)
    popsize: int = Field(10, ge=2, le=50)
    maxiter: int = Field(30, ge=1, le=200)
    meet_targets: bool = Field(False, description="add every design target's pass band to the constraints")
    targets: Optional[Targets] = Field(None, description="the design targets meet_targets uses (SI; schema: "
                                                         "targets); unnamed ones keep their defaults")


class StudySpec(ScenarioRequest):
    model_config = with_example({"preset": EXAMPLE_PRESET, "kind": "grid", "title": "material mass, section 5",
                                 "grid": [{"field": EXAMPLE_STUDY_FIELD, "min": min(EXAMPLE_STUDY_VALUES),
                                           "max": max(EXAMPLE_STUDY_VALUES), "n": len(EXAMPLE_STUDY_VALUES)}]})
    kind: Literal["grid", "monte_carlo", "sobol", "optimize"]
    grid: list[GridAxis] = Field(default_factory=list, max_length=3)
    monte_carlo: Optional[MonteCarlo] = None
    sobol: Optional[Sobol] = None
    optimize: Optional[Optimize] = None
    title: Optional[str] = Field(None, max_length=200)


REQUESTS = {"studies_grid_axis": GridAxis, "studies_monte_carlo": MonteCarlo, "studies_sampled_field": SampledField,
            "studies_sobol": Sobol, "studies_sobol_field": SobolField, "studies_optimize": Optimize}  # schema: requests


def _check_field(name: str, where: str) -> tuple[float, float]:
    if name not in NUMERIC_FIELDS:
        raise unprocessable(where, f"{name!r} is not a numeric scenario field")
    return field_range(name)


def sobol_dists(spec: Sobol) -> list[Distribution]:
    """The Sobol' fields as distributions (a ValueError names the field and becomes a 422)."""
    if spec.n & (spec.n - 1):
        raise unprocessable("sobol.n", f"{spec.n} is not a power of 2 (the Sobol' sequence needs one)")
    try:
        return [field_distribution(f.field, f.dist, f.a, f.b) for f in spec.fields]
    except ValueError as exc:
        raise unprocessable("sobol.fields", str(exc)) from None


def optimize_problem(spec: Optimize) -> tuple[list[Decision], list[Objective], list[Constraint]]:
    """The optimisation's decisions, objectives and constraints, checked by the core (422 in its words)."""
    targets = target_constraints(request_targets(spec)) if spec.meet_targets else []
    problem = ([Decision(v.field, v.min, v.max) for v in spec.vary],
               [Objective(g.metric, g.sense, g.target) for g in spec.objectives],
               [Constraint(c.metric, c.sense, c.limit) for c in spec.constraints] + targets)
    try:
        check_problem(*problem)
    except ValueError as exc:
        raise unprocessable("optimize", str(exc)) from None
    return problem


Draw = Callable[[], list[dict[str, float]]]


def sample_plan(spec: StudySpec) -> tuple[int, Draw]:
    """How many samples a study spec has, validated against the fields' ranges and the limits, and how to
    draw them (later, in the study's thread; none for optimize: the search chooses its own)."""
    if spec.kind == "sobol":
        if spec.sobol is None:
            raise unprocessable("sobol", "required for kind sobol")
        dists, sobol = sobol_dists(spec.sobol), spec.sobol
        runs = sobol.n * (len(dists) * (2 if sobol.second_order else 1) + 2)
        if runs > SOBOL_MAX_RUNS:
            raise unprocessable("sobol.n", f"{runs} model runs exceed the limit of {SOBOL_MAX_RUNS}")
        return runs, lambda: sobol_samples(dists, sobol.n, sobol.seed, sobol.second_order)
    if spec.kind == "optimize":
        if spec.optimize is None:
            raise unprocessable("optimize", "required for kind optimize")
        optimize_problem(spec.optimize)
        return 0, list
    if spec.kind == "grid":
        if not 1 <= len(spec.grid) <= 3:
            raise unprocessable("grid", "give 1 to 3 grid axes")
        for a in spec.grid:
            lo, hi = _check_field(a.field, "grid.field")
            if not (lo <= a.min <= a.max <= hi):
                raise unprocessable("grid", f"{a.field}: need {lo:g} <= min <= max <= {hi:g}")
        total = int(np.prod([a.n for a in spec.grid]))
        if total > MAX_SAMPLES:
            raise unprocessable("grid", f"{total} samples exceed the limit of {MAX_SAMPLES}")
        return total, lambda: grid_samples([(a.field, np.linspace(a.min, a.max, a.n).tolist()) for a in spec.grid])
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
    mc = spec.monte_carlo
    return mc.n, lambda: monte_carlo_samples(dists, mc.n, mc.seed)


def samples_of(spec: StudySpec) -> list[dict[str, float]]:
    """The sample overrides of a study spec, validated and drawn."""
    return sample_plan(spec)[1]()


@dataclass
class StudyRun:
    """A running study (an ended one is in the store, or an `EndedRun`)."""

    id: str
    total: int
    spec: dict[str, Any] = field(default_factory=dict)
    samples: list[dict[str, float]] = field(default_factory=list)  # drawn in the study's thread
    done: int = 0
    partial: list[tuple[int, np.ndarray]] = field(default_factory=list)
    cancel: threading.Event = field(default_factory=threading.Event)
    lock: threading.Lock = field(default_factory=threading.Lock)


STUDY_ID_PATTERN = r"^st[0-9a-f]{18}$"
LIMITS = {"grid_axes": 3, "grid_points_per_axis": 201, "study_samples": MAX_SAMPLES, "mc_fields": 10,
          "studies_running": MAX_RUNNING, "sobol_runs": SOBOL_MAX_RUNS}


def results_json(samples: list[dict[str, float]], metrics: np.ndarray) -> dict[str, Any]:
    """Samples, metric columns (None where a sample was refused) and percentiles over the valid ones (SI,
    units listed); a finished study adds `refused`, the reasons for the first refused samples."""
    cols = {m: [None if not np.isfinite(v) else float(v) for v in metrics[:, j]] for j, m in enumerate(METRICS)}
    return {"samples": samples, "metrics": cols, "units": METRIC_UNITS,
            "percentiles": {m: percentiles(metrics[:, j]) for j, m in enumerate(METRICS)},
            "valid": int(np.isfinite(metrics[:, 0]).sum())}


BODY_CACHE_BYTES = 64 * 1024 * 1024  # encoded bodies of finished studies kept in memory
MAX_LARGE_READS = 2  # study bodies built at once; more answer 503
STREAM_POLL_S = 0.25
STREAM_MAX_S = 3600.0


def study_payload(spec: StudySpec) -> tuple[dict[str, Any], int, Draw]:
    """The stored spec (resolved scenario, kind, axes or distributions), its sample count and how to draw them."""
    scenario, name = resolve_request(spec)
    count, draw = sample_plan(spec)
    payload = {"schema_version": SCHEMA_VERSION, "preset": name, "params": scenario.model_dump(),
               "kind": spec.kind, "grid": [a.model_dump() for a in spec.grid],
               "monte_carlo": spec.monte_carlo.model_dump() if spec.monte_carlo else None, "title": spec.title}
    for kind in ("sobol", "optimize"):  # only where given, so that the ids of grid and Monte Carlo studies stay
        if getattr(spec, kind) is not None:
            payload[kind] = getattr(spec, kind).model_dump()
    if spec.optimize is not None:  # the targets only where used, so that earlier optimisations keep their ids
        payload["optimize"] = spec.optimize.model_dump(exclude={"meet_targets", "targets"}) | (
            {"meet_targets": True, "targets": spec.optimize.targets and spec.optimize.targets.model_dump(
                mode="json", by_alias=True, exclude_unset=True)} if spec.optimize.meet_targets else {})
    return payload, count, draw


def evaluation_budget(spec: StudySpec) -> int:
    """At most this many designs an optimisation evaluates: popsize·D per generation, plus the first."""
    o = spec.optimize
    return o.popsize * len(o.vary) * (o.maxiter + 1) if o is not None else 0


def metric_rows(res: np.ndarray) -> dict[str, list[float | None]]:
    return {m: [None if not np.isfinite(v) else float(v) for v in res[:, j]] for j, m in enumerate(METRICS)}


class StudyRunner:
    """Starts studies (one per spec hash), follows and cancels them. Only running studies are held in
    memory (`runs`); a finished one lives in the store (its encoded body cached), a failed or cancelled
    one in `ended` as id, status, reason and counts."""

    def __init__(self, store: ScenarioStore):
        self.store = store
        self.runs: dict[str, StudyRun] = {}
        self.ended = EndedRuns()
        self.bodies = BodyCache(BODY_CACHE_BYTES)
        self.reads = threading.BoundedSemaphore(MAX_LARGE_READS)
        self._starting = threading.Lock()

    def start(self, spec: StudySpec) -> dict[str, Any]:
        """Start a study; the id is the hash of the spec (same spec, same id). The cap and the cost are
        checked before anything is drawn; the samples are drawn in the study's thread."""
        payload, count, draw = study_payload(spec)
        total = count or evaluation_budget(spec)
        sid = "st" + scenario_id(payload)[:18]
        address = os.environ.get("FLIPFLOW_DASK_SCHEDULER") or None
        with self._starting:
            if sid not in self.runs and self.store.study_total(sid) is None:
                if len(self.runs) >= MAX_RUNNING:
                    raise busy("two running studies; retry when one has finished", 5)
                run = StudyRun(sid, total, payload)
                self.ended.forget(sid)
                self.runs[sid] = run
                self.store.run_started(sid)
                threading.Thread(target=self._execute, args=(run, address, draw), daemon=True).start()
        return {"id": sid, "url": f"/?study={sid}", "total": total, "executor": "dask" if address else "local"}

    def _execute(self, run: StudyRun, address: str | None, draw: Draw) -> None:
        status, error = "done", None
        try:
            run.samples = draw()
            kind = run.spec["kind"]
            results = self._optimize(run, address) if kind == "optimize" else self._sampled(run, address)
            self.store.put_study(run.id, {**run.spec, "executor_address": address}, results)
        except StudyCancelled:
            status = "cancelled"
        except Exception as exc:  # reported to the client, never a silent result
            status, error = "failed", str(exc)
        finally:
            if status != "done":
                self.ended.add(EndedRun(run.id, status, error, run.done, run.total))
            self.runs.pop(run.id, None)
            self.store.run_ended(run.id)

    def _sampled(self, run: StudyRun, address: str | None) -> dict[str, Any]:
        """Grid, Monte Carlo and Sobol' runs: every sample's metrics, chunk by chunk (streamed as partials)."""
        def on_chunk(start: int, res: np.ndarray) -> None:
            with run.lock:
                run.partial.append((start, res))
                run.done += len(res)
        base = run.spec["params"]
        metrics = run_dask(base, run.samples, address, on_chunk=on_chunk, cancel=run.cancel) if address \
            else run_local(base, run.samples, on_chunk=on_chunk, cancel=run.cancel, threads=1)
        refused = refusal_reasons(base, run.samples, metrics)
        if run.spec["kind"] != "sobol":
            return {**results_json(run.samples, metrics), "refused": refused}
        spec = Sobol(**run.spec["sobol"])
        dists = sobol_dists(spec)
        indices = analyse(dists, spec.n, spec.seed, metrics, spec.second_order).to_dict()
        tornado = run_tornado(base, [d.field for d in dists], {d.field: d for d in dists}, address=address, threads=1)
        return {"total": len(run.samples), "valid": indices["valid"], "sobol": {**indices, "refused": refused},
                "tornado": tornado.to_dict(), "units": METRIC_UNITS}

    def _optimize(self, run: StudyRun, address: str | None) -> dict[str, Any]:
        """The search; the best design and the front's points are stored as scenarios (share links)."""
        spec = Optimize(**run.spec["optimize"])
        decisions, objectives, constraints = optimize_problem(spec)
        base = Scenario.model_validate(run.spec["params"])

        def on_progress(evaluations: int) -> None:
            run.done = min(evaluations, run.total)
        res = optimize(base, decisions, objectives, constraints, spec.seed, spec.popsize, spec.maxiter, address,
                       threads=1, cancel=run.cancel, on_progress=on_progress).to_dict()
        preset = run.spec["preset"]
        if res["params"] is not None:
            res["url"] = self._share(preset, res["params"], f"optimised design ({run.id})")
        for point in res["front"]:
            point["url"] = self._share(preset, point["params"], f"Pareto point ({run.id})")
        return {"total": run.total, "valid": res["evaluations"], "optimize": res}

    def _share(self, preset: str, params: dict[str, Any], title: str) -> str:
        payload = {"schema_version": SCHEMA_VERSION, "preset": preset, "params": params, "title": title, "view": {}}
        return f"/s/{self.store.put(payload)}"

    def status(self, sid: str) -> dict[str, Any]:
        """id, status (running | done | cancelled | failed), done, total and error: light, nothing decoded."""
        run = self.runs.get(sid)
        if run is not None:
            return {"id": sid, "status": "running", "done": run.done, "total": run.total, "error": None}
        total = self.store.study_total(sid)
        if total is not None:
            return {"id": sid, "status": "done", "done": total, "total": total}
        ended = self.ended.get(sid)
        if ended is None and self.store.interrupted(sid):
            return {"id": sid, "status": "interrupted", "done": 0, "total": 0, "error": INTERRUPTED_REASON}
        if ended is None:
            raise ApiError(404, f"no study with id {sid!r}")
        return ended.to_dict()

    def body(self, sid: str) -> bytes:
        """GET /api/studies/<id> as JSON bytes: a finished study's results (encoded once, then cached), the
        finished part of a running one, or the status of a failed or cancelled one. Building a large body
        holds one of MAX_LARGE_READS places (503 beyond)."""
        cached = self.bodies.get(sid)
        if cached is not None:
            return cached
        if sid not in self.runs and self.store.study_total(sid) is None:
            return json.dumps(self.status(sid)).encode()
        if not self.reads.acquire(blocking=False):
            raise busy("too many large study reads at once; retry shortly", 2)
        try:
            stored = self._stored_body(sid)
            if stored is not None:
                self.bodies.put(sid, stored)
                return stored
            return "".join(json_pieces(self._running(sid))).encode()
        finally:
            self.reads.release()

    def _stored_body(self, sid: str) -> bytes | None:
        """A stored study's body, spliced from the stored JSON texts without decoding the results."""
        got = self.store.study_text(sid)
        if got is None:
            return None
        spec_text, results_text, total, names_total = got
        spec = {k: v for k, v in json.loads(spec_text).items() if k != "executor_address"}
        head = {"id": sid, "status": "done", "done": total, **({} if names_total else {"total": total})}
        inner = results_text.strip()[1:-1].strip()
        return ("".join(json_pieces(head))[:-1] + "," + inner + ("," if inner else "") + '"spec":'
                + json.dumps(spec, allow_nan=False) + "}").encode()

    def _running(self, sid: str) -> dict[str, Any]:
        """The status, spec and finished part of a running study (only the status once it has ended)."""
        run = self.runs.get(sid)
        status = self.status(sid)
        if run is None:
            return status
        if not run.samples:  # an optimisation (its designs are known when it ends), or samples not yet drawn
            return {**status, "spec": run.spec, "partial": True}
        with run.lock:
            metrics = np.full((run.total, len(METRICS)), np.nan)
            for start, res in run.partial:
                metrics[start:start + len(res)] = res
        return {**status, "spec": run.spec, "partial": True, **results_json(run.samples, metrics)}

    def get(self, sid: str) -> dict[str, Any]:
        """The study's body decoded (see `body`)."""
        return json.loads(self.body(sid))

    def follow(self, sid: str) -> Iterator[dict[str, Any]]:
        """Progress lines with the metrics of each finished chunk, until done, cancelled or failed."""
        sent = rows = 0
        deadline = time.monotonic() + STREAM_MAX_S
        while time.monotonic() < deadline:
            run = self.runs.get(sid)
            chunks: list[tuple[int, np.ndarray]] = []
            if run is not None:
                with run.lock:
                    chunks, sent = run.partial[sent:], len(run.partial)
            for start, res in chunks:
                rows += len(res)
                yield {"kind": "partial", "start": start, "metrics": metric_rows(res)}
            st = self.status(sid)
            if st["status"] == "done" and rows < st["total"]:  # ended before this stream saw its last chunks
                metrics = self.store.study_metrics(sid)
                if metrics is not None:
                    yield {"kind": "partial", "start": 0, "metrics": metrics}
            yield {"kind": "progress", **st}
            if st["status"] != "running":
                return
            time.sleep(STREAM_POLL_S)

    def cancel(self, sid: str) -> dict[str, Any]:
        run = self.runs.get(sid)
        if run is None:
            return {"id": sid, "status": self.status(sid)["status"]}  # 404 for unknown ids; an ended run stays
        run.cancel.set()
        return {"id": sid, "status": "cancelling"}
