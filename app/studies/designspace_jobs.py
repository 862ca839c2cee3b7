"""Design-space studies of the service: their samples, runs in threads (or on Dask), stored results (the
request models: `app.studies.study_specs`).

The routes (app/web/routes/designspace.py) translate HTTP into calls of `StudyRunner`.
"""

from __future__ import annotations

import json
import os
import threading
from dataclasses import dataclass, field
from typing import Any, Callable, Iterator

import numpy as np

from flipflow.core.designspace import (Distribution, StudyCancelled, grid_samples, monte_carlo_samples, percentiles,
                              refusal_reasons, run_dask, run_local)
from flipflow.core.metrics import METRIC_UNITS, METRICS
from flipflow.core.optimize import Constraint, Decision, Objective, check_problem, optimize, target_constraints
from flipflow.core.sensitivity import SOBOL_MAX_RUNS, field_distribution, run_sobol, run_tornado, sobol_samples
from flipflow.core.scenario import NUMERIC_FIELDS, Scenario, field_range

from ..api.errors import busy, unprocessable
from .jobs import Job, JobRunner, RunState
from .runs import BodyCache, EndedRuns, json_pieces
from .study_specs import MAX_SAMPLES, Optimize, Sobol, StudySpec
from ..api.service import Gate, resolve_request
from ..api.store import SCHEMA_VERSION, ScenarioStore, scenario_id
from ..api.targets_request import request_targets

MAX_RUNNING = 2  # studies computing at once; more answer 503
MAX_STREAMS = 16  # open progress streams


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
        # the same design the study's run_sobol draws (a study of kind sobol does not call this draw)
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
class StudyProgress:
    """A running study's own state (the job's `detail`): its samples, drawn in its thread, and the metrics of
    each finished chunk."""

    samples: list[dict[str, float]] = field(default_factory=list)
    partial: list[tuple[int, np.ndarray]] = field(default_factory=list)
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


def status_json(st: RunState) -> dict[str, Any]:
    """A study's status answer: id, status (running | done | cancelled | failed | interrupted), done, total
    and error (a done study names no error)."""
    out = {"id": st.id, "status": st.status, "done": st.done, "total": st.total, "error": st.error}
    return {k: v for k, v in out.items() if k != "error"} if st.status == "done" else out


