"""The model's value of every measurement row, in as few solves as possible (calibration).

Rows at one speed share one steady state of the loaded machine (with and without impact from the same
solve) and one of the empty machine; natural frequencies come from one modal analysis per machine. A
row at a speed other than the scenario's is the same machine at that speed (MODEL.md s.5); the
matrices do not depend on the speed, so they are decomposed once per machine. Results are cached by
the scenario's full parameter set.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass, replace
from functools import cached_property
from typing import Callable

import numpy as np

from .harmonic import FrequencyResponse
from .matrices import DOFS, SystemMatrices
from .measurements import MIN_SIGMA_OF_UNIT, Measurement, Measurements
from .modal import ModalResult, run_modal
from .model import summarize_impact
from .orbit_shape import angle_difference_rad, orbit_of
from .point_model import ORBIT_HARMONICS, point_harmonics
from .scenario import Scenario, ValidationError
from .si import to_si
from .speed import same_machine_at
from .steady import DofStats, PeriodicResponse, SteadyStateSolver, harmonic_only, single_harmonic_stats

MODEL_CACHE_SIZE = 4096  # scenarios whose row values are kept


class CalibrationError(ValueError):
    """A calibration request that cannot be fitted (a field, a bound, the model at a trial)."""



class _Machine:
    """One machine at the speeds of the rows: the same machine moved (`same_machine_at`), its matrices
    (which do not depend on the speed) decomposed once."""

    def __init__(self, scenario: Scenario):
        self.scenario = scenario

    @cached_property
    def matrices(self) -> SystemMatrices:
        return SystemMatrices.of(to_si(self.scenario))

    @cached_property
    def response(self) -> FrequencyResponse:
        return FrequencyResponse(self.matrices)

    def solver_at(self, speed_rpm: float) -> SteadyStateSolver:
        try:
            moved = same_machine_at(self.scenario, speed_rpm)
        except ValidationError as exc:
            err = exc.errors()[0]
            raise CalibrationError(f"the same machine at {speed_rpm:g} rpm leaves the valid ranges: "
                                   f"{'.'.join(str(p) for p in err['loc'])}: {err['msg']}") from None
        return SteadyStateSolver(to_si(moved), self.response)

    def free_stats_at(self, speed_rpm: float) -> dict[str, DofStats]:
        """The exact statistics of the steady state without impact at the speed."""
        return single_harmonic_stats(self.free_response_at(speed_rpm).harmonics[1])

    def free_response_at(self, speed_rpm: float) -> PeriodicResponse:
        """The steady state without impact at the speed."""
        solver = self.solver_at(speed_rpm)
        return harmonic_only(solver.m.omega, solver.no_impact_first_harmonic(solver.m.omega))

    def modal(self) -> ModalResult:
        return run_modal(self.matrices)


@dataclass
class _SpeedState:
    """What the rows at one speed need of the loaded and the empty machine, and what they got."""

    impact: bool = False  # the loaded steady state with impact
    free: bool = False  # the loaded steady state without impact
    empty: bool = False
    forces: bool = False
    with_impact: dict[str, DofStats] | None = None
    without_impact: dict[str, DofStats] | None = None
    empty_stats: dict[str, DofStats] | None = None
    force_ratios: dict[str, float] | None = None
    responses: dict[str, PeriodicResponse] | None = None  # per condition, for point quantities


def _needs(m: Measurement) -> set[str]:
    q = m.parsed
    if q.kind == "natural_frequency":
        return set()
    if q.kind == "force_ratio":
        return {"impact", "forces"}
    if q.kind == "change":
        return {"impact", "free" if m.condition == "without_impact" else "empty"}
    return {{"with_impact": "impact", "without_impact": "free", "empty": "empty"}[m.condition]}


class RowModel:
    """The model's value of every row (SI) for a scenario: one steady state per speed and machine."""

    def __init__(self, data: Measurements):
        self.rows = data.rows
        self.points = data.points
        self.factors = np.array([r.factor for r in self.rows])
        self.measured = np.array([r.value for r in self.rows]) * self.factors
        self.sigma = np.array([r.sigma for r in self.rows]) * self.factors
        self._plan: dict[float, set[str]] = {}
        for r in self.rows:
            self._plan.setdefault(r.speed_rpm, set()).update(_needs(r))
        self._cache: OrderedDict[tuple, np.ndarray] = OrderedDict()
        self.before_speed: Callable[[], None] | None = None  # called before each speed's steady state

    def __call__(self, scenario: Scenario) -> np.ndarray:
        key = tuple(scenario.model_dump().values())
        if key in self._cache:
            self._cache.move_to_end(key)
            return self._cache[key]
        values = self._evaluate(scenario)
        self._cache[key] = values
        if len(self._cache) > MODEL_CACHE_SIZE:
            self._cache.popitem(last=False)
        return values

    def in_row_units(self, scenario: Scenario) -> np.ndarray:
        return self(scenario) / self.factors

    def residuals(self, scenario: Scenario) -> np.ndarray:
        """(measured - model)/σ per row."""
        return (self.measured - self(scenario)) / self.sigma

    def _point_value(self, r: Measurement, st: _SpeedState, gamma: float, data_points: dict) -> float:
        """A sensor's orbit figure (harmonics 1-3 at its point, core.point_model); an angle is taken
        within ±90° of the measured one (a stroke direction is a line)."""
        q, p = r.parsed, data_points[r.parsed.sensor]
        response = st.responses[r.condition]
        D = point_harmonics(response.harmonics, p["x_m"], p["y_m"], p["frame"] == "floating", ORBIT_HARMONICS)
        orbit = orbit_of(D, response.omega, gamma)
        if q.figure == "angle":
            measured = r.value * r.factor
            return measured + angle_difference_rad(orbit.angle_rad, measured)
        return {"stroke": orbit.stroke_m, "x_amplitude": orbit.x_amplitude_m, "y_amplitude": orbit.y_amplitude_m}[q.figure]

    def _evaluate(self, scenario: Scenario) -> np.ndarray:
        loaded = _Machine(scenario)
        empty = _Machine(scenario.with_changes(material_mass_kg=0.0))
        states = {}
        for n, needs in self._plan.items():
            if self.before_speed is not None:
                self.before_speed()  # a calibration's cancel and deadline, checked per speed
            states[n] = self._speed_state(loaded, empty, n, needs)
        modal = {c: m.modal() for c, m in (("loaded", loaded), ("empty", empty))
                 if any(r.parsed.kind == "natural_frequency" and (r.condition == "empty") == (c == "empty")
                        for r in self.rows)}
        gamma, points = to_si(scenario).gamma, {p["name"]: p for p in self.points}
        return np.array([self._point_value(r, states[r.speed_rpm], gamma, points) if r.parsed.kind == "point"
                         else self._value(r, states[r.speed_rpm], modal) for r in self.rows])

    @staticmethod
    def _speed_state(loaded: "_Machine", empty: "_Machine", speed_rpm: float, needs: set[str]) -> _SpeedState:
        st = _SpeedState(**{k: True for k in needs})
        if st.impact:
            solver = loaded.solver_at(speed_rpm)
            steady = solver.solve(solver.m.omega)
            st.with_impact = steady.with_impact.stats()
            st.without_impact = single_harmonic_stats(steady.without_impact.harmonics[1])
            st.responses = {"with_impact": steady.with_impact, "without_impact": steady.without_impact}
            if st.forces:
                s = summarize_impact(steady.impact, solver, steady.P)
                st.force_ratios = {"Fx_max_over_P": s.Fx_max_over_P, "Fy_max_over_P": s.Fy_max_over_P}
        elif st.free:
            free = loaded.free_response_at(speed_rpm)
            st.without_impact = single_harmonic_stats(free.harmonics[1])
            st.responses = {"without_impact": free}
        if st.empty:
            response = empty.free_response_at(speed_rpm)
            st.empty_stats = single_harmonic_stats(response.harmonics[1])
            st.responses = {**(st.responses or {}), "empty": response}
        return st

    @staticmethod
    def _value(r: Measurement, st: _SpeedState, modal: dict) -> float:
        q = r.parsed
        if q.kind == "force_ratio":
            return st.force_ratios[q.name]
        if q.kind == "natural_frequency":
            result = modal["empty" if r.condition == "empty" else "loaded"]
            if q.mode is not None:
                return float(result.natural_frequencies_rad_s[q.mode])
            modes = [i for i in range(len(DOFS)) if result.dominant_dof(i) == q.dof]
            if not modes:
                raise CalibrationError(f"row {r.row}: no mode is dominated by {q.dof}")
            return float(result.natural_frequencies_rad_s[modes[0]])
        if q.kind == "change":
            base = (st.without_impact if r.condition == "without_impact" else st.empty_stats)[q.dof].amplitude
            if base == 0.0:
                raise CalibrationError(f"row {r.row}: {q.dof} does not move {r.condition.replace('_', ' ')} "
                                       f"at {r.speed_rpm:g} rpm, so its change is undefined")
            return st.with_impact[q.dof].amplitude / base - 1.0
        stats = {"with_impact": st.with_impact, "without_impact": st.without_impact,
                 "empty": st.empty_stats}[r.condition][q.dof]
        if q.kind == "stroke":
            return 2.0 * stats.amplitude
        return float(getattr(stats, q.kind))


def simulate(scenario: Scenario, data: Measurements, relative_noise: float = 0.0, seed: int | None = None,
             name: str | None = None) -> Measurements:
    """The rows of `data` as `scenario` gives them (the model's values, in each row's unit), with
    Gaussian noise of `relative_noise`·|value| (seeded) and then σ = relative_noise·|model value|."""
    exact = RowModel(data).in_row_units(scenario)
    noisy = exact * (1.0 + relative_noise * np.random.default_rng(seed).standard_normal(exact.size))

    def sigma(r: Measurement, e: float) -> float:
        return max(relative_noise * abs(e), MIN_SIGMA_OF_UNIT) if relative_noise > 0 else r.sigma

    rows = tuple(replace(r, value=float(v), sigma=sigma(r, float(e))) for r, v, e in zip(data.rows, noisy, exact))
    return Measurements(name or f"{data.name} simulated", rows, data.points)
