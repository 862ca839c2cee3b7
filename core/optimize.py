"""Constrained design optimisation over decision fields (scipy's differential evolution, then polished).

Every candidate is a study sample (speed moved as the same machine, MODEL.md s.5) evaluated by the
study engine, in-process or on Dask; a whole population is one batch (`vectorized`,
`updating='deferred'`), so both paths see the same batches and give the same result for a seed.

Feasibility first (core.optimize_search): scipy's `constraints=` feasibility rules, so the search
spends its whole budget looking for a feasible design while none is found. In the search each limit is
tightened by RECHECK_TOL; the best design is then written out as a scenario, re-solved through the
normal solve path (`core.metrics.solved_metrics`) and its constraints checked again, allowing
RECHECK_TOL relative (the study and solve numerics differ by less). With no feasible design, the
closest is the one of least total violation as re-solved (of the RESOLVE_CANDIDATES least violating).

Two objectives: the search minimises the equal-weight sum of both normalised objectives; the Pareto
front is the non-dominated set of every feasible design the search evaluated (not a dedicated
multi-objective method), thinned to FRONT_POINTS and each point re-solved like the best design.
"""

from __future__ import annotations

import math
import re
import threading
import warnings
from contextlib import nullcontext
from dataclasses import asdict, dataclass, field
from typing import Any, Callable, Literal

import numpy as np
from scipy.optimize import NonlinearConstraint, OptimizeResult as OptimizeResult_, differential_evolution, minimize

from .designspace import dask_client, refusal_reasons, run_local, run_on_client
from .metrics import METRIC_UNITS, METRICS, metric_index, solved_metrics
from .scenario import NUMERIC_FIELDS, Scenario, field_range
from .optimize_search import INFEASIBLE, RECHECK_TOL, REFUSED, Search
from .si import G_M_S2
from .targets import DEFAULT_TARGETS, Targets
from .speed import moved_sample

FRONT_POINTS = 20
RESOLVE_CANDIDATES = 5  # designs re-solved to choose the best (or, none feasible, the closest) one
BOUND_FRACTION = 0.005  # a decision this close to a bound (fraction of its range) ended on it


@dataclass(frozen=True)
class Decision:
    field: str
    low: float
    high: float


@dataclass(frozen=True)
class Objective:
    metric: str
    sense: Literal["maximize", "minimize", "target"]
    target: float | None = None

    def cost(self, value: np.ndarray, scale: float) -> np.ndarray:
        """What the search minimises, in units of `scale`."""
        if self.sense == "target":
            return ((value - self.target) / scale) ** 2  # smooth at the target, for the polish
        return (value if self.sense == "minimize" else -value) / scale


@dataclass(frozen=True)
class Constraint:
    metric: str
    sense: Literal[">=", "<="]
    limit: float
    target_limit: float | None = None  # a design target's own limit (`limit` lies inside it by RECHECK_TOL)

    @property
    def shown(self) -> float:
        """The limit as the user set it: the target's, for a target's constraint."""
        return self.limit if self.target_limit is None else self.target_limit

    def violation(self, value: np.ndarray, slack: float = 0.0) -> np.ndarray:
        """How far `value` misses the limit, relative to |limit| (floor 1e-300); NaN counts as 1.
        slack > 0 relaxes the limit by that fraction of |limit|, slack < 0 tightens it."""
        scale = max(abs(self.limit), 1e-300)
        limit = self.limit - slack * scale if self.sense == ">=" else self.limit + slack * scale
        miss = limit - value if self.sense == ">=" else value - limit
        return np.where(np.isfinite(value), np.maximum(miss, 0.0) / scale, 1.0)

    def text(self) -> str:
        return f"{self.metric} {self.sense} {self.limit:.6g}"


def target_constraints(targets: Targets = DEFAULT_TARGETS) -> list[Constraint]:
    """Every design target's pass band as constraints ("meet the targets"), each limit moved inwards by
    RECHECK_TOL so that a design the re-check accepts lies inside the pass band itself."""
    out = []
    for metric, sense, limit in targets.constraints():
        inward = abs(limit) * RECHECK_TOL
        out.append(Constraint(metric, sense, limit + inward if sense == ">=" else limit - inward, limit))
    return out


CONSTRAINT_SYNTAX = re.compile(r"^\s*([A-Za-z_][A-Za-z0-9_]*)\s*(>=|<=)\s*(\S+)\s*$")


