"""The search of core.optimize: one evaluation per design, shared by scipy's objective and constraint calls.

scipy's `differential_evolution(constraints=...)` applies Lampinen's feasibility rules: a feasible trial
beats an infeasible one, two feasible ones compare by objective, two infeasible ones by their
constraint violations; infeasible members have infinite energy, so its convergence test cannot pass
while any member is infeasible and an all-infeasible population searches for the whole budget.
scipy asks the constraint function for a whole (vectorised) population first and the objective for its
feasible members; both read the metrics of one batch evaluation, cached by decision vector.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from .metrics import METRICS, metric_index

RECHECK_TOL = 1e-4
REFUSED_VIOLATION = 1e3  # a design the model refuses misses each constraint by this much (relative)
INFEASIBLE = 1e9  # the polish's energy of an infeasible design: INFEASIBLE + its violation
REFUSED = 1e12  # the energy of a design whose objective is undefined


class Search:
    """The energies, constraint violations and history of one search (every evaluation kept)."""

    def __init__(self, evaluate: Callable[[list[dict[str, float]]], np.ndarray], decisions: list[Any],
                 objectives: list[Any], constraints: list[Any], scales: list[float],
                 on_progress: Callable[[int], None] | None):
        self.evaluate, self.decisions = evaluate, decisions
        self.objectives, self.constraints, self.scales = objectives, constraints, scales
        self.on_progress = on_progress
        self.cache: dict[bytes, np.ndarray] = {}
        self.xs: list[np.ndarray] = []
        self.rows: list[np.ndarray] = []
        self.history: list[dict[str, float | int | None]] = []

    def samples(self, X: np.ndarray) -> list[dict[str, float]]:
        return [{d.field: float(x[j]) for j, d in enumerate(self.decisions)} for x in X]

    def rows_of(self, X: np.ndarray) -> np.ndarray:
        """The metrics of the designs X (S, D): those not seen yet evaluated in one batch."""
        keys = [np.ascontiguousarray(x).tobytes() for x in X]
        new = [i for i, k in enumerate(keys) if k not in self.cache]
        new = list({keys[i]: i for i in new}.values())
        if new:
            rows = self.evaluate(self.samples(X[new]))
            for i, row in zip(new, rows):
                self.cache[keys[i]] = row
                self.xs.append(np.array(X[i]))
                self.rows.append(row)
            self._record()
            if self.on_progress:
                self.on_progress(len(self.rows))
        return np.array([self.cache[k] for k in keys]).reshape(len(keys), len(METRICS))

    def costs(self, rows: np.ndarray) -> np.ndarray:
        """(designs, objectives) costs in start-normalised units."""
        return np.column_stack([o.cost(rows[:, metric_index(o.metric)], s) for o, s in zip(self.objectives, self.scales)])

    def violation_matrix(self, rows: np.ndarray) -> np.ndarray:
        """(designs, constraints) relative violations, each limit tightened by RECHECK_TOL; an undefined
        value misses by REFUSED_VIOLATION."""
        out = np.zeros((len(rows), len(self.constraints)))
        for j, c in enumerate(self.constraints):
            value = rows[:, metric_index(c.metric)]
            out[:, j] = np.where(np.isfinite(value), c.violation(value, slack=-RECHECK_TOL), REFUSED_VIOLATION)
        return out

    def violations(self, rows: np.ndarray) -> np.ndarray:
        return self.violation_matrix(rows).sum(axis=1)

    def constraint_fn(self, x: np.ndarray) -> np.ndarray:
        """scipy's constraint function: (D,) -> (C,), vectorised (D, S) -> (C, S); feasible at <= 0."""
        X = np.atleast_2d(np.asarray(x, dtype=float).T)
        v = self.violation_matrix(self.rows_of(X)).T
        return v[:, 0] if np.ndim(x) == 1 else v

    def __call__(self, x: np.ndarray) -> np.ndarray | float:
        """The energy: the mean normalised cost; for an infeasible design (only the polish asks for one)
        INFEASIBLE + its violation; REFUSED where undefined."""
        X = np.atleast_2d(np.asarray(x, dtype=float).T)  # (S, D); the polish sends one x of shape (D,)
        rows = self.rows_of(X)
        viol = self.violations(rows)
        energy = np.where(viol > 0, INFEASIBLE + viol, self.costs(rows).mean(axis=1))
        energy = np.where(np.isfinite(energy), energy, REFUSED)
        return energy if np.ndim(x) > 1 else float(energy[0])

    def _record(self) -> None:
        """One history entry per batch: designs so far, the best feasible first objective so far (SI)
        and the least total violation so far."""
        rows = np.array(self.rows)
        viol = self.violations(rows)
        cost = self.costs(rows).mean(axis=1)
        ok = (viol == 0) & np.isfinite(cost)
        best = None
        if ok.any():
            i = int(np.flatnonzero(ok)[np.argmin(cost[ok])])
            value = rows[i, metric_index(self.objectives[0].metric)]
            best = float(value) if np.isfinite(value) else None
        self.history.append({"evaluations": len(rows), "best_objective": best,
                             "least_violation": float(np.min(viol)) if len(viol) else None})

    def ranked(self, feasible: bool, count: int) -> list[np.ndarray]:
        """Decision vectors of up to `count` evaluated designs: the best feasible by cost, or the least
        violating (ties by cost)."""
        if not self.rows:
            return []
        rows, xs = np.array(self.rows), np.array(self.xs)
        viol, cost = self.violations(rows), self.costs(rows).mean(axis=1)
        if feasible:
            idx = np.flatnonzero((viol == 0) & np.isfinite(cost))
            order = idx[np.argsort(cost[idx], kind="stable")]
        else:  # the least violating; of equally violating ones the better objective
            order = np.lexsort((np.where(np.isfinite(cost), cost, np.inf), viol))
        return [xs[i] for i in order[:count]]

    def feasible_front(self, points: int) -> list[np.ndarray]:
        """Decision vectors of the non-dominated feasible evaluations, thinned to `points`."""
        rows, xs = np.array(self.rows), np.array(self.xs)
        ok = (self.violations(rows) == 0) & np.isfinite(self.costs(rows)).all(axis=1)
        costs, xs = self.costs(rows)[ok], xs[ok]
        keep = [i for i in range(len(costs))
                if not np.any(np.all(costs <= costs[i], axis=1) & np.any(costs < costs[i], axis=1))]
        keep = sorted(set(keep), key=lambda i: costs[i, 0])
        picked = list({tuple(xs[i]): i for i in keep}.values())
        if len(picked) > points:
            picked = [picked[int(k)] for k in np.linspace(0, len(picked) - 1, points).round()]
        return [xs[i] for i in picked]
