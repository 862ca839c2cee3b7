"""Regression checks at 1e-9 relative: small changes of the core's numbers must fail a test.

test_core_reference.py checks the accuracy that MODEL.md s.6 asks for (1e-4 without impact, 1e-3
with); a 0.1 % regression passes those. The core agrees with the separate implementation of
tests/data/reference-cases.json far more closely (measured: 1e-11 or better on the solve's figures,
1e-13 on the sweeps without impact), so those are checked here at REL = 1e-9. Exceptions, stated
where they are checked: F_x's minimum lies near zero (-2.6e3 N against P = 9e5 N; its refined
minimum agrees to 3e-9 / 1e-7 of itself), so it is checked at 1e-9 × P; ψ at 1e-9 rad; the
amplitude change through the ratio amp_with/amp_without = 1 + change.

The with-impact sweeps agree with the reference only to 3.6e-6 (128 harmonics, parabolic extrema,
see core/sweep.py), so they are pinned against the core's own output in tests/data/sweep-golden.json
at 1e-9; regenerate that file with `PYTHONPATH=. python tests/support/make_sweep_golden.py` only after a
deliberate change of the sweep's numerics.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from flipflow.core.model import FlipFlowModel
from flipflow.core.scenario import resolve

from tests.support.core_support import DOFS, PRESETS, reference, reference_unit
from tests.support.make_sweep_golden import FREQS_HZ, GOLDEN_PATH

REL = 1e-9
REF = reference()["presets"]
GOLDEN = json.loads(GOLDEN_PATH.read_text(encoding="utf-8"))
FORCE_KEYS = ("Fx_max_N", "Fx_mean_N", "Fy_min_N", "Fy_max_N", "Fy_mean_N",
              "M1_min_N_m", "M1_max_N_m", "M1_mean_N_m")


@pytest.fixture(scope="module", params=PRESETS)
def case(request):
    name = request.param
    model = FlipFlowModel(resolve(name))
    return name, REF[name], model, model.run_solve().to_dict()


def test_modal_and_motion_figures(case):
    name, ref, model, d = case
    r = ref["solve"]
    np.testing.assert_allclose(np.array(d["natural_frequencies_rad_s"]) / (2 * math.pi),
                               r["natural_frequencies_hz"], rtol=REL, atol=0)
    for key in ("omega_rad_s", "P_N", "B_m", "B_noimpact_m"):
        assert d[key] == pytest.approx(r[key], rel=REL, abs=0), key
    for key in ("psi_rad", "psi_noimpact_rad"):
        assert abs(math.remainder(d[key] - r[key], 2 * math.pi)) <= 1e-9, key


def test_steady_state_statistics(case):
    name, ref, model, d = case
    for which in ("without_impact", "with_impact"):
        for dof in DOFS:
            got, want = d[which][dof], ref["solve"][which][dof]
            u = reference_unit(dof)
            for key in ("amplitude", "max", "min"):
                assert got[key] * u == pytest.approx(want[key], rel=REL, abs=0), (which, dof, key)
            # the offset without impact is 0 in both; with impact it is a mean of the order of the amplitude
            assert abs(got["offset"] * u - want["offset"]) <= REL * max(abs(want["offset"]), want["amplitude"]), \
                (which, dof, "offset")


def test_amplitude_change(case):
    name, ref, model, d = case
    for dof in DOFS:
        got, want = d["amplitude_change"][dof], ref["solve"]["amplitude_change"][dof]
        assert 1 + got == pytest.approx(1 + want, rel=REL, abs=0), dof


def test_impact_force_figures(case):
    name, ref, model, d = case
    r, imp = ref["solve"], d["impact"]
    for key in ("Fx_max_over_P", "Fy_max_over_P", "mean_flying_fraction", *FORCE_KEYS):
        assert imp[key] == pytest.approx(r[key], rel=REL, abs=0), key
    assert abs(imp["Fx_min_N"] - r["Fx_min_N"]) <= REL * r["P_N"]


def test_sweep_without_impact_equals_the_reference(case):
    name, ref, model, d = case
    f = np.asarray(ref["sweep"]["freqs_hz"])
    sw = model.run_sweep(2 * math.pi * f, with_impact=False)
    for i, dof in enumerate(DOFS):
        np.testing.assert_allclose(sw.amplitude_without[i] * reference_unit(dof), ref["sweep"]["without_impact"][dof],
                                   rtol=REL, atol=0, err_msg=dof)


def test_sweep_with_impact_equals_the_golden_file(case):
    name, ref, model, d = case
    np.testing.assert_allclose(GOLDEN["freqs_hz"], FREQS_HZ, rtol=0, atol=0)
    np.testing.assert_allclose(GOLDEN["freqs_hz"], ref["sweep"]["freqs_hz"], rtol=1e-15)
    sw = model.run_sweep(2 * math.pi * FREQS_HZ)
    gold = GOLDEN["presets"][name]
    for i, dof in enumerate(DOFS):
        u = reference_unit(dof)
        amp, off = np.asarray(gold["with_impact"][dof]), np.asarray(gold["offset_with_impact"][dof])
        np.testing.assert_allclose(sw.amplitude_with[i] * u, amp, rtol=REL, atol=0, err_msg=dof)
        assert np.all(np.abs(sw.offset_with[i] * u - off) <= REL * np.maximum(amp, np.abs(off))), dof
        # the golden file itself stays within MODEL.md's 1e-3 of the reference
        np.testing.assert_allclose(amp, ref["sweep"]["with_impact"][dof], rtol=1e-3, atol=0, err_msg=dof)
