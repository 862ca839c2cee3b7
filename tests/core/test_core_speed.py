"""The same machine at another speed (MODEL.md s.5): the scenario written out at n solves to what the
sweep of the original shows at n, for both excitations and both panel scalings; out-of-range values
are refused naming the field, never clipped."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flipflow.core.checks import WindowLimits, operating_window
from flipflow.core.designspace import evaluate_chunk, headline, refusal_reasons
from flipflow.core.matrices import DOFS
from flipflow.core.model import FlipFlowModel
from flipflow.core.scenario import ValidationError, resolve
from flipflow.core.si import rpm_to_rad_s
from flipflow.core.speed import moved_sample, same_machine_at

from tests.support.core_support import TOL_WITH_IMPACT_REL_SCALE

VARIANTS = [{"excitation": e, "panel_scaling": p} for e in ("unbalance", "constant_force")
            for p in ("omega2", "constant")]


@pytest.mark.parametrize("options", VARIANTS, ids=lambda o: f"{o['excitation']}-{o['panel_scaling']}")
@pytest.mark.parametrize("speed_rpm", [690.0, 950.0])
def test_moved_scenario_solves_to_the_sweep_at_that_speed(options, speed_rpm):
    s = resolve(None, options)
    moved = same_machine_at(s, speed_rpm)
    assert moved.speed_rpm == speed_rpm
    w = rpm_to_rad_s(speed_rpm)
    # the same numerics (the steady-state solver at ω): equal to round-off
    at_w = FlipFlowModel(s).run_steady_state(w)
    own = FlipFlowModel(moved).run_steady_state()
    assert own.omega == pytest.approx(w, rel=1e-15)
    assert own.P == pytest.approx(at_w.P, rel=1e-9)
    assert own.B == pytest.approx(at_w.B, rel=1e-9) and own.psi == pytest.approx(at_w.psi, rel=1e-9)
    h_own, h_w = own.with_impact.harmonics, at_w.with_impact.harmonics
    assert np.max(np.abs(h_own - h_w)) <= 1e-9 * np.max(np.abs(h_w))
    # the sweep's batched numerics against the plain solve of the moved scenario (MODEL.md s.6)
    sweep = FlipFlowModel(s).run_sweep(np.array([w]))
    solved = FlipFlowModel(moved).run_solve()
    for i, d in enumerate(DOFS):
        assert sweep.amplitude_without[i, 0] == pytest.approx(solved.without_impact[d].amplitude, rel=1e-4)
        st = solved.with_impact[d]
        scale = max(st.amplitude, abs(st.offset))
        assert abs(sweep.amplitude_with[i, 0] - st.amplitude) <= TOL_WITH_IMPACT_REL_SCALE * scale, d


def test_the_rule_scales_T_t1_and_m0e_as_model_md_says():
    s = resolve(None, {"excitation": "constant_force"})
    m = same_machine_at(s, 1.25 * s.speed_rpm)
    assert m.panel_accel_g == pytest.approx(1.5625 * s.panel_accel_g, rel=1e-15)
    assert m.panel_work_time_s == pytest.approx(s.panel_work_time_s / 1.25, rel=1e-15)
    assert m.m0e_kg_m == pytest.approx(s.m0e_kg_m / 1.5625, rel=1e-15)
    assert same_machine_at(resolve(), 700.0).m0e_kg_m == resolve().m0e_kg_m  # unbalance: m0e unchanged
    kept = same_machine_at(resolve(None, {"panel_scaling": "constant"}), 700.0)
    assert (kept.panel_accel_g, kept.panel_work_time_s) == (50.0, resolve().panel_work_time_s)
    assert same_machine_at(s, s.speed_rpm) == s


@pytest.mark.parametrize("options, speed_rpm, field", [
    ({}, 1200.0, "panel_accel_g"),  # 50 g·(1200/813)² = 109 g > 100 g
    ({"excitation": "constant_force", "panel_scaling": "constant"}, 60.0, "m0e_kg_m"),  # 123.74·(813/60)² > 1e4
])
def test_a_scaled_value_out_of_range_is_refused_naming_the_field(options, speed_rpm, field):
    with pytest.raises(ValidationError) as info:
        same_machine_at(resolve(None, options), speed_rpm)
    assert [e["loc"] for e in info.value.errors()] == [(field,)]


def test_operating_window_recommends_the_moved_machine():
    """What "use this speed" applies solves to the window's figures at that speed."""
    model = FlipFlowModel.example()
    w = operating_window(model, 2 * math.pi * np.linspace(12, 22, 11), WindowLimits(0.002, 0.006, 0.005, 0.10))
    assert w.recommended is not None and w.recommended_refusal is None
    applied = w.recommended_scenario
    assert applied == same_machine_at(model.scenario, w.recommended * 60 / (2 * math.pi))
    assert applied.panel_accel_g != model.scenario.panel_accel_g
    own = FlipFlowModel(applied).run_steady_state().with_impact.harmonics
    at_w = model.run_steady_state(w.recommended).with_impact.harmonics
    assert np.max(np.abs(own - at_w)) <= 1e-9 * np.max(np.abs(at_w))
    # 22 Hz = 1320 rpm needs 50 g·(1320/813)² = 132 g: not a valid scenario
    assert w.movable[0] and not w.movable[-1]


@pytest.mark.parametrize("excitation", ["unbalance", "constant_force"])
def test_a_study_sample_at_another_speed_is_the_same_machine_moved(excitation):
    """Other varied fields are applied literally first, then the machine moves to the sample's speed."""
    base = resolve(None, {"excitation": excitation})
    sample = {"speed_rpm": 900.0, "panel_accel_g": 40.0, "k2x_N_per_m": 3.0e6}
    expected = same_machine_at(base.with_changes(panel_accel_g=40.0, k2x_N_per_m=3.0e6), 900.0)
    assert moved_sample(base.model_dump(), sample) == expected
    assert expected.panel_accel_g == pytest.approx(40.0 * (900 / 813) ** 2, rel=1e-14)
    rows = evaluate_chunk(base.model_dump(), [sample, {"panel_accel_g": 40.0}])
    np.testing.assert_array_equal(rows[0], headline(expected))
    np.testing.assert_array_equal(rows[1], headline(base.with_changes(panel_accel_g=40.0)))
    literal = headline(base.with_changes(speed_rpm=900.0, panel_accel_g=40.0, k2x_N_per_m=3.0e6))
    assert not np.allclose(rows[0], literal, rtol=1e-3, equal_nan=True)


def test_a_study_sample_whose_moved_machine_is_out_of_range_is_refused_with_the_field():
    base = resolve().model_dump()
    samples = [{"speed_rpm": 1200.0}]
    rows = evaluate_chunk(base, samples)
    assert np.isnan(rows).all()
    assert "panel_accel_g" in refusal_reasons(base, samples, rows)[0]["reason"]