class StudyRunner:
    """The study job kind: what a study computes (grid, Monte Carlo, Sobol', optimisation), how it is stored
    and how it reads; app/studies/jobs.py runs it. A finished study's encoded body is cached."""

    def __init__(self, store: ScenarioStore):
        self.store = store
        running = Gate(MAX_RUNNING, f"running studies, {MAX_RUNNING} at most", share=MAX_RUNNING)
        self.jobs = JobRunner(store, running, "study", store.study_total, (StudyCancelled,))
        self.bodies = BodyCache(BODY_CACHE_BYTES)
        self.reads = threading.BoundedSemaphore(MAX_LARGE_READS)

    @property
    def runs(self) -> dict[str, Job]:
        return self.jobs.runs

    @property
    def ended(self) -> EndedRuns:
        return self.jobs.ended

    def start(self, spec: StudySpec) -> dict[str, Any]:
        """Start a study; the id is the hash of the spec (same spec, same id). The cap and the cost are
        checked before anything is drawn; the samples are drawn in the study's thread."""
        payload, count, draw = study_payload(spec)
        total = count or evaluation_budget(spec)
        sid = "st" + scenario_id(payload)[:18]
        address = os.environ.get("FLIPFLOW_DASK_SCHEDULER") or None
        self.jobs.start(sid, payload, total, lambda job: self._compute(job, address, draw))
        return {"id": sid, "url": f"/?study={sid}", "total": total, "executor": "dask" if address else "local"}

    def _compute(self, job: Job, address: str | None, draw: Draw) -> None:
        job.detail = StudyProgress()
        compute = {"optimize": self._optimize, "sobol": self._sobol}.get(job.spec["kind"], self._sampled)
        results = compute(job, address, draw)
        self.store.put_study(job.id, {**job.spec, "executor_address": address}, results)
        body = self._stored_body(job.id)  # encoded here, once: a read of the finished study only sends bytes
        if body is not None:
            self.bodies.put(job.id, body)

    @staticmethod
    def _chunk_done(job: Job) -> Callable[[int, np.ndarray], None]:
        def on_chunk(start: int, res: np.ndarray) -> None:
            with job.detail.lock:
                job.detail.partial.append((start, res))
                job.done += len(res)
        return on_chunk

    def _sampled(self, job: Job, address: str | None, draw: Draw) -> dict[str, Any]:
        """Grid and Monte Carlo: every sample's metrics, chunk by chunk (streamed as partials)."""
        job.detail.samples = samples = draw()
        base, on_chunk = job.spec["params"], self._chunk_done(job)
        metrics = run_dask(base, samples, address, on_chunk=on_chunk, cancel=job.cancel) if address \
            else run_local(base, samples, on_chunk=on_chunk, cancel=job.cancel, threads=1)
        return {**results_json(samples, metrics), "refused": refusal_reasons(base, samples, metrics)}

    def _sobol(self, job: Job, address: str | None, draw: Draw) -> dict[str, Any]:
        """Sobol' indices through the core's one pipeline (its design is this study's samples), and a tornado."""
        spec, base = Sobol(**job.spec["sobol"]), job.spec["params"]
        dists = sobol_dists(spec)

        def on_design(samples: list[dict[str, float]]) -> None:
            job.detail.samples = samples
        result = run_sobol(base, dists, spec.n, spec.seed, spec.second_order, address, on_chunk=self._chunk_done(job),
                           cancel=job.cancel, threads=1, on_design=on_design)
        tornado = run_tornado(base, [d.field for d in dists], {d.field: d for d in dists}, address=address, threads=1)
        return {"total": result.n_samples, "valid": result.valid, "sobol": result.to_dict(),
                "tornado": tornado.to_dict(), "units": METRIC_UNITS}

    def _optimize(self, job: Job, address: str | None, draw: Draw) -> dict[str, Any]:
        """The search; the best design and the front's points are stored as scenarios (share links)."""
        spec = Optimize(**job.spec["optimize"])
        decisions, objectives, constraints = optimize_problem(spec)
        base = Scenario.model_validate(job.spec["params"])

        def on_progress(evaluations: int) -> None:
            job.done = min(evaluations, job.total)
        res = optimize(base, decisions, objectives, constraints, spec.seed, spec.popsize, spec.maxiter, address,
                       threads=1, cancel=job.cancel, on_progress=on_progress).to_dict()
        preset = job.spec["preset"]
        if res["params"] is not None:
            res["url"] = self._share(preset, res["params"], f"optimised design ({job.id})")
        for point in res["front"]:
            point["url"] = self._share(preset, point["params"], f"Pareto point ({job.id})")
        return {"total": job.total, "valid": res["evaluations"], "optimize": res}

    def _share(self, preset: str, params: dict[str, Any], title: str) -> str:
        payload = {"schema_version": SCHEMA_VERSION, "preset": preset, "params": params, "title": title, "view": {}}
        return f"/s/{self.store.put(payload)}"

    def status(self, sid: str) -> dict[str, Any]:
        """id, status (running | done | cancelled | failed | interrupted), done, total and error: light."""
        return status_json(self.jobs.state(sid))

    def body(self, sid: str) -> bytes:
        """GET /api/studies/<id> as JSON bytes: a finished study's results (encoded once, then cached), the
        finished part of a running one, or the status of a failed or cancelled one. Building a large body
        holds one of MAX_LARGE_READS places (503 beyond)."""
        cached = self.bodies.get(sid)
        if cached is not None:
            return cached
        st = self.jobs.state(sid)
        if st.status not in ("running", "done"):
            return json.dumps(status_json(st)).encode()
        if not self.reads.acquire(blocking=False):
            raise busy("too many large study reads at once; retry shortly", 2)
        try:
            if st.job is not None:
                return "".join(json_pieces(self._running(st))).encode()
            stored = self._stored_body(sid)
            if stored is None:  # no longer stored (removed from the store since)
                return json.dumps(self.status(sid)).encode()
            self.bodies.put(sid, stored)
            return stored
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

    @staticmethod
    def _running(st: RunState) -> dict[str, Any]:
        """The status, spec and finished part of a running study."""
        job, progress = st.job, st.job.detail
        out = {**status_json(st), "spec": job.spec, "partial": True}
        if progress is None or not progress.samples:  # an optimisation (its designs are known when it ends)
            return out
        with progress.lock:
            metrics = np.full((job.total, len(METRICS)), np.nan)
            for start, res in progress.partial:
                metrics[start:start + len(res)] = res
        return {**out, **results_json(progress.samples, metrics)}

    def get(self, sid: str) -> dict[str, Any]:
        """The study's body decoded (see `body`)."""
        return json.loads(self.body(sid))

    def follow(self, sid: str) -> Iterator[dict[str, Any]]:
        """Progress lines with the metrics of each finished chunk, until done, cancelled or failed."""
        seen = {"chunks": 0, "rows": 0}

        def lines(st: RunState) -> Iterator[dict[str, Any]]:
            if st.job is not None and st.job.detail is not None:
                with st.job.detail.lock:
                    chunks = st.job.detail.partial[seen["chunks"]:]
                    seen["chunks"] += len(chunks)
                for start, res in chunks:
                    seen["rows"] += len(res)
                    yield {"kind": "partial", "start": start, "metrics": metric_rows(res)}
            if st.status == "done" and seen["rows"] < st.total:  # ended before this stream saw its last chunks
                metrics = self.store.study_metrics(sid)
                if metrics is not None:
                    yield {"kind": "partial", "start": 0, "metrics": metrics}
            yield {"kind": "progress", **status_json(st)}
        return self.jobs.follow(sid, lines)

    def cancel(self, sid: str) -> dict[str, Any]:
        st = self.jobs.cancel(sid)  # 404 for unknown ids; an ended run stays as it ended
        return {"id": sid, "status": "cancelling" if st.job is not None else st.status}
