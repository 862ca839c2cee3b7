"""The operating point and its checks: solve, operating window, run-up, rubber springs."""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np
from fastapi import APIRouter

from flipflow.core.checks import (RUNUP_MAX_EVALUATIONS, RunUpFailed, operating_window, run_up,
                                  run_up_evaluations)
from flipflow.core.model import FlipFlowModel
from flipflow.core.scenario import Scenario
from flipflow.core.speed import same_machine_at
from flipflow.core.springs import matching_springs, rubber_spring
from pydantic import ValidationError

from ...api import schemas as S
from ...api.errors import unprocessable, validation_error
from ...api.serialize import MM_PER_M, PA_PER_MPA, runup_json, springs_json, window_json
from ...api.service import Service, run_model
from ...api.targets_request import solve_json, window_limits

ViewerUpdate = Callable[[str, Any, str], dict[str, Any]]


def frequency_grid(f_min_hz: float, f_max_hz: float, n: int) -> np.ndarray:
    if f_max_hz <= f_min_hz:
        raise unprocessable("f_max_hz", f"must exceed f_min_hz ({f_min_hz:g})")
    return np.linspace(f_min_hz, f_max_hz, n)


def router(service: Service, update_viewer: ViewerUpdate | None = None) -> APIRouter:
    """`update_viewer(token, operating_point, preset)` shows a solve in a page's 3D scene."""
    r = APIRouter()

    @r.post("/api/solve", response_model=S.SolveResponse)
    def solve(req: S.SolveRequest) -> dict[str, Any]:
        scenario, name = service.resolve(req)
        if req.same_machine_speed_rpm is not None:
            scenario = moved(scenario, req.same_machine_speed_rpm)
        point = service.operating_point(scenario)
        body = solve_json(point, name, req)
        if req.viewer_token and update_viewer is not None:
            body["viewer"] = update_viewer(req.viewer_token, point, name)
        return body

    @r.post("/api/window")
    def window(req: S.WindowRequest) -> dict[str, Any]:
        """Operating window: speeds where the amplitudes with impact meet the limits, away from resonance."""
        scenario, _ = service.resolve(req)
        freqs = frequency_grid(req.f_min_hz, req.f_max_hz, req.n_points)
        limits = window_limits(req)
        model = service.model(scenario)
        with service.heavy.held():
            w = run_model(lambda: operating_window(model, 2 * math.pi * freqs, limits))
        return window_json(req, freqs, w, model.run_modal())

    @r.post("/api/same-machine")
    async def same_machine(req: S.SpeedMoveRequest) -> dict[str, Any]:
        """The scenario's machine moved to another speed as a sweep moves it: T, t1 (and P) scaled.
        Validation only (microseconds), so it is answered on the event loop: a dashboard's speed drag
        sends one per step, and a hop through the worker threads would double its latency under load."""
        scenario, name = service.resolve(req)
        after = moved(scenario, req.speed_rpm).model_dump()
        before = scenario.model_dump()
        return {"preset": name, "params": after,
                "changed": {k: [before[k], v] for k, v in after.items() if before[k] != v}}

    @r.post("/api/runup")
    def runup(req: S.RunUpRequest) -> dict[str, Any]:
        """Run-up or run-down through the resonances (solve_ivp), peaks and transmitted force."""
        scenario, _ = service.resolve(req)
        model = service.model(scenario)
        refuse_costly_run_up(model, req)
        with service.heavy.held():
            try:
                res = run_model(lambda: run_up(model, req.ramp_time_s, req.direction, req.with_impact,
                                               req.settle_time_s, req.points))
            except RunUpFailed as exc:  # the integration's budget or failure: the ramp is what to change
                raise unprocessable("ramp_time_s", f"{exc}; shorten ramp_time_s or settle_time_s") from None
        return runup_json(res)

    @r.post("/api/springs", response_model=S.SpringsResponse)
    def springs(req: S.SpringsRequest) -> dict[str, Any]:
        if req.shore_hs is None and (req.E_MPa is None or req.G_MPa is None):
            raise unprocessable("E_MPa", "give E_MPa and G_MPa, or shore_hs")
        return springs_json(*spring_of(req))

    return r


def moved(scenario: Scenario, speed_rpm: float) -> Scenario:
    """The same machine at `speed_rpm`, or a 422 naming the field the move would take out of range."""
    try:
        return same_machine_at(scenario, speed_rpm)
    except ValidationError as exc:
        raise validation_error(exc) from None


def refuse_costly_run_up(model: FlipFlowModel, req: S.RunUpRequest) -> None:
    """422 before integrating a run-up whose estimated cost exceeds the budget."""
    cost = run_up_evaluations(model, req.ramp_time_s, req.settle_time_s, req.with_impact)
    if cost > RUNUP_MAX_EVALUATIONS:
        raise unprocessable("ramp_time_s", f"this run-up would take about {cost / RUNUP_MAX_EVALUATIONS:.1f} times "
                                           "the computing budget; shorten ramp_time_s or settle_time_s, lower "
                                           "speed_rpm or leave with_impact off")


def spring_of(req: S.SpringsRequest):
    """The rubber-spring calculator (eqs 1-9) for a request in mm and MPa; with match_k2x_N_per_m, the
    count and length a that reproduce that shear stiffness."""
    b, h = req.b_mm / MM_PER_M, req.h_mm / MM_PER_M
    E = None if req.E_MPa is None else req.E_MPa * PA_PER_MPA
    G = None if req.G_MPa is None else req.G_MPa * PA_PER_MPA
    one = rubber_spring(req.a_mm / MM_PER_M, b, h, E=E, G=G, hardness_hs=req.shore_hs, count=req.count)
    if req.match_k2x_N_per_m is None:
        return one, req.a_mm
    count, a = matching_springs(req.match_k2x_N_per_m, req.a_mm / MM_PER_M, b, h, one.E, one.G)
    a_mm = round(a * MM_PER_M, 1)  # the 0.1 mm the matching rounds to, without binary noise
    return rubber_spring(a_mm / MM_PER_M, b, h, E=one.E, G=one.G, count=count), a_mm

