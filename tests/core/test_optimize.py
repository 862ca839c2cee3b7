"""Constrained optimisation: the best design re-solves within its constraints, beats the start, is the
same for the same seed; an impossible band is reported in words; two objectives give a front."""

from __future__ import annotations

import numpy as np
import pytest

from flipflow.core.checks import run_design_checks
from flipflow.core.metrics import metric_index, solved_metrics
from flipflow.core.model import FlipFlowModel
from flipflow.core.optimize import Constraint, Decision, Objective, RECHECK_TOL, optimize, parse_constraint
from flipflow.core.scenario import Scenario, resolve
from flipflow.core.speed import same_machine_at

DECISIONS = [Decision("speed_rpm", 700.0, 1000.0), Decision("k2x_N_per_m", 2.5e6, 5.0e6)]
BAND = [parse_constraint("resonance_margin_min>=0.10"), parse_constraint("main_stroke_m >= 0.0085"),
        parse_constraint("main_stroke_m<=0.0095")]
SMALL = {"popsize": 5, "maxiter": 6}


@pytest.fixture(scope="module")
def best():
    return optimize(resolve(), DECISIONS, [Objective("floating_stroke_m", "maximize")], BAND, seed=3, **SMALL)


def test_the_best_design_meets_every_constraint_when_re_solved(best):
    assert best.feasible, best.message
    params = Scenario.model_validate(best.to_dict()["params"])
    x = best.best.decisions
    assert params == same_machine_at(resolve().with_changes(k2x_N_per_m=x["k2x_N_per_m"]), x["speed_rpm"])
    model = FlipFlowModel(params)
    solved = model.run_solve()
    checks = run_design_checks(model, solved=solved)
    margin = min(abs(r.relative_distance) for r in checks.resonance_margins)
    stroke = checks.indicators.main_stroke_pp
    assert margin >= 0.10 * (1 - RECHECK_TOL)
    assert 0.0085 * (1 - RECHECK_TOL) <= stroke <= 0.0095 * (1 + RECHECK_TOL)
    assert all(c["ok"] for c in best.to_dict()["constraints"])
    assert checks.indicators.stroke_x2_pp == pytest.approx(best.best.objective_values[0], rel=1e-12)


def test_the_best_design_beats_the_start(best):
    obj = best.to_dict()["objective"]
    assert obj["value"] > obj["start_value"] and obj["metric"] == "floating_stroke_m"
    assert "every constraint met when re-solved" in best.message


def test_the_same_seed_gives_the_same_design(best):
    again = optimize(resolve(), DECISIONS, [Objective("floating_stroke_m", "maximize")], BAND, seed=3, threads=1,
                     **SMALL)
    assert again.to_dict() == best.to_dict()


def test_a_band_no_speed_reaches_is_reported_in_words():
    res = optimize(resolve(), DECISIONS[:1], [Objective("floating_stroke_m", "maximize")],
                   [Constraint("main_stroke_m", ">=", 0.5)], seed=1, **SMALL)
    assert not res.feasible
    assert res.message.startswith("no design within the bounds meets every constraint")
    assert "main_stroke_m >= 0.5 (value 0.0" in res.message
    assert res.to_dict()["constraints"][0]["ok"] is False


def test_a_target_is_approached():
    res = optimize(resolve(), DECISIONS[:1], [Objective("machine_index", "target", 4.0)], seed=2, **SMALL)
    assert res.feasible and res.best.objective_values[0] == pytest.approx(4.0, rel=2e-3)


def test_two_objectives_give_a_non_dominated_front():
    res = optimize(resolve(), DECISIONS, [Objective("floating_stroke_m", "maximize"),
                                          Objective("isolation_ratio_side", "minimize")], BAND[:1], seed=5, **SMALL)
    assert res.feasible and len(res.front) >= 2
    pts = np.array([[-d.objective_values[0], d.objective_values[1]] for d in res.front])
    for i, p in enumerate(pts):
        dominated = np.all(pts <= p * (1 + 1e-3), axis=1) & np.any(pts < p * (1 - 1e-3), axis=1)
        assert not dominated[np.arange(len(pts)) != i].any()
    assert all(d.feasible for d in res.front)


@pytest.mark.parametrize("kwargs, words", [
    ({"decisions": [Decision("gamma_deg", 0, 90)]}, "vary gamma_deg"),
    ({"decisions": [Decision("nonsense", 0, 1)]}, "vary nonsense"),
    ({"objectives": [Objective("stroke", "maximize")]}, "objective stroke"),
    ({"objectives": [Objective("machine_index", "target")]}, "target needs"),
    ({"constraints": [Constraint("nope", ">=", 1.0)]}, "constraint nope"),
])
def test_bad_problems_are_refused_naming_the_part(kwargs, words):
    args = {"decisions": DECISIONS, "objectives": [Objective("floating_stroke_m", "maximize")], "constraints": []}
    args.update(kwargs)
    with pytest.raises(ValueError, match=words):
        optimize(resolve(), args["decisions"], args["objectives"], args["constraints"], **SMALL)


