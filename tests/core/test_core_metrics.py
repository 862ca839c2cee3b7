"""Study metrics: one table with units and help; the design-check figures equal their definitions;
the studies' numerics agree with the solve path (MODEL.md s.6); no impact force gives exact zero changes."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flipflow.core.checks import run_design_checks
from flipflow.core.matrices import DOFS
from flipflow.core.metrics import METRIC_TABLE, METRIC_UNITS, METRICS, headline, metric_index, solved_metrics
from flipflow.core.model import FlipFlowModel
from flipflow.core.scenario import resolve

OLD_METRICS = ([f"amplitude_with_{d}_{'rad' if d == 'phi' else 'm'}" for d in DOFS]
               + [f"amplitude_without_{d}_{'rad' if d == 'phi' else 'm'}" for d in DOFS]
               + [f"change_{d}" for d in DOFS] + ["Fx_max_over_P", "Fy_max_over_P", "resonance_margin_min"])
NEW_METRICS = ["machine_index", "main_stroke_m", "floating_stroke_m", "floating_accel_m_s2", "foundation_force_N",
               "foundation_force_ratio", "isolation_ratio", "isolation_ratio_side", "rubber_shear_strain",
               "rubber_compression_strain"]


def test_one_table_names_units_and_help():
    assert list(METRICS) == OLD_METRICS + NEW_METRICS
    assert all(m.help and m.unit for m in METRIC_TABLE) and set(METRIC_UNITS) == set(METRICS)
    assert METRIC_UNITS["foundation_force_N"] == "N" and METRIC_UNITS["floating_accel_m_s2"] == "m/s²"


@pytest.fixture(scope="module")
def solved():
    model = FlipFlowModel(resolve())
    result = model.run_solve()
    return model, result, run_design_checks(model, solved=result)


def test_design_check_figures_follow_their_definitions(solved):
    model, result, checks = solved
    ind, m = checks.indicators, model.machine
    n = 8192
    t, q = result.steady.with_impact.waveform(n)
    s = q[0] * math.cos(m.beta) + q[1] * math.sin(m.beta)
    assert ind.main_stroke_pp == pytest.approx(s.max() - s.min(), rel=1e-4)
    assert ind.machine_index == pytest.approx(ind.main_stroke_pp / 2 * m.omega**2 / 9.81, rel=1e-12)
    # acceleration by periodic central differences of the displacement, independent of the harmonics' k²ω²
    dt = t[1] - t[0]
    acc = (np.roll(q, -1, axis=1) - 2 * q + np.roll(q, 1, axis=1)) / dt**2
    assert ind.floating_accel_peak == pytest.approx(np.max(np.hypot(acc[2], acc[3])), rel=2e-3)
    assert ind.foundation_force == max(side.vertical_amplitude for side in ind.transmitted)
    assert ind.foundation_force_ratio == pytest.approx(ind.foundation_force / (result.P / 2), rel=1e-12)
    # rocking: each side carries far more than the total suggests (issue: total 0.04, per side ~0.4)
    assert max(ind.side_isolation_ratio) > 5 * ind.isolation_ratio
    assert max(ind.side_isolation_ratio) >= ind.foundation_force_ratio


def test_study_numerics_agree_with_the_solve_path(solved):
    model, _, checks = solved
    study, solve = headline(model.scenario), solved_metrics(model.scenario)
    for j, name in enumerate(METRICS):
        if name.startswith("Fx_") or name.startswith("Fy_"):
            assert study[j] == pytest.approx(solve[j], abs=1e-3), name  # sampled vs refined extrema (s.6)
        else:
            assert study[j] == pytest.approx(solve[j], rel=1e-4, abs=1e-12), name
    ind = checks.indicators
    assert solve[metric_index("floating_stroke_m")] == ind.stroke_x2_pp
    assert solve[metric_index("rubber_compression_strain")] == ind.compression_strain


@pytest.mark.parametrize("no_impact", [{"material_mass_kg": 0.0}, {"binding_coefficient": 0.0}])
def test_no_impact_force_gives_exact_zero_changes(no_impact):
    for row in (headline(resolve(None, no_impact)), solved_metrics(resolve(None, no_impact))):
        changes = row[[metric_index(f"change_{d}") for d in DOFS]]
        assert np.all(changes == 0.0)
        np.testing.assert_array_equal(row[:5], row[5:10])