def parse_constraint(text: str) -> Constraint:
    """'METRIC>=VALUE' or 'METRIC<=VALUE'; ValueError in words otherwise."""
    m = CONSTRAINT_SYNTAX.match(text)
    if not m:
        raise ValueError(f"constraint {text!r}: expected METRIC>=VALUE or METRIC<=VALUE")
    try:
        limit = float(m.group(3))
    except ValueError:
        raise ValueError(f"constraint {text!r}: {m.group(3)!r} is not a number") from None
    if not math.isfinite(limit):
        raise ValueError(f"constraint {text!r}: the limit must be finite")
    return Constraint(m.group(1), m.group(2), limit)


def check_problem(decisions: list[Decision], objectives: list[Objective], constraints: list[Constraint]) -> None:
    """ValueError naming the bad part: fields, bounds, metric names, one or two objectives."""
    if not decisions or len({d.field for d in decisions}) != len(decisions):
        raise ValueError("vary: give one or more distinct decision fields")
    for d in decisions:
        if d.field not in NUMERIC_FIELDS:
            raise ValueError(f"vary {d.field}: not a numeric scenario field")
        lo, hi = field_range(d.field)
        if not lo <= d.low < d.high <= hi:
            raise ValueError(f"vary {d.field}: need {lo:g} <= MIN < MAX <= {hi:g}")
    if not 1 <= len(objectives) <= 2:
        raise ValueError("objective: give one objective (or two for a Pareto front)")
    for o in objectives:
        if o.metric not in METRICS:
            raise ValueError(f"objective {o.metric}: not a study metric")
        if (o.sense == "target") != (o.target is not None and math.isfinite(o.target)):
            raise ValueError(f"objective {o.metric}: a target needs a finite value, other senses none")
    for c in constraints:
        if c.metric not in METRICS:
            raise ValueError(f"constraint {c.metric}: not a study metric")


@dataclass(frozen=True)
class ConstraintCheck:
    metric: str
    value: float | None
    limit: float
    sense: str
    ok: bool


@dataclass(frozen=True)
class Design:
    """A design written out as a scenario and re-solved through the normal solve path."""

    decisions: dict[str, float]
    scenario: Scenario
    objective_values: list[float | None]
    constraints: list[ConstraintCheck]

    @property
    def feasible(self) -> bool:
        return all(c.ok for c in self.constraints)


@dataclass(frozen=True)
class OptimizeResult:
    feasible: bool
    best: Design | None
    start_values: list[float | None]
    objectives: list[Objective]
    message: str
    evaluations: int
    seed: int
    front: list[Design] = field(default_factory=list)
    generations: int = 0
    history: list[dict[str, Any]] = field(default_factory=list)  # per batch: evaluations, best so far (SI)
    bounds: list[dict[str, Any]] = field(default_factory=list)  # per decision: value, bounds, at_bound
    warnings: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, Any]:
        """The JSON of `flipflow optimize --json`."""
        objs = [{"metric": o.metric, "sense": o.sense, "target": o.target, "unit": METRIC_UNITS[o.metric],
                 "value": None if self.best is None else self.best.objective_values[k],
                 "start_value": self.start_values[k],
                 "shown": None if self.best is None else shown(o.metric, self.best.objective_values[k])}
                for k, o in enumerate(self.objectives)]
        return {"feasible": self.feasible, "generations": self.generations, "history": self.history,
                "decision_bounds": self.bounds, "warnings": self.warnings,
                "params": None if self.best is None else self.best.scenario.model_dump(),
                "decisions": None if self.best is None else self.best.decisions,
                "objective": objs[0], "objectives": objs,
                "constraints": [] if self.best is None else [asdict(c) for c in self.best.constraints],
                "message": self.message, "evaluations": self.evaluations, "seed": self.seed,
                "front": [{"decisions": d.decisions, "params": d.scenario.model_dump(),
                           "objective_values": d.objective_values} for d in self.front]}


def _finite(v: float) -> float | None:
    return float(v) if math.isfinite(v) else None


