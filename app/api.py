"""HTTP routes: thin translations between requests and core calls."""

from __future__ import annotations

import json
import math
import threading
import time
from typing import Any, Callable, Iterator

import numpy as np
from fastapi import APIRouter, Request
from fastapi.responses import JSONResponse, StreamingResponse
from pydantic import ValidationError

from core.checks import (RUNUP_MAX_EVALUATIONS, CheckLimits, RunUpFailed, WindowLimits, operating_window, run_up,
                         run_up_evaluations)
from core.harmonic import ModelNotFinite
from core.impact import QuadratureTooLarge
from core.model import FlipFlowModel
from core.scenario import (NUMERIC_FIELDS, Scenario, UnknownPreset, default_preset_name, field_range, presets,
                           resolve)
from core.steady import FeedbackNotConverged
from core.study import iter_study
from core.transient import from_rest

from . import schemas as S
from .schemas import ScenarioRequest  # noqa: F401  (re-exported for app.studies)
from .errors import field_errors
from .security import bounded_error_body
from .serialize import (MM_PER_M, NotFinite, ensure_finite, hz, series_json, solve_json, solve_response,
                        springs_json, sweep_block_json)
from .store import SCHEMA_VERSION, ScenarioStore, StoreRefused

MODEL_ERRORS = (ModelNotFinite, QuadratureTooLarge, FeedbackNotConverged, NotFinite, RunUpFailed)
NDJSON = "application/x-ndjson"


class ApiError(Exception):
    def __init__(self, status: int, message: str, detail: list[dict[str, str]] | None = None,
                 headers: dict[str, str] | None = None):
        super().__init__(message)
        self.status, self.message, self.detail, self.headers = status, message, detail or [], headers


def unprocessable(field: str, reason: str) -> ApiError:
    return ApiError(422, f"{field}: {reason}", [{"field": field, "reason": reason}])


class HeavyGate:
    """At most n heavy requests at once; the next one gets 503 with Retry-After."""

    def __init__(self, n: int):
        self._sem = threading.BoundedSemaphore(n)

    def enter(self) -> None:
        if not self._sem.acquire(blocking=False):
            raise ApiError(503, "the server is busy with other computations; retry shortly",
                           headers={"Retry-After": "2"})

    def leave(self) -> None:
        self._sem.release()


def scenario_of(req: S.ScenarioRequest) -> tuple[Scenario, str]:
    """Resolve preset + overrides, or raise a 422 naming the field."""
    name = req.preset or default_preset_name()
    try:
        return resolve(name, req.params), name
    except UnknownPreset:
        raise unprocessable("preset", f"unknown preset {name!r}; one of {', '.join(presets())}") from None
    except ValidationError as exc:
        items = field_errors(exc)
        raise ApiError(422, "; ".join(f"{i['field']}: {i['reason']}" for i in items), items) from None


def run_model(fn: Callable[[], Any]) -> Any:
    """Call the core; model failures on valid input become 422 with the reason."""
    try:
        return fn()
    except MODEL_ERRORS as exc:
        raise unprocessable("scenario", str(exc)) from None


def frequency_grid(f_min_hz: float, f_max_hz: float, n: int) -> np.ndarray:
    if f_max_hz <= f_min_hz:
        raise unprocessable("f_max_hz", f"must exceed f_min_hz ({f_min_hz:g})")
    return np.linspace(f_min_hz, f_max_hz, n)


STREAM_TIMEOUT_S = 120.0  # a stream that computes longer than this stops with an error line


class Slot:
    """One held place of a limited resource (the heavy gate, the study streams), released exactly once."""

    def __init__(self, release: Callable[[], None]):
        self._release, self._held, self._lock = release, True, threading.Lock()

    def release(self) -> None:
        with self._lock:
            if self._held:
                self._held = False
                self._release()


class SlotStreamingResponse(StreamingResponse):
    """A stream that gives its gate slot back when the response ends, also on a client disconnect
    (the body generator itself may only be closed later by the garbage collector)."""

    def __init__(self, content: Any, slot: Slot, **kw: Any):
        super().__init__(content, **kw)
        self.slot = slot

    async def __call__(self, scope: Any, receive: Any, send: Any) -> None:
        try:
            await super().__call__(scope, receive, send)
        finally:
            self.slot.release()


