"""Agreement with tests/data/reference-cases.json (a separate implementation of MODEL.md), with the
tolerances of MODEL.md s.6. Reference units: mm for x/y, rad for φ, N, N·m, Hz."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flipflow.core.model import FlipFlowModel
from flipflow.core.scenario import Scenario, presets, resolve

from tests.support.core_support import (DOFS, PRESETS, TOL_AMP_CHANGE_ABS, TOL_AMP_NOIMPACT_REL, TOL_F_OVER_P_ABS,
                                        TOL_FORCE_EXTREMA_REL_P, TOL_NATURAL_FREQ_REL, TOL_WITH_IMPACT_REL_SCALE,
                                        reference, reference_unit)

REF = reference()["presets"]


@pytest.fixture(scope="module", params=PRESETS)
def case(request):
    name = request.param
    model = FlipFlowModel(resolve(name))
    return name, REF[name], model, model.run_solve().to_dict()


def test_reference_params_are_the_shipped_presets():
    for name in PRESETS:
        assert Scenario.model_validate(REF[name]["params"]) == presets()[name].scenario


def test_headline_figures(case):
    name, ref, model, d = case
    r = ref["solve"]
    np.testing.assert_allclose(np.array(d["natural_frequencies_rad_s"]) / (2 * math.pi),
                               r["natural_frequencies_hz"], rtol=TOL_NATURAL_FREQ_REL)
    assert d["omega_rad_s"] == pytest.approx(r["omega_rad_s"], rel=1e-12)
    assert d["P_N"] == pytest.approx(r["P_N"], rel=1e-12)
    # B, ψ are no-impact quantities: amplitude tolerance for B, 1e-4 rad for ψ
    for key in ("B_m", "B_noimpact_m"):
        assert d[key] == pytest.approx(r[key], rel=TOL_AMP_NOIMPACT_REL)
    for key in ("psi_rad", "psi_noimpact_rad"):
        assert abs(math.remainder(d[key] - r[key], 2 * math.pi)) <= 1e-4
    assert d["impact_feedback_method"] == r["impact_feedback_method"]
    assert d["impact_feedback_iterations"] == r["impact_feedback_iterations"]
    p = model.steady_solver.impact_period(model.machine.omega, d["B_m"], d["psi_rad"]).inputs
    assert p.T == pytest.approx(r["panel_accel_m_s2"], rel=1e-12)
    assert p.t1 == pytest.approx(r["panel_work_time_s"], rel=1e-12)


def test_without_impact(case):
    name, ref, model, d = case
    for dof in DOFS:
        u = reference_unit(dof)
        got, want = d["without_impact"][dof], ref["solve"]["without_impact"][dof]
        assert got["amplitude"] * u == pytest.approx(want["amplitude"], rel=TOL_AMP_NOIMPACT_REL), dof
        assert got["max"] * u == pytest.approx(want["max"], rel=TOL_AMP_NOIMPACT_REL), dof
        assert got["min"] * u == pytest.approx(want["min"], rel=TOL_AMP_NOIMPACT_REL), dof
        assert abs(got["offset"]) * u <= TOL_AMP_NOIMPACT_REL * want["amplitude"]


def test_with_impact(case):
    name, ref, model, d = case
    for dof in DOFS:
        u = reference_unit(dof)
        got, want = d["with_impact"][dof], ref["solve"]["with_impact"][dof]
        tol = TOL_WITH_IMPACT_REL_SCALE * max(want["amplitude"], abs(want["offset"]))
        for key in ("amplitude", "offset", "max", "min"):
            assert abs(got[key] * u - want[key]) <= tol, (dof, key, got[key] * u, want[key])
        assert abs(d["amplitude_change"][dof] - ref["solve"]["amplitude_change"][dof]) <= TOL_AMP_CHANGE_ABS


def test_impact_force_figures(case):
    name, ref, model, d = case
    r, imp = ref["solve"], d["impact"]
    assert abs(imp["Fx_max_over_P"] - r["Fx_max_over_P"]) <= TOL_F_OVER_P_ABS
    assert abs(imp["Fy_max_over_P"] - r["Fy_max_over_P"]) <= TOL_F_OVER_P_ABS
    P = r["P_N"]
    for key in ("Fx_min_N", "Fx_max_N", "Fx_mean_N", "Fy_min_N", "Fy_max_N", "Fy_mean_N",
                "M1_min_N_m", "M1_max_N_m", "M1_mean_N_m"):
        assert abs(imp[key] - r[key]) <= TOL_FORCE_EXTREMA_REL_P * P, key  # moments: × P·1 m
    assert imp["mean_flying_fraction"] == pytest.approx(r["mean_flying_fraction"], abs=1e-3)


def test_sweeps(case):
    """40-point sweeps, linspace(1, 30, 40) Hz: 1e-4 relative without impact, 1e-3 with."""
    name, ref, model, d = case
    sw_ref = ref["sweep"]
    f = np.asarray(sw_ref["freqs_hz"])
    np.testing.assert_allclose(f, np.linspace(1, 30, 40), rtol=1e-12)
    sw = model.run_sweep(2 * math.pi * f)
    for i, dof in enumerate(DOFS):
        u = reference_unit(dof)
        np.testing.assert_allclose(sw.amplitude_without[i] * u, sw_ref["without_impact"][dof],
                                   rtol=TOL_AMP_NOIMPACT_REL, atol=0, err_msg=dof)
        np.testing.assert_allclose(sw.amplitude_with[i] * u, sw_ref["with_impact"][dof],
                                   rtol=TOL_WITH_IMPACT_REL_SCALE, atol=0, err_msg=dof)