def resolve_design(base: dict[str, Any], decisions: dict[str, float], objectives: list[Objective],
                   constraints: list[Constraint]) -> Design:
    """Write the decisions out as a scenario (speed moved), re-solve it, check the constraints again."""
    scenario = moved_sample(base, decisions)
    row = solved_metrics(scenario)
    checks = []
    for c in constraints:
        value = row[metric_index(c.metric)]
        ok = bool(c.violation(np.array(value), slack=RECHECK_TOL) == 0.0)
        checks.append(ConstraintCheck(c.metric, _finite(value), c.limit, c.sense, ok))
    return Design(decisions, scenario, [_finite(row[metric_index(o.metric)]) for o in objectives], checks)


def _scale(value: float | None, objective: Objective) -> float:
    ref = objective.target if objective.sense == "target" else value
    return abs(ref) if ref is not None and math.isfinite(ref) and ref != 0 else 1.0


POLISH_STEP = 1e-5  # finite-difference step of the polish, as a fraction of each decision's range


def _polish(f: Callable, x: np.ndarray, bounds: Any, constraints: Any = ()) -> OptimizeResult_:
    """L-BFGS-B from the best member in unit coordinates (each decision's range mapped onto [0, 1]),
    with a budget of 20 evaluations per decision; a run stopped by its budget counts as finished
    (scipy keeps the polished point only if it is better)."""
    lo, hi = np.asarray(bounds.lb, dtype=float), np.asarray(bounds.ub, dtype=float)
    res = minimize(lambda u: f(lo + u * (hi - lo)), (x - lo) / (hi - lo), method="L-BFGS-B",
                   bounds=[(0.0, 1.0)] * len(x), options={"maxfun": 20 * (len(x) + 1), "eps": POLISH_STEP})
    res.x = np.clip(lo + res.x * (hi - lo), lo, hi)
    res.success = bool(np.isfinite(res.fun))
    return res


def shown(metric: str, value: float | None) -> str:
    """A metric's value in words with its unit: mm for lengths, g beside m/s², kN for forces."""
    if value is None:
        return "undefined"
    unit = METRIC_UNITS[metric]
    if unit == "m":
        return f"{value * 1e3:.6g} mm"
    if unit in ("m/s²", "m/s2"):
        return f"{value:.6g} m/s² ({value / G_M_S2:.4g} g)"
    if unit == "N":
        return f"{value / 1e3:.6g} kN"
    return f"{value:.6g}" if unit == "-" else f"{value:.6g} {unit}"


def bound_report(decisions: list[Decision], x: dict[str, float]) -> tuple[list[dict[str, Any]], list[str]]:
    """Each decision's value and bounds, whether it ended within BOUND_FRACTION of its range of a bound,
    and a warning to widen the bound for each that did."""
    rows, warnings = [], []
    for d in decisions:
        v, tol = x[d.field], BOUND_FRACTION * (d.high - d.low)
        at = "low" if v - d.low <= tol else "high" if d.high - v <= tol else None
        rows.append({"field": d.field, "value": v, "low": d.low, "high": d.high, "at_bound": at})
        if at is not None:
            edge = d.low if at == "low" else d.high
            warnings.append(f"{d.field} ended at its {'lower' if at == 'low' else 'upper'} bound {edge:.6g} "
                            f"(within {100 * BOUND_FRACTION:g} % of its range): the optimum may lie beyond it, "
                            "widen the bound")
    return rows, warnings