def ndjson_stream(first: dict[str, Any], rest: Iterator[dict[str, Any]], slot: Slot) -> StreamingResponse:
    """Stream `first` (already computed, so errors before it are proper 4xx) then `rest`, line by line.

    The computation advances only as the client reads, so a client that disconnects stops it."""

    def lines() -> Iterator[bytes]:
        deadline = time.monotonic() + STREAM_TIMEOUT_S
        try:
            yield (json.dumps(first, allow_nan=False) + "\n").encode()
            for item in rest:
                yield (json.dumps(item, allow_nan=False) + "\n").encode()
                if time.monotonic() > deadline:
                    yield (json.dumps({"error": f"stopped after {STREAM_TIMEOUT_S:g} s"}) + "\n").encode()
                    return
        except MODEL_ERRORS as exc:
            yield (json.dumps({"error": str(exc)}) + "\n").encode()
        finally:
            slot.release()

    return SlotStreamingResponse(lines(), slot, media_type=NDJSON)


def guarded_stream(gate: HeavyGate, make: Callable[[], Iterator[dict[str, Any]]]) -> StreamingResponse:
    """Enter the gate, compute the first line eagerly, stream the rest."""
    gate.enter()
    slot = Slot(gate.leave)
    try:
        it = make()
        first = run_model(lambda: next(it))
    except BaseException:
        slot.release()
        raise
    return ndjson_stream(first, it, slot)