@pytest.mark.parametrize("text", ["main_stroke_m > 1", "main_stroke_m>=x", "main_stroke_m>=inf", ">=1"])
def test_bad_constraints_are_refused(text):
    with pytest.raises(ValueError, match="constraint"):
        parse_constraint(text)


def test_dask_gives_the_same_design_as_in_process():
    args = (resolve(), DECISIONS[:1], [Objective("machine_index", "target", 4.0)])
    local = optimize(*args, seed=8, popsize=4, maxiter=3)
    remote = optimize(*args, seed=8, popsize=4, maxiter=3, address="local")
    assert remote.evaluations == local.evaluations
    assert remote.best.decisions["speed_rpm"] == pytest.approx(local.best.decisions["speed_rpm"], rel=1e-9)
    assert remote.best.objective_values[0] == pytest.approx(local.best.objective_values[0], rel=1e-9)


# A narrow feasible region (checked by grids of the study engine, default preset): maximise the floating
# frame's stroke over speed 600-1200 rpm and k2y 5e7-6e8 N/m with 3 <= K <= 5 and a resonance margin of
# at least 15 %. On a 30 x 30 grid 14 of 900 points are feasible (best 9.20 mm at 1034 rpm); a 41 x 41
# grid over 990-1010 rpm, 5e7-7e7 N/m puts the optimum at 10.34 mm (1000 rpm, 6.05e7 N/m, K = 4.99,
# margin 0.152: both constraints active).
NARROW = ([Decision("speed_rpm", 600.0, 1200.0), Decision("k2y_N_per_m", 5e7, 6e8)],
          [Objective("floating_stroke_m", "maximize")],
          [parse_constraint(c) for c in ("machine_index>=3", "machine_index<=5", "resonance_margin_min>=0.15")])
NARROW_OPTIMUM_M = 10.34e-3


@pytest.mark.parametrize("seed", [1, 2, 3, 4, 5])
def test_a_narrow_feasible_region_is_found_at_the_default_budget(seed):
    res = optimize(resolve(), *NARROW, seed=seed)
    assert res.feasible, res.message
    assert res.best.objective_values[0] >= 0.99 * NARROW_OPTIMUM_M  # within 1 % of the grid's optimum
    solved = solved_metrics(Scenario.model_validate(res.to_dict()["params"]))
    assert 3 * (1 - RECHECK_TOL) <= solved[metric_index("machine_index")] <= 5 * (1 + RECHECK_TOL)
    assert solved[metric_index("resonance_margin_min")] >= 0.15 * (1 - RECHECK_TOL)
    body = res.to_dict()
    assert body["generations"] == 30 and body["history"][-1]["evaluations"] == body["evaluations"]
    best = [h["best_objective"] for h in body["history"] if h["best_objective"] is not None]
    assert best == sorted(best) and best[-1] >= res.best.objective_values[0] * (1 - 1e-3)
    assert body["objective"]["shown"].endswith(" mm") and " mm (start " in res.message


def test_an_impossible_problem_is_infeasible_after_the_whole_budget_and_names_the_closest_design():
    decisions = [Decision("speed_rpm", 700.0, 1000.0)]
    res = optimize(resolve(), decisions, [Objective("floating_stroke_m", "maximize")],
                   [Constraint("main_stroke_m", ">=", 0.05)], seed=2, popsize=5, maxiter=8)
    assert not res.feasible and res.generations == 8
    assert "misses by" in res.message and "after 8 generations" in res.message
    # the closest design is the one of largest main stroke: a grid of the speed range confirms it
    grid = [solved_metrics(same_machine_at(resolve(), n))[metric_index("main_stroke_m")] for n in np.linspace(700, 1000, 31)]
    assert res.best.constraints[0].value >= max(grid) * (1 - 1e-3)


def test_a_decision_ending_on_its_bound_is_told_to_widen_it():
    res = optimize(resolve(), [Decision("speed_rpm", 700.0, 800.0)], [Objective("main_stroke_m", "minimize")],
                   seed=1, popsize=5, maxiter=6)
    (row,) = res.to_dict()["decision_bounds"]
    assert row["field"] == "speed_rpm" and row["at_bound"] in ("low", "high")
    assert res.warnings and "widen the bound" in res.warnings[0] and "widen the bound" in res.message


def test_dask_gives_the_same_constrained_design_as_in_process():
    args = (resolve(), NARROW[0], NARROW[1], NARROW[2])
    local = optimize(*args, seed=4, popsize=4, maxiter=4)
    remote = optimize(*args, seed=4, popsize=4, maxiter=4, address="local")
    assert remote.to_dict() == local.to_dict()
