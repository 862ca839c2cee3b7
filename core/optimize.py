"""Constrained design optimisation over decision fields (scipy's differential evolution, then polished).

Every candidate is a study sample (speed moved as the same machine, MODEL.md s.5) evaluated by the
study engine, in-process or on Dask; a whole population is one batch (`vectorized`,
`updating='deferred'`), so both paths see the same batches and give the same result for a seed.

Constraints enter by feasibility rules folded into one energy: a feasible design scores its objective
(normalised by the start design's value), any infeasible one scores INFEASIBLE + its normalised total
violation (worse than every feasible design, better the closer it is), a refused one REFUSED. In the
search each limit is tightened by RECHECK_TOL; the best design is then written out as a scenario,
re-solved through the normal solve path (`core.metrics.solved_metrics`) and its constraints checked
again, allowing RECHECK_TOL relative (the study and solve numerics differ by less).

Two objectives: the search minimises the equal-weight sum of both normalised objectives; the Pareto
front is the non-dominated set of every feasible design the search evaluated (not a dedicated
multi-objective method), thinned to FRONT_POINTS and each point re-solved like the best design.
"""

from __future__ import annotations

import math
import re
import threading
from contextlib import nullcontext
from dataclasses import asdict, dataclass, field
from typing import Any, Callable, Literal

import numpy as np
from scipy.optimize import OptimizeResult as OptimizeResult_, differential_evolution, minimize

from .designspace import dask_client, refusal_reasons, run_local, run_on_client
from .metrics import METRIC_UNITS, METRICS, metric_index, solved_metrics
from .scenario import NUMERIC_FIELDS, Scenario, field_range
from .speed import moved_sample

