"""NDJSON streams: amplitude-frequency sweeps, time responses, the paper's parameter studies."""

from __future__ import annotations

import math
from typing import Any, Callable, Iterator

from fastapi import APIRouter
from fastapi.responses import StreamingResponse

from flipflow.core.scenario import NUMERIC_FIELDS
from flipflow.core.study import iter_study
from flipflow.core.transient import from_rest

from ...api import schemas as S
from ...api.errors import unprocessable
from ...api.serialize import (ensure_finite, hz, paper_study_member_json, series_json, steady_period_json,
                              sweep_block_json)
from ...api.service import MODEL_ERRORS, Gate, OperatingPoint, Service, run_model
from ..streaming import NDJSON, STREAM_TIMEOUT_S, ndjson_stream
from .analysis import frequency_grid

STREAM_DOC = {200: {"content": {NDJSON: {}}}}


def guarded_stream(gate: Gate, make: Callable[[], Iterator[dict[str, Any]]],
                   timeout_s: float = STREAM_TIMEOUT_S) -> StreamingResponse:
    """Enter the gate, compute the first line eagerly (so its errors are proper 4xx), stream the rest."""
    slot = gate.slot()
    try:
        it = make()
        first = run_model(lambda: next(it))
    except BaseException:
        slot.release()
        raise
    return ndjson_stream(first, it, slot, MODEL_ERRORS, timeout_s)


def time_lines(point: OperatingPoint, req: S.TimeRequest) -> Iterator[dict[str, Any]]:
    """NDJSON of /api/time: meta, transient chunks (both cases), the steady period, done."""
    st = point.solve.steady
    without = from_rest(point.model.matrices, st.without_impact, req.duration_s, req.samples_per_period)
    with_ = from_rest(point.model.matrices, st.with_impact, req.duration_s, req.samples_per_period)
    yield ensure_finite({"kind": "meta", "n_points": int(without.t.size), "dt_s": st.with_impact.period / req.samples_per_period,
                         "duration_s": req.duration_s, "period_s": st.with_impact.period})
    for start in range(0, without.t.size, req.chunk_points):
        sl = slice(start, start + req.chunk_points)
        yield ensure_finite({"kind": "transient", "t_s": without.t[sl].tolist(),
                             "without_impact": series_json(without.q[:, sl]),
                             "with_impact": series_json(with_.q[:, sl])})
    yield steady_period_json(st)
    yield {"kind": "done", "done": True}


def router(service: Service, timeout_s: float = STREAM_TIMEOUT_S) -> APIRouter:
    r = APIRouter()

    @r.post("/api/sweep", response_class=StreamingResponse,
            responses={200: {**STREAM_DOC[200], "description": "one line per block of frequencies"}})
    def sweep(req: S.SweepRequest) -> StreamingResponse:
        scenario, _ = service.resolve(req)
        freqs = frequency_grid(req.f_min_hz, req.f_max_for(scenario.speed_rpm), req.n_points)

        def lines() -> Iterator[dict[str, Any]]:
            model = service.model(scenario, req.samples_per_period)
            for block in model.iter_sweep(2 * math.pi * freqs, req.block, req.with_impact):
                yield sweep_block_json(block)
            yield {"done": True, "natural_frequencies_hz": hz(model.run_modal().natural_frequencies_rad_s).tolist(),
                   "operating_frequency_hz": scenario.speed_rpm / 60.0}

        return guarded_stream(service.heavy, lines, timeout_s)

    @r.post("/api/time", response_class=StreamingResponse,
            responses={200: {**STREAM_DOC[200], "description": "meta, transient chunks, steady period, done"}})
    def time_response(req: S.TimeRequest) -> StreamingResponse:
        scenario, _ = service.resolve(req)
        n_points = int(req.duration_s * scenario.speed_rpm / 60.0 * req.samples_per_period) + 1
        if n_points > S.MAX_TIME_POINTS:
            raise unprocessable("duration_s", f"{n_points} samples exceed the limit of {S.MAX_TIME_POINTS}; "
                                              "shorten the duration or lower samples_per_period")
        return guarded_stream(service.heavy, lambda: time_lines(service.operating_point(scenario), req), timeout_s)

    @r.post("/api/study", response_class=StreamingResponse,
            responses={200: {**STREAM_DOC[200], "description": "one line per value, then done"}})
    def paper_study(req: S.StudyRequest) -> StreamingResponse:
        scenario, name = service.resolve(req)
        if req.field not in NUMERIC_FIELDS:
            raise unprocessable("field", f"{req.field!r} is not a numeric scenario field")
        for v in req.values:  # validate every value before streaming
            service.resolve(S.ScenarioRequest(preset=req.preset, params={**req.params, req.field: v}))
        freqs = frequency_grid(req.f_min_hz, req.f_max_hz, req.n_points)

        def lines() -> Iterator[dict[str, Any]]:
            for member in iter_study(scenario, req.field, req.values, 2 * math.pi * freqs):
                yield paper_study_member_json(member, name)
            yield {"done": True, "field": req.field, "values": req.values}

        return guarded_stream(service.heavy, lines, timeout_s)

    return r
