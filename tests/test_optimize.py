"""Constrained optimisation: the best design re-solves within its constraints, beats the start, is the
same for the same seed; an impossible band is reported in words; two objectives give a front."""

from __future__ import annotations

import numpy as np
import pytest

from flipflow.core.checks import run_design_checks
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