def optimize(base: Scenario, decisions: list[Decision], objectives: list[Objective],
             constraints: list[Constraint] = (), seed: int = 1, popsize: int = 10, maxiter: int = 30,
             address: str | None = None, threads: int = 2, cancel: threading.Event | None = None,
             on_progress: Callable[[int], None] | None = None) -> OptimizeResult:
    """The best design within the decision bounds (see the module docstring); never raises for an
    infeasible problem: the result says so in words."""
    constraints = list(constraints)
    check_problem(decisions, objectives, constraints)
    for name, value, hi in (("seed", seed, 2**63), ("popsize", popsize, 100), ("maxiter", maxiter, 1000)):
        if not (0 if name == "seed" else 1) <= value <= hi:
            raise ValueError(f"{name}: {value} is outside its range")
    base_params = base.model_dump()
    start_row = solved_metrics(base)
    start = [_finite(start_row[metric_index(o.metric)]) for o in objectives]
    with dask_client(address) if address else nullcontext() as client:
        def evaluate(samples: list[dict[str, float]]) -> np.ndarray:
            size = max(1, -(-len(samples) // max(threads, 2)))
            if client is not None:
                return run_on_client(client, base_params, samples, size, cancel=cancel)
            return run_local(base_params, samples, size, cancel=cancel, threads=threads)

        search = Search(evaluate, decisions, objectives, constraints, [_scale(v, o) for v, o in zip(start, objectives)],
                        on_progress)
        x0 = [base_params[d.field] for d in decisions]
        inside = all(d.low <= v <= d.high for d, v in zip(decisions, x0))
        limits = [NonlinearConstraint(search.constraint_fn, -np.inf, 0.0)] if constraints else ()
        with warnings.catch_warnings():  # scipy's note that it polishes from an infeasible design: said in words
            warnings.filterwarnings("ignore", "differential evolution didn't find", UserWarning)
            res = differential_evolution(
            search, [(d.low, d.high) for d in decisions], rng=np.random.default_rng(seed), popsize=popsize,
                maxiter=maxiter, tol=1e-3, polish=_polish, updating="deferred", vectorized=True,
                x0=x0 if inside else None, constraints=limits)
    return _result(base_params, search, decisions, objectives, constraints, start, seed, int(res.nit))


def _designs(base: dict[str, Any], search: Search, vectors: list[np.ndarray], objectives: list[Objective],
             constraints: list[Constraint]) -> list[Design]:
    return [resolve_design(base, {d.field: float(v) for d, v in zip(search.decisions, x)}, objectives, constraints)
            for x in vectors]


def _violation(design: Design, constraints: list[Constraint]) -> float:
    """A re-solved design's total relative violation (an undefined value counts 1 per constraint)."""
    return sum(float(c.violation(np.array(np.nan if k.value is None else k.value), slack=RECHECK_TOL))
               for c, k in zip(constraints, design.constraints))


def _result(base: dict[str, Any], search: Search, decisions: list[Decision], objectives: list[Objective],
            constraints: list[Constraint], start: list[float | None], seed: int, generations: int) -> OptimizeResult:
    n = len(search.rows)
    common = {"generations": generations, "history": search.history}
    rows = np.array(search.rows)
    if not np.isfinite(rows).any(axis=1).any():
        reasons = refusal_reasons(base, search.samples(np.array(search.xs[:1])), rows[:1], 1)
        why = reasons[0]["reason"] if reasons else "the model refused it"
        return OptimizeResult(False, None, start, objectives, f"every design the search tried was refused ({why})",
                              n, seed, **common)
    candidates = _designs(base, search, search.ranked(True, RESOLVE_CANDIDATES), objectives, constraints)
    feasible = [d for d in candidates if d.feasible]
    if feasible:
        best = feasible[0]
    else:
        closest = _designs(base, search, search.ranked(False, RESOLVE_CANDIDATES), objectives, constraints)
        best = min(closest + candidates, key=lambda d: _violation(d, constraints))
    bounds, warnings = bound_report(decisions, best.decisions)
    where = ", ".join(f"{k} = {v:.6g}" for k, v in best.decisions.items())
    common.update(bounds=bounds, warnings=warnings)
    if not best.feasible:
        misses = [f"{c.metric} {c.sense} {k.shown:.6g} (value {c.value:.6g}, misses by "
                  f"{100 * float(k.violation(np.array(c.value))):.3g} %)" if c.value is not None
                  else f"{c.metric} {c.sense} {k.shown:.6g} (undefined)"
                  for c, k in zip(best.constraints, constraints) if not c.ok]
        how = ("no design within the bounds meets every constraint; the closest found" if not candidates
               else "the designs that met the constraints in the search did not when re-solved; the closest")
        return OptimizeResult(False, best, start, objectives, f"{how} ({where}) misses " + "; ".join(misses)
                              + f" (after {generations} generations, {n} designs)", n, seed, **common)
    told = "; ".join(f"{o.sense} {o.metric}" + (f" = {o.target:.6g}" if o.target is not None else "")
                     + f": {shown(o.metric, v)} (start {shown(o.metric, s)})"
                     for o, v, s in zip(objectives, best.objective_values, start))
    message = f"{told} with {where}; " + ("every constraint met when re-solved" if constraints else "no constraints")
    if warnings:
        message += "; " + "; ".join(warnings)
    front = []
    if len(objectives) == 2:
        front = [d for d in _designs(base, search, search.feasible_front(FRONT_POINTS), objectives, constraints)
                 if d.feasible]
    return OptimizeResult(True, best, start, objectives, message, n, seed, front, **common)
