"""Calibration: fit scenario fields to measurements of a running machine.

Residuals are (measured - model)/σ per row (`core.measurements`, `core.row_model`). The fit is lmfit's `least_squares`
(trust region reflective) inside bounds, in log coordinates for positive fields, from several seeded
starts; the best is kept. Standard errors come from the Jacobian at the optimum, as lmfit computes
them: covariance = (JᵀJ)⁻¹ scaled by the reduced χ².
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, Callable, Sequence

import lmfit
import numpy as np

from .measurements import Measurement, Measurements
from .row_model import CalibrationError, RowModel
from .scenario import NUMERIC_FIELDS, Scenario, field_range
from .speed import valid_at_speeds

DEFAULT_STARTS = 8
DEFAULT_SEED = 1
DEFAULT_TIME_BUDGET_S = 600.0
DEFAULT_WIDENING = 3.0  # default bounds: start ÷ 3 ... start × 3, within the field's valid range
MAX_STARTS = 64
MAX_EVALUATIONS_PER_FIELD = 100  # per start: this × (fields + 1) model evaluations at most
AT_BOUND_FRACTION = 1e-3  # of the (log) width of the bounds
CORRELATION_LIMIT = 0.95
UNDETERMINED_RELATIVE_STDERR = 0.5
RANK_TOLERANCE = 1e-7  # singular value of the Jacobian relative to the largest
JACOBIAN_GRACE_FRACTION, JACOBIAN_GRACE_MIN_S = 0.1, 1.0  # the Jacobian after the budget: this much longer
NULL_COMPONENT = 1e-3  # a field with this share of an undetermined direction (log coordinates) is undetermined

Progress = Callable[[int, int, float], None]  # (start, iteration, best χ² of the start so far)


class CalibrationCancelled(Exception):
    """The cancel check answered True."""


class _OutOfTime(Exception):
    """The deadline passed inside a model evaluation (checked before each speed's steady state)."""


@dataclass(frozen=True)
class FitField:
    """A fitted field: its start and bounds in its own unit; `log` fits log(value)."""

    name: str
    start: float
    min: float
    max: float
    log: bool
    start_moved: bool = False  # the scenario's value lay outside the bounds and was moved onto them

    def internal(self, value: float) -> float:
        return math.log(value) if self.log else value

    def external(self, x: float) -> float:
        return min(max(math.exp(x) if self.log else x, self.min), self.max)

    @property
    def internal_bounds(self) -> tuple[float, float]:
        return self.internal(self.min), self.internal(self.max)


def fit_field(scenario: Scenario, name: str, bounds: tuple[float, float] | None = None,
              widening: float = DEFAULT_WIDENING, rows: Sequence[Measurement] = ()) -> FitField:
    """A field to fit: the given bounds, or the valid range narrowed to ÷widening ... ×widening around
    the scenario's value; log scale when the bounds are positive. With the data's `rows`, a field the
    same-machine rule scales (T, t1, the unbalance through P) keeps every row's moved scenario valid:
    default bounds are narrowed to that, explicit ones beyond it are refused naming the row and speed."""
    if name not in NUMERIC_FIELDS or name == "speed_rpm":
        raise CalibrationError(f"{name}: not a numeric scenario field that can be fitted"
                               + (" (the speed is measured, not fitted)" if name == "speed_rpm" else ""))
    lo, hi = field_range(name)
    ok_lo, ok_hi = valid_at_speeds(scenario, name, rows)
    value = float(getattr(scenario, name))
    if bounds is None:
        if value > 0:
            bounds = (max(lo, value / widening), min(hi, value * widening))
        elif value < 0:
            bounds = (max(lo, value * widening), min(hi, value / widening))
        else:
            bounds = (lo, hi)
        bounds = (max(bounds[0], ok_lo.value), min(bounds[1], ok_hi.value))
        if bounds[0] >= bounds[1]:
            raise CalibrationError(f"{name}: no value near the start keeps every row's machine valid: "
                                   + (ok_hi.text(name, "upper") if ok_hi.row else ok_lo.text(name, "lower")))
    b_lo, b_hi = (float(b) for b in bounds)
    if not (math.isfinite(b_lo) and math.isfinite(b_hi) and lo <= b_lo < b_hi <= hi):
        raise CalibrationError(f"{name}: bounds {b_lo:g}:{b_hi:g} must satisfy {lo:g} <= MIN < MAX <= {hi:g}")
    if b_hi > ok_hi.value:
        raise CalibrationError(f"{name}: the upper bound {b_hi:g} cannot be reached: {ok_hi.text(name, 'upper')}; "
                               f"give MAX <= {ok_hi.value:.6g}")
    if b_lo < ok_lo.value:
        raise CalibrationError(f"{name}: the lower bound {b_lo:g} cannot be reached: {ok_lo.text(name, 'lower')}; "
                               f"give MIN >= {ok_lo.value:.6g}")
    start = min(max(value, b_lo), b_hi)
    return FitField(name, start, b_lo, b_hi, b_lo > 0, start != value)


@dataclass(frozen=True)
class StartSummary:
    start: int
    chi_square: float | None
    evaluations: int
    status: str  # converged, stopped, failed: <reason>

    def to_dict(self) -> dict[str, Any]:
        return {"start": self.start, "chi_square": self.chi_square, "evaluations": self.evaluations,
                "status": self.status}


@dataclass(frozen=True)
class _Run:
    x: np.ndarray
    chi_square: float | None
    jacobian: np.ndarray | None
    summary: StartSummary


def trial_scenario(base: Scenario, fields: Sequence[FitField], x: np.ndarray) -> tuple[Scenario, bool]:
    """The scenario at internal coordinates x, and whether the centroid angle had to be held at the arc
    angle (the one cross-field rule a box of bounds cannot keep)."""
    merged = {**base.model_dump(), **{f.name: f.external(float(v)) for f, v in zip(fields, x)}}
    held = merged["centroid_angle_deg"] > merged["arc_angle_deg"]
    if held:
        merged["centroid_angle_deg"] = merged["arc_angle_deg"]
    return Scenario.model_validate(merged), held


class _Fit:
    """The least-squares problem of one calibration, run from one start at a time."""

    def __init__(self, base: Scenario, rows: RowModel, fields: Sequence[FitField], deadline: float,
                 progress: Progress | None, cancelled: Callable[[], bool] | None):
        self.base, self.rows, self.fields = base, rows, tuple(fields)
        self.deadline, self.progress, self.cancelled = deadline, progress, cancelled
        self.was_cancelled = False
        self.timed = False  # whether the deadline interrupts an evaluation (not before a start's first one)
        rows.before_speed = self.check

    def check(self) -> None:
        """Before each speed's steady state: a cancel stops the calibration, the deadline the evaluation."""
        if self.cancelled is not None and self.cancelled():
            self.was_cancelled = True
            raise CalibrationCancelled()
        if self.timed and time.monotonic() > self.deadline:
            raise _OutOfTime()

    def residuals_at(self, x: np.ndarray) -> np.ndarray:
        return self.rows.residuals(trial_scenario(self.base, self.fields, x)[0])

    def jacobian(self, x: np.ndarray) -> np.ndarray:
        """Forward differences in internal coordinates (scipy's 2-point step)."""
        r0, cols = self.residuals_at(x), []
        for i in range(len(x)):
            h = 1.49e-8 * max(1.0, abs(x[i]))
            lo, hi = self.fields[i].internal_bounds
            h = -h if x[i] + h > hi else h
            xs = x.copy()
            xs[i] += h
            cols.append((self.residuals_at(xs) - r0) / h)
        return np.column_stack(cols)

    def run_or_skip(self, index: int, x0: np.ndarray) -> _Run:
        """Start 0 always runs (at least one evaluation); later starts only within the time budget."""
        if index > 0 and time.monotonic() > self.deadline:
            return _Run(x0, None, None, StartSummary(index, None, 0, "skipped: time budget"))
        return self.run(index, x0)

    def run(self, index: int, x0: np.ndarray) -> _Run:
        """One lmfit least_squares run (trust region reflective) from x0."""
        params = lmfit.Parameters()
        for f, v in zip(self.fields, x0):
            lo, hi = f.internal_bounds
            params.add(f.name, value=float(v), min=lo, max=hi)
        best = {"chi_square": math.inf, "x": np.asarray(x0, dtype=float), "evaluations": 0}

        def residual(p: lmfit.Parameters) -> np.ndarray:
            return self.residuals_at(np.array([p[f.name].value for f in self.fields]))

        def on_evaluation(p: lmfit.Parameters, iteration: int, resid: np.ndarray, *args, **kws) -> bool:
            chi_square = float(resid @ resid)
            best["evaluations"] = iteration
            self.timed = True  # this start has its first evaluation: the deadline may now stop the next
            if chi_square < best["chi_square"]:
                best.update(chi_square=chi_square, x=np.array([p[f.name].value for f in self.fields]))
            if self.progress is not None:
                self.progress(index, iteration, best["chi_square"])
            if self.cancelled is not None and self.cancelled():
                self.was_cancelled = True
            return self.was_cancelled or time.monotonic() > self.deadline

        self.timed = index > 0
        try:
            with np.errstate(invalid="ignore"):  # lmfit's own covariance of a singular Jacobian; see `uncertainty`
                result = lmfit.Minimizer(residual, params, iter_cb=on_evaluation).minimize(
                    method="least_squares", x_scale="jac",
                    max_nfev=MAX_EVALUATIONS_PER_FIELD * (len(self.fields) + 1))
        except _OutOfTime:
            chi = best["chi_square"] if math.isfinite(best["chi_square"]) else None
            return _Run(best["x"], chi, None, StartSummary(index, chi, best["evaluations"], "stopped: time budget"))
        except ValueError as exc:  # the model refused a trial (not finite, unresolvable, ...)
            chi = best["chi_square"] if math.isfinite(best["chi_square"]) else None
            return _Run(best["x"], chi, None, StartSummary(index, chi, best["evaluations"], f"failed: {exc}"))
        if self.was_cancelled:
            raise CalibrationCancelled()
        if result.aborted:  # by the time budget or lmfit's evaluation limit: no Jacobian from lmfit
            why = "time budget" if time.monotonic() > self.deadline else "evaluation limit"
            return _Run(best["x"], best["chi_square"], None,
                        StartSummary(index, best["chi_square"], best["evaluations"], f"stopped: {why}"))
        x = np.array([result.params[f.name].value for f in self.fields])
        status = "converged" if result.success else f"stopped: {result.message}"
        return _Run(x, float(result.chisqr), np.asarray(result.jac, dtype=float),
                    StartSummary(index, float(result.chisqr), int(result.nfev), status))


def start_points(fields: Sequence[FitField], starts: int, seed: int) -> list[np.ndarray]:
    """The scenario's values, then starts - 1 points drawn uniformly in the (log) bounds, seeded."""
    rng = np.random.default_rng(seed)
    lo = np.array([f.internal_bounds[0] for f in fields])
    hi = np.array([f.internal_bounds[1] for f in fields])
    return [np.array([f.internal(f.start) for f in fields])] + [rng.uniform(lo, hi) for _ in range(starts - 1)]


@dataclass(frozen=True)
class Uncertainty:
    """Standard errors (internal coordinates, None where undetermined) and the correlation matrix."""

    stderr_internal: list[float | None]
    correlation: np.ndarray
    rank: int
    null_fields: list[int]


def uncertainty(jac: np.ndarray, chi_square: float, n_rows: int) -> Uncertainty:
    """covariance = (JᵀJ)⁻¹·χ²/max(1, rows - fields) as lmfit scales it; directions of J whose
    singular value is below RANK_TOLERANCE of the largest are undetermined (no standard error)."""
    k = jac.shape[1]
    _, s, vt = np.linalg.svd(jac, full_matrices=True)
    s = np.concatenate([s, np.zeros(k - s.size)])
    scale = float(s[0]) if s[0] > 0 else 1.0
    small = s <= RANK_TOLERANCE * scale
    inv_s2 = np.where(small, 0.0, 1.0 / np.where(small, 1.0, s) ** 2)
    cov = (vt.T * inv_s2) @ vt * (chi_square / max(1, n_rows - k))
    null = [i for i in range(k) if small.any() and np.abs(vt[small][:, i]).max() > NULL_COMPONENT]
    regularised = (vt.T / (s**2 + (RANK_TOLERANCE * scale) ** 2)) @ vt
    d = np.sqrt(np.diag(regularised))
    stderr = [None if i in null else float(math.sqrt(max(cov[i, i], 0.0))) for i in range(k)]
    return Uncertainty(stderr, regularised / np.outer(d, d), int((~small).sum()), null)


@dataclass(frozen=True)
class FittedField:
    name: str
    value: float
    stderr: float | None  # in the field's own unit
    start: float
    min: float
    max: float
    at_bound: bool

    def to_dict(self) -> dict[str, Any]:
        return {"value": self.value, "stderr": self.stderr, "start": self.start, "min": self.min,
                "max": self.max, "at_bound": self.at_bound}


@dataclass(frozen=True)
class CalibrationResult:
    """The best fit: fields ± standard errors, correlations, χ², every row before and after, warnings."""

    dataset: Measurements
    fitted: tuple[FittedField, ...]
    correlation: np.ndarray
    chi_square: float
    start_chi_square: float
    model: np.ndarray  # per row, in the row's unit
    model_start: np.ndarray
    warnings: tuple[str, ...]
    scenario: Scenario
    starts: tuple[StartSummary, ...]
    elapsed_s: float

    @property
    def degrees_of_freedom(self) -> int:
        return len(self.dataset.rows) - len(self.fitted)

    @property
    def reduced_chi_square(self) -> float:
        return self.chi_square / max(1, self.degrees_of_freedom)

    @property
    def residuals(self) -> np.ndarray:
        """(measured - model)/σ per row."""
        rows = self.dataset.rows
        return (np.array([r.value for r in rows]) - self.model) / np.array([r.sigma for r in rows])

    def to_dict(self) -> dict[str, Any]:
        names = [f.name for f in self.fitted]
        return {
            "dataset": self.dataset.name,
            "fitted": {f.name: f.to_dict() for f in self.fitted},
            "correlation": {a: {b: float(self.correlation[i, j]) for j, b in enumerate(names)}
                            for i, a in enumerate(names)},
            "chi_square": self.chi_square, "reduced_chi_square": self.reduced_chi_square,
            "degrees_of_freedom": self.degrees_of_freedom, "start_chi_square": self.start_chi_square,
            "rows": [{**r.to_dict(), "model": float(m), "model_start": float(m0), "residual": float(e)}
                     for r, m, m0, e in zip(self.dataset.rows, self.model, self.model_start, self.residuals)],
            "warnings": list(self.warnings),
            "params": self.scenario.model_dump(),
            "starts": [s.to_dict() for s in self.starts],
            "notes": self.dataset.preview()["notes"],
            "elapsed_s": self.elapsed_s,
        }


def _field_warnings(fields: Sequence[FitField], values: list[float], x: np.ndarray,
                    u: Uncertainty) -> tuple[list[str], list[bool], list[float | None]]:
    """(warnings, at-bound flags, standard errors in the fields' own units)."""
    out, at_bound, stderr = [], [], []
    for i, f in enumerate(fields):
        lo, hi = f.internal_bounds
        side = "lower" if x[i] - lo <= AT_BOUND_FRACTION * (hi - lo) else \
            "upper" if hi - x[i] <= AT_BOUND_FRACTION * (hi - lo) else None
        at_bound.append(side is not None)
        if side:
            out.append(f"{f.name} = {values[i]:.5g} sits at its {side} bound {f.min if side == 'lower' else f.max:g}: "
                       "the data push it further (its standard error ignores the bound)")
        se = u.stderr_internal[i]
        stderr.append(None if se is None else se * values[i] if f.log else se)
        scale = abs(values[i]) or max(abs(f.min), abs(f.max))
        if stderr[i] is not None and stderr[i] > UNDETERMINED_RELATIVE_STDERR * scale:
            out.append(f"the data do not determine {f.name}: its standard error is "
                       f"{stderr[i] / scale * 100:.0f} % of its value")
    if u.null_fields:
        names = ", ".join(fields[i].name for i in u.null_fields)
        out.append(f"the data cannot determine {names}: the Jacobian is rank-deficient "
                   f"(rank {u.rank} for {len(fields)} fields); only a combination is fitted")
    for i in range(len(fields)):
        for j in range(i + 1, len(fields)):
            r = float(u.correlation[i, j])
            if abs(r) > CORRELATION_LIMIT:
                out.append(f"{fields[i].name} and {fields[j].name} are correlated (r = {r:+.3f}): "
                           "the data determine a combination of them better than either")
    return out, at_bound, stderr


def _run_warnings(fields: Sequence[FitField], runs: list[_Run], best: _Run, n_rows: int, held: bool,
                  budget_s: float) -> list[str]:
    out = [f"{f.name}: the scenario's value lies outside the bounds; the fit starts from {f.start:g}"
           for f in fields if f.start_moved]
    if n_rows <= len(fields):
        out.append(f"{n_rows} rows for {len(fields)} fields: no degrees of freedom are left, "
                   "the standard errors are not scaled by the scatter")
    if held:
        out.append("centroid_angle_deg is held at arc_angle_deg: the centroid must lie on the arc")
    out += [f"start {r.summary.start}: {r.summary.status}" for r in runs
            if r.summary.status.startswith("failed")]
    if best.summary.status == "stopped: evaluation limit":
        out.append(f"the best start stopped at the limit of {best.summary.evaluations} model evaluations "
                   "before it converged")
    if any(r.summary.status in ("stopped: time budget", "skipped: time budget") for r in runs):
        out.append(f"the time budget of {budget_s:g} s ran out: the best of the starts that ran is reported")
    reached = sum(1 for r in runs if r.chi_square is not None
                  and r.chi_square <= best.chi_square * (1 + 1e-6) + 1e-12)
    if len(runs) > 1 and reached == 1:
        out.append(f"only one of {len(runs)} starts reached the best χ²: the optimum may not be global")
    return out


def check_request(fields: Sequence[FitField], starts: int, time_budget_s: float) -> None:
    names = [f.name for f in fields]
    if not fields:
        raise CalibrationError("fit: choose at least one field")
    if len(set(names)) != len(names):
        raise CalibrationError(f"fit: {next(n for n in names if names.count(n) > 1)} is given twice")
    if not 1 <= starts <= MAX_STARTS:
        raise CalibrationError(f"starts: {starts} is outside [1, {MAX_STARTS}]")
    if not (math.isfinite(time_budget_s) and time_budget_s > 0):
        raise CalibrationError(f"time budget: {time_budget_s:g} s is not a positive number of seconds")


def _best_uncertainty(fit: _Fit, best: _Run, n_rows: int, budget_s: float) -> tuple[Uncertainty, list[str]]:
    """The uncertainty at the best point: from its run's Jacobian, else from forward differences, given
    JACOBIAN_GRACE_FRACTION of the budget (at least JACOBIAN_GRACE_MIN_S) beyond it; when that runs out
    too, no standard errors (and a warning saying so)."""
    if best.jacobian is not None:
        return uncertainty(best.jacobian, best.chi_square, n_rows), []
    fit.timed = True
    fit.deadline = max(fit.deadline, time.monotonic()) + max(JACOBIAN_GRACE_MIN_S, JACOBIAN_GRACE_FRACTION * budget_s)
    try:
        return uncertainty(fit.jacobian(best.x), best.chi_square, n_rows), []
    except _OutOfTime:
        k = len(fit.fields)
        return Uncertainty([None] * k, np.eye(k), 0, []), [
            "the Jacobian at the best point did not finish within its time allowance after the budget: "
            "no standard errors, and the correlations are not computed (shown as 0)"]
    except ValueError as exc:
        raise CalibrationError(f"the model next to the best point: {exc}") from None


def calibrate(scenario: Scenario, data: Measurements, fields: Sequence[FitField],
              starts: int = DEFAULT_STARTS, seed: int = DEFAULT_SEED,
              time_budget_s: float = DEFAULT_TIME_BUDGET_S, progress: Progress | None = None,
              cancelled: Callable[[], bool] | None = None) -> CalibrationResult:
    """Fit `fields` of `scenario` to `data` from `starts` seeded starts; keep the best.

    `progress(start, iteration, chi_square)` is called after every model evaluation (χ² is the
    start's best so far); `cancelled()` True stops with CalibrationCancelled; after `time_budget_s`
    the best of what ran is reported, with a warning. The starts run one after the other (two threads
    measured slower on two cores: the model evaluation holds the GIL for much of its time)."""
    check_request(fields, starts, time_budget_s)
    began = time.monotonic()
    rows = RowModel(data)
    fit = _Fit(scenario, rows, fields, began + time_budget_s, progress, cancelled)
    points = start_points(fields, starts, seed)
    start_scenario = trial_scenario(scenario, fields, points[0])[0]
    try:
        model_start = rows.in_row_units(start_scenario)
    except ValueError as exc:
        raise CalibrationError(f"the model at the start values: {exc}") from None
    runs = [fit.run_or_skip(i, x0) for i, x0 in enumerate(points)]
    done = [r for r in runs if r.chi_square is not None]
    if not done:
        raise CalibrationError(f"no start could be fitted; {runs[0].summary.status}")
    best = min(done, key=lambda r: r.chi_square)
    u, jacobian_note = _best_uncertainty(fit, best, len(data.rows), time_budget_s)
    fitted_scenario, held = trial_scenario(scenario, fields, best.x)
    values = [f.external(float(v)) for f, v in zip(fields, best.x)]
    field_notes, at_bound, stderr = _field_warnings(fields, values, best.x, u)
    fitted = tuple(FittedField(f.name, v, se, f.start, f.min, f.max, b)
                   for f, v, se, b in zip(fields, values, stderr, at_bound))
    warnings = field_notes + _run_warnings(fields, runs, best, len(data.rows), held, time_budget_s) + jacobian_note
    return CalibrationResult(data, fitted, u.correlation, best.chi_square,
                             float(np.sum(rows.residuals(start_scenario) ** 2)), rows.in_row_units(fitted_scenario),
                             model_start, tuple(warnings), fitted_scenario, tuple(r.summary for r in runs),
                             time.monotonic() - began)
