"""`flipflow sensitivity` and `flipflow optimize`: the JSON shapes of the design assistant, the same
numbers as core, bad flags exit 2 naming the flag."""

from __future__ import annotations

import json

import pytest

from flipflow.app.cli.commands import main
from flipflow.core.metrics import METRICS
from flipflow.core.optimize import Constraint, Decision, Objective, optimize
from flipflow.core.scenario import resolve
from flipflow.core.sensitivity import field_distribution, run_sobol

from tests.support.cli_support import flipflow, flipflow_process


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
    """`python -m flipflow.app.cli.commands` runs its own copy of flipflow.app.cli.commands: the design commands' errors still exit 2."""
    out = flipflow_process("optimize", "--vary", "speed_rpm=700:1000", "--maximize", "stroke")
    assert out.returncode == 2 and out.stderr == "flipflow: --maximize/--minimize/--target stroke: not a study metric\n"
    out = flipflow_process("sensitivity", "--field", "k2x_N_per_m=uniform:2e6:4e6", "--set", "gamma_deg=50")
    assert out.returncode == 2 and "gamma_deg: 50 is outside the valid range [0, 45]" in out.stderr


MEET = ["optimize", "--vary", "speed_rpm=700:1000", "--vary", "J1_kg_m2=2000:200000", "--vary", "k1y_N_per_m=2e6:2e7",
        "--vary", "m0e_kg_m=80:200", "--maximize", "floating_stroke_m", "--meet-targets", "--json"]


def test_meet_targets_gives_a_design_whose_re_solve_passes_every_key_figure():
    out = flipflow(*MEET)
    assert out.returncode == 0, out.stderr
    body = json.loads(out.stdout)
    assert body["feasible"], body["message"]
    assert {c["metric"] for c in body["constraints"]} == {"machine_index", "main_stroke_m", "floating_stroke_m",
                                                          "floating_accel_m_s2", "foundation_force_ratio",
                                                          "resonance_margin_min", "rubber_shear_strain",
                                                          "rubber_compression_strain"}
    sets = [a for k, v in body["params"].items() for a in ("--set", f"{k}={v!r}" if isinstance(v, float) else f"{k}={v}")]
    solved = flipflow("solve", "--json", *sets)
    assert solved.returncode == 0, solved.stderr
    checks = json.loads(solved.stdout)["design_checks"]
    assert {k: v["status"] for k, v in checks["kpis"].items()} == dict.fromkeys(checks["kpis"], "pass")
    assert checks["spring_strain"]["shear_ok"] and checks["spring_strain"]["compression_ok"]


def test_meet_targets_names_the_target_it_cannot_meet_and_by_how_much():
    out = flipflow("optimize", "--vary", "speed_rpm=700:1000", "--maximize", "floating_stroke_m", "--meet-targets",
                   "--popsize", "4", "--maxiter", "4", "--json")
    assert out.returncode == 0, out.stderr
    body = json.loads(out.stdout)
    assert not body["feasible"] and "misses foundation_force_ratio <= 0.1 (value" in body["message"]
    assert "misses by" in body["message"]
    plain = json.loads(flipflow("optimize", "--vary", "speed_rpm=700:1000", "--maximize", "floating_stroke_m",
                                "--popsize", "3", "--maxiter", "2", "--json").stdout)
    assert plain["feasible"] and plain["constraints"] == []  # without --meet-targets: only the given constraints
