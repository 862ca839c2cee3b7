"""`flipflow sensitivity` and `flipflow optimize`: the JSON shapes of the design assistant, the same
numbers as core, bad flags exit 2 naming the flag."""

from __future__ import annotations

import json

import pytest

from flipflow.app.cli import main
from flipflow.core.metrics import METRICS
from flipflow.core.optimize import Constraint, Decision, Objective, optimize
from flipflow.core.scenario import resolve
from flipflow.core.sensitivity import field_distribution, run_sobol

from .cli_support import flipflow, flipflow_process


def test_sensitivity_json_is_the_core_result():
    out = flipflow("sensitivity", "--field", "k2x_N_per_m=normal:3.511e6:3.5e5", "--field",
                   "speed_rpm=uniform:780:840", "--n", "8", "--seed", "4", "--set", "binding_coefficient=0.3",
                   "--tornado", "--json")
    assert out.returncode == 0, out.stderr
    body = json.loads(out.stdout)
    assert body["n_base"] == 8 and body["n_samples"] == 32 and body["valid"] == 32
    assert set(body["metrics"]) == set(METRICS)
    row = body["metrics"]["amplitude_with_x2_m"]
    assert set(row) >= {"S1", "S1_conf", "ST", "ST_conf"} and set(row["S1"]) == {"k2x_N_per_m", "speed_rpm"}
    base = resolve(None, {"binding_coefficient": 0.3}).model_dump()
    ref = run_sobol(base, [field_distribution("k2x_N_per_m", "normal", 3.511e6, 3.5e5),
                           field_distribution("speed_rpm", "uniform", 780, 840)], 8, seed=4).to_dict()
    assert row["ST"] == pytest.approx(ref["metrics"]["amplitude_with_x2_m"]["ST"], rel=1e-9)
    assert body["tornado"]["fields"]["speed_rpm"] == {"low": 780, "high": 840}


def test_optimize_json_is_the_core_result():
    out = flipflow("optimize", "--vary", "speed_rpm=700:1000", "--target", "machine_index=4",
                   "--constraint", "resonance_margin_min>=0.1", "--popsize", "4", "--maxiter", "3", "--seed", "2",
                   "--json")
    assert out.returncode == 0, out.stderr
    body = json.loads(out.stdout)
    ref = optimize(resolve(), [Decision("speed_rpm", 700, 1000)], [Objective("machine_index", "target", 4.0)],
                   [Constraint("resonance_margin_min", ">=", 0.1)], seed=2, popsize=4, maxiter=3).to_dict()
    assert body == json.loads(json.dumps(ref))
    assert set(body) >= {"feasible", "params", "objective", "constraints", "message"}
    assert set(body["objective"]) >= {"metric", "value", "start_value"}
    assert set(body["constraints"][0]) == {"metric", "value", "limit", "sense", "ok"}
    assert body["params"]["speed_rpm"] == body["decisions"]["speed_rpm"]


@pytest.mark.parametrize("args, flag", [
    (["sensitivity", "--field", "k2x_N_per_m=beta:1:2"], "--field k2x_N_per_m"),
    (["sensitivity", "--field", "k2x_N_per_m=uniform:1e6"], "--field k2x_N_per_m"),
    (["sensitivity", "--field", "gamma_deg=uniform:0:90"], "--field gamma_deg"),
    (["sensitivity", "--field", "k2x_N_per_m=uniform:2e6:4e6", "--n", "100"], "--n"),
    (["sensitivity"], "--field"),
    (["sensitivity", "--field", "k2x_N_per_m=uniform:2e6:4e6", "--set", "gamma_deg=50"], "gamma_deg"),
    (["optimize", "--vary", "speed_rpm=700:1000"], "--maximize/--minimize/--target"),
    (["optimize", "--vary", "speed_rpm=700", "--maximize", "main_stroke_m"], "--vary speed_rpm"),
    (["optimize", "--vary", "speed_rpm=1000:700", "--maximize", "main_stroke_m"], "--vary speed_rpm"),
    (["optimize", "--vary", "speed_rpm=700:1000", "--maximize", "stroke"], "--maximize/--minimize/--target"),
    (["optimize", "--vary", "speed_rpm=700:1000", "--target", "machine_index"], "--target"),
    (["optimize", "--vary", "speed_rpm=700:1000", "--maximize", "main_stroke_m", "--constraint", "x>1"],
     "--constraint"),
    (["optimize", "--vary", "speed_rpm=700:1000", "--maximize", "main_stroke_m", "--popsize", "0"], "--popsize"),
    (["optimize", "--maximize", "main_stroke_m"], "--vary"),
])
def test_bad_flags_exit_2_naming_the_flag(args, flag, capsys):
    assert main(args) == 2
    err = capsys.readouterr().err
    assert err.startswith("flipflow: ") and flag in err, err


def test_bad_flags_exit_2_as_a_module_too():
    """`python -m flipflow.app.cli` runs its own copy of flipflow.app.cli: the design commands' errors still exit 2."""
    out = flipflow_process("optimize", "--vary", "speed_rpm=700:1000", "--maximize", "stroke")
    assert out.returncode == 2 and out.stderr == "flipflow: --maximize/--minimize/--target stroke: not a study metric\n"
    out = flipflow_process("sensitivity", "--field", "k2x_N_per_m=uniform:2e6:4e6", "--set", "gamma_deg=50")
    assert out.returncode == 2 and "gamma_deg: 50 is outside the valid range [0, 45]" in out.stderr