def build_router(store: ScenarioStore, gate: HeavyGate, viewer_info: Callable[..., dict[str, Any]],
                 stream_timeout_s: float = STREAM_TIMEOUT_S) -> APIRouter:
    global STREAM_TIMEOUT_S
    STREAM_TIMEOUT_S = stream_timeout_s
    r = APIRouter()

    @r.get("/healthz")
    async def healthz() -> dict[str, str]:
        return {"status": "ok"}

    @r.get("/api/presets", response_model=S.PresetsResponse)
    def list_presets() -> dict[str, Any]:
        fields = {}
        for name, f in Scenario.model_fields.items():
            info: dict[str, Any] = {"description": f.description}
            if name in NUMERIC_FIELDS:
                info["min"], info["max"] = field_range(name)
            else:
                info["choices"] = list(f.annotation.__args__)
            fields[name] = info
        return {
            "default": default_preset_name(),
            "presets": [{"name": p.name, "title": p.title, "description": p.description,
                         "params": p.scenario.model_dump(), "provenance": p.provenance} for p in presets().values()],
            "fields": fields,
        }

    @r.post("/api/solve", response_model=S.SolveResponse)
    def solve(req: S.SolveRequest) -> dict[str, Any]:
        scenario, name = scenario_of(req)
        limits = CheckLimits(req.checks.resonance_margin, req.checks.rubber_height_m,
                             req.checks.allowed_shear_strain, req.checks.allowed_compression_strain)

        return run_model(lambda: solve_response(scenario, name, limits))

    @r.post("/api/window")
    def window(req: S.WindowRequest) -> dict[str, Any]:
        """Operating window: speeds where the amplitudes with impact meet the limits, away from resonance."""
        scenario, _ = scenario_of(req)
        freqs = frequency_grid(req.f_min_hz, req.f_max_hz, req.n_points)
        if req.main_amplitude_max_mm < req.main_amplitude_min_mm:
            raise unprocessable("main_amplitude_max_mm", f"must not be below main_amplitude_min_mm "
                                                         f"({req.main_amplitude_min_mm:g})")
        limits = WindowLimits(req.main_amplitude_min_mm / MM_PER_M, req.main_amplitude_max_mm / MM_PER_M,
                              req.relative_amplitude_max_mm / MM_PER_M, req.resonance_margin)
        gate.enter()
        try:
            model = FlipFlowModel(scenario)
            w = run_model(lambda: operating_window(model, 2 * math.pi * freqs, limits))
        finally:
            gate.leave()
        return ensure_finite({
            "limits": {"main_amplitude_min_mm": req.main_amplitude_min_mm,
                       "main_amplitude_max_mm": req.main_amplitude_max_mm,
                       "relative_amplitude_max_mm": req.relative_amplitude_max_mm,
                       "resonance_margin": req.resonance_margin},
            "natural_frequencies_hz": hz(model.run_modal().natural_frequencies_rad_s).tolist(),
            "f_hz": freqs.tolist(), "main_amplitude_mm": (w.main_amplitude * MM_PER_M).tolist(),
            "relative_amplitude_mm": (w.relative_amplitude * MM_PER_M).tolist(),
            "resonance_clear": w.resonance_clear.tolist(), "inside": w.inside.tolist(),
            "recommended_hz": None if w.recommended is None else w.recommended / (2 * math.pi),
            "recommended_rpm": None if w.recommended is None else w.recommended * 60 / (2 * math.pi),
        })

    @r.post("/api/runup")
    def runup(req: S.RunUpRequest) -> dict[str, Any]:
        """Run-up or run-down through the resonances (solve_ivp), peaks and transmitted force."""
        scenario, _ = scenario_of(req)
        model = FlipFlowModel(scenario)
        refuse_costly_run_up(model, req)
        gate.enter()
        try:
            res = run_up(model, req.ramp_time_s, req.direction, req.with_impact,
                         req.settle_time_s, req.points)
        except RunUpFailed as exc:  # the integration's budget or failure: the ramp is what to change
            raise unprocessable("ramp_time_s", f"{exc}; shorten ramp_time_s or settle_time_s") from None
        except MODEL_ERRORS as exc:
            raise unprocessable("scenario", str(exc)) from None
        finally:
            gate.leave()
        return ensure_finite({
            "t_s": res.t.tolist(), "speed_rpm": (res.omega * 60 / (2 * math.pi)).tolist(),
            "series": series_json(res.q), "transmitted_vertical_N": res.transmitted_vertical.tolist(),
            "peak_amplitude": {k: v * (1 if k == "phi" else MM_PER_M) for k, v in res.peak_amplitude.items()},
            "peak_speed_rpm": {k: v * 60 / (2 * math.pi) for k, v in res.peak_speed.items()},
            "peak_transmitted_vertical_N": res.peak_transmitted,
            "peak_transmitted_vertical_speed_rpm": float(
                res.omega[int(np.argmax(np.abs(res.transmitted_vertical)))] * 60 / (2 * math.pi)),
            "with_impact": res.with_impact,
            "direction": res.direction,
        })

    @r.post("/api/sweep", response_class=StreamingResponse,
            responses={200: {"content": {NDJSON: {}}, "description": "one line per block of frequencies"}})
    def sweep(req: S.SweepRequest) -> StreamingResponse:
        scenario, _ = scenario_of(req)
        freqs = frequency_grid(req.f_min_hz, req.f_max_hz, req.n_points)

        def lines() -> Iterator[dict[str, Any]]:
            model = FlipFlowModel(scenario, req.samples_per_period)
            for block in model.iter_sweep(2 * math.pi * freqs, req.block, req.with_impact):
                yield sweep_block_json(block)
            yield {"done": True, "natural_frequencies_hz": hz(model.run_modal().natural_frequencies_rad_s).tolist(),
                   "operating_frequency_hz": scenario.speed_rpm / 60.0}

        return guarded_stream(gate, lines)

    @r.post("/api/time", response_class=StreamingResponse,
            responses={200: {"content": {NDJSON: {}}, "description": "meta, transient chunks, steady period, done"}})
    def time_response(req: S.TimeRequest) -> StreamingResponse:
        scenario, _ = scenario_of(req)
        n_points = int(req.duration_s * scenario.speed_rpm / 60.0 * req.samples_per_period) + 1
        if n_points > S.MAX_TIME_POINTS:
            raise unprocessable("duration_s", f"{n_points} samples exceed the limit of {S.MAX_TIME_POINTS}; "
                                              "shorten the duration or lower samples_per_period")
        return guarded_stream(gate, lambda: time_lines(scenario, req))

    @r.post("/api/study", response_class=StreamingResponse,
            responses={200: {"content": {NDJSON: {}}, "description": "one line per value, then done"}})
    def study(req: S.StudyRequest) -> StreamingResponse:
        scenario, _ = scenario_of(req)
        if req.field not in NUMERIC_FIELDS:
            raise unprocessable("field", f"{req.field!r} is not a numeric scenario field")
        for v in req.values:  # validate every value before streaming
            scenario_of(S.ScenarioRequest(preset=req.preset, params={**req.params, req.field: v}))
        freqs = frequency_grid(req.f_min_hz, req.f_max_hz, req.n_points)

        def lines() -> Iterator[dict[str, Any]]:
            for member in iter_study(scenario, req.field, req.values, 2 * math.pi * freqs):
                sol = solve_json(member.solve, req.preset or default_preset_name(), series_points=2)
                yield ensure_finite({
                    "field": member.field, "value": member.value,
                    "amplitude_change": sol["amplitude_change"],
                    "without_impact": sol["without_impact"], "with_impact": sol["with_impact"],
                    "natural_frequencies_hz": sol["natural_frequencies_hz"],
                    "impact_force": sol["impact_force"],
                    "sweep": sweep_block_json(member.sweep),
                })
            yield {"done": True, "field": req.field, "values": req.values}

        return guarded_stream(gate, lines)

    @r.post("/api/springs", response_model=S.SpringsResponse)
    def springs(req: S.SpringsRequest) -> dict[str, Any]:
        if req.shore_hs is None and (req.E_MPa is None or req.G_MPa is None):
            raise unprocessable("E_MPa", "give E_MPa and G_MPa, or shore_hs")
        return springs_json(req.a_mm, req.b_mm, req.h_mm, req.E_MPa, req.G_MPa, req.shore_hs, req.count)

    @r.post("/api/scenarios", response_model=S.ScenarioSaved)
    def save_scenario(req: S.ScenarioSave) -> dict[str, str]:
        scenario, name = scenario_of(req)
        if json_depth(req.view) > MAX_VIEW_DEPTH:
            raise unprocessable("view", f"nested deeper than {MAX_VIEW_DEPTH} levels")
        payload = {"schema_version": SCHEMA_VERSION, "preset": name, "params": scenario.model_dump(),
                   "title": req.title, "view": req.view}
        try:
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

    @r.get("/api/viewer")
    def viewer(request: Request) -> dict[str, Any]:
        return viewer_info(request.headers.get("authorization"))  # the page key needs the API token

    return r