RECHECK_TOL = 1e-4
INFEASIBLE = 1e9
REFUSED = 1e12
FRONT_POINTS = 20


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

    def violation(self, value: np.ndarray, slack: float = 0.0) -> np.ndarray:
        """How far `value` misses the limit, relative to |limit| (floor 1e-300); NaN counts as 1.
        slack > 0 relaxes the limit by that fraction of |limit|, slack < 0 tightens it."""
        scale = max(abs(self.limit), 1e-300)
        limit = self.limit - slack * scale if self.sense == ">=" else self.limit + slack * scale
        miss = limit - value if self.sense == ">=" else value - limit
        return np.where(np.isfinite(value), np.maximum(miss, 0.0) / scale, 1.0)

    def text(self) -> str:
        return f"{self.metric} {self.sense} {self.limit:.6g}"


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

    def to_dict(self) -> dict[str, Any]:
        """The JSON of `flipflow optimize --json`."""
        objs = [{"metric": o.metric, "sense": o.sense, "target": o.target, "unit": METRIC_UNITS[o.metric],
                 "value": None if self.best is None else self.best.objective_values[k],
                 "start_value": self.start_values[k]} for k, o in enumerate(self.objectives)]
        return {"feasible": self.feasible,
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


class _Search:
    """The energy of a population, with every evaluation kept (for the front and the count)."""

    def __init__(self, evaluate: Callable[[list[dict[str, float]]], np.ndarray], decisions: list[Decision],
                 objectives: list[Objective], constraints: list[Constraint], scales: list[float],
                 on_progress: Callable[[int], None] | None):
        self.evaluate, self.decisions = evaluate, decisions
        self.objectives, self.constraints, self.scales = objectives, constraints, scales
        self.on_progress = on_progress
        self.xs: list[np.ndarray] = []
        self.rows: list[np.ndarray] = []

    def samples(self, X: np.ndarray) -> list[dict[str, float]]:
        return [{d.field: float(x[j]) for j, d in enumerate(self.decisions)} for x in X]

    def costs(self, rows: np.ndarray) -> np.ndarray:
        """(evaluations, objectives) costs in start-normalised units."""
        return np.column_stack([o.cost(rows[:, metric_index(o.metric)], s) for o, s in zip(self.objectives, self.scales)])

    def violations(self, rows: np.ndarray) -> np.ndarray:
        total = np.zeros(len(rows))
        for c in self.constraints:
            total += c.violation(rows[:, metric_index(c.metric)], slack=-RECHECK_TOL)
        return total

    def __call__(self, x: np.ndarray) -> np.ndarray | float:
        X = np.atleast_2d(np.asarray(x, dtype=float).T)  # (S, D); polishing sends one x of shape (D,)
        rows = self.evaluate(self.samples(X))
        self.xs.extend(X)
        self.rows.extend(rows)
        if self.on_progress:
            self.on_progress(len(self.rows))
        cost = self.costs(rows).mean(axis=1)
        viol = self.violations(rows)
        energy = np.where(viol > 0, INFEASIBLE + viol, cost)
        energy = np.where(np.isfinite(energy), energy, REFUSED)
        return energy if np.ndim(x) > 1 else float(energy[0])

    def feasible_front(self) -> list[np.ndarray]:
        """Decision vectors of the non-dominated feasible evaluations, thinned to FRONT_POINTS."""
        rows, xs = np.array(self.rows), np.array(self.xs)
        ok = (self.violations(rows) == 0) & np.isfinite(self.costs(rows)).all(axis=1)
        costs, xs = self.costs(rows)[ok], xs[ok]
        keep = [i for i in range(len(costs))
                if not np.any(np.all(costs <= costs[i], axis=1) & np.any(costs < costs[i], axis=1))]
        keep = sorted(set(keep), key=lambda i: costs[i, 0])
        unique = {tuple(xs[i]): i for i in keep}
        picked = list(unique.values())
        if len(picked) > FRONT_POINTS:
            picked = [picked[int(k)] for k in np.linspace(0, len(picked) - 1, FRONT_POINTS).round()]
        return [xs[i] for i in picked]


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

        search = _Search(evaluate, decisions, objectives, constraints, [_scale(v, o) for v, o in zip(start, objectives)],
                         on_progress)
        x0 = [base_params[d.field] for d in decisions]
        inside = all(d.low <= v <= d.high for d, v in zip(decisions, x0))
        res = differential_evolution(
            search, [(d.low, d.high) for d in decisions], rng=np.random.default_rng(seed), popsize=popsize,
            maxiter=maxiter, tol=1e-3, polish=_polish, updating="deferred", vectorized=True,
            x0=x0 if inside else None)
    best_x = {d.field: float(v) for d, v in zip(decisions, res.x)}
    return _result(base_params, search, best_x, float(res.fun), objectives, constraints, start, seed)


def _result(base: dict[str, Any], search: _Search, best_x: dict[str, float], energy: float,
            objectives: list[Objective], constraints: list[Constraint], start: list[float | None],
            seed: int) -> OptimizeResult:
    n = len(search.rows)
    if energy >= REFUSED:
        reasons = refusal_reasons(base, search.samples(np.array(search.xs[:1])), np.array(search.rows[:1]), 1)
        why = reasons[0]["reason"] if reasons else "the model refused it"
        return OptimizeResult(False, None, start, objectives,
                              f"every design the search tried was refused ({why})", n, seed)
    best = resolve_design(base, best_x, objectives, constraints)
    where = ", ".join(f"{k} = {v:.6g}" for k, v in best_x.items())
    misses = [f"{c.metric} {c.sense} {c.limit:.6g} (value {c.value:.6g})" if c.value is not None
              else f"{c.metric} {c.sense} {c.limit:.6g} (undefined)" for c in best.constraints if not c.ok]
    if not best.feasible:
        how = ("no design within the bounds meets every constraint; the closest found" if energy >= INFEASIBLE
               else "the best design found met the constraints in the search but not when re-solved:")
        return OptimizeResult(False, best, start, objectives, f"{how} ({where}) misses " + "; ".join(misses), n, seed)
    told = "; ".join(f"{o.sense} {o.metric}" + (f" = {o.target:.6g}" if o.target is not None else "")
                     + f": {v:.6g} {METRIC_UNITS[o.metric]} (start {s:.6g} {METRIC_UNITS[o.metric]})" if v is not None and s is not None
                     else f"{o.sense} {o.metric}: undefined" for o, v, s in zip(objectives, best.objective_values, start))
    message = f"{told} with {where}; " + ("every constraint met when re-solved" if constraints else "no constraints")
    front = []
    if len(objectives) == 2:
        front = [d for d in (resolve_design(base, {k.field: float(v) for k, v in zip(search.decisions, x)},
                                            objectives, constraints) for x in search.feasible_front()) if d.feasible]
    return OptimizeResult(True, best, start, objectives, message, n, seed, front)