def refuse_costly_run_up(model: FlipFlowModel, req: S.RunUpRequest) -> None:
    """422 before integrating a run-up whose estimated cost exceeds the budget."""
    cost = run_up_evaluations(model, req.ramp_time_s, req.settle_time_s, req.with_impact)
    if cost > RUNUP_MAX_EVALUATIONS:
        raise unprocessable("ramp_time_s", f"this run-up would take about {cost / RUNUP_MAX_EVALUATIONS:.1f} times "
                                           "the computing budget; shorten ramp_time_s or settle_time_s, lower "
                                           "speed_rpm or leave with_impact off")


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


def time_lines(scenario: Scenario, req: S.TimeRequest) -> Iterator[dict[str, Any]]:
    """NDJSON of /api/time: meta, transient chunks (both cases), the steady period, done."""
    model = FlipFlowModel(scenario)
    st = model.run_steady_state()
    without = from_rest(model.matrices, st.without_impact, req.duration_s, req.samples_per_period)
    with_ = from_rest(model.matrices, st.with_impact, req.duration_s, req.samples_per_period)
    yield ensure_finite({"kind": "meta", "n_points": int(without.t.size), "dt_s": st.with_impact.period / req.samples_per_period,
                         "duration_s": req.duration_s, "period_s": st.with_impact.period})
    for start in range(0, without.t.size, req.chunk_points):
        sl = slice(start, start + req.chunk_points)
        yield ensure_finite({"kind": "transient", "t_s": without.t[sl].tolist(),
                             "without_impact": series_json(without.q[:, sl]),
                             "with_impact": series_json(with_.q[:, sl])})
    t, q_with = st.with_impact.waveform(2048)
    _, q_without = st.without_impact.waveform(2048)
    yield ensure_finite({"kind": "steady_period", "t_s": t[::8].tolist(),
                         "without_impact": series_json(q_without[:, ::8]),
                         "with_impact": series_json(q_with[:, ::8])})
    yield {"kind": "done", "done": True}


def error_response(exc: ApiError) -> JSONResponse:
    body = bounded_error_body(exc.detail) if exc.detail else {"message": exc.message, "detail": []}
    return JSONResponse(body, status_code=exc.status, headers=exc.headers)
