"""Natural frequencies and modal damping (eqs 15-17, MODEL.md s.1 and s.6).

Undamped frequencies are checked three ways: scipy.linalg.eigh(K, M) on matrices we build
ourselves from the scenario, the closed form of the structure of eqs 15-16 (x pair, y pair and φ
decouple; each pair gives m1·m2·λ² - (k1·m2 + k2·(m1 + m2))·λ + k1·k2 = 0), and the reference
values of tests/data/reference-cases.json. Tolerance: 1e-6 relative (MODEL.md s.6).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.linalg

from flipflow.core.matrices import SystemMatrices
from flipflow.core.model import FlipFlowModel
from flipflow.core.modal import run_modal
from flipflow.core.scenario import NUMERIC_FIELDS, OPTION_FIELDS, field_range, resolve
from flipflow.core.si import to_si

from tests.support.core_support import DOFS, PRESETS, TOL_NATURAL_FREQ_REL, frame_masses, matrices, reference

LOG_FIELDS = {"m1_kg", "m2_kg", "J1_kg_m2", "m0e_kg_m", "k1x_N_per_m", "k1y_N_per_m",
              "k2x_N_per_m", "k2y_N_per_m", "arc_radius_m", "centroid_radius_m", "l2_m",
              "panel_work_time_s", "impact_duration_s"}


def random_scenario(rng: np.random.Generator):
    """A valid scenario with every numeric field drawn inside its range (log-uniform for the
    scale fields; stiffness/mass ratios kept within 1e6 so that 1e-6 relative is meaningful)."""
    base = resolve("paper-calibrated").model_dump()
    values = {}
    for name in NUMERIC_FIELDS:
        lo, hi = field_range(name)
        if name in LOG_FIELDS:
            values[name] = float(np.exp(rng.uniform(math.log(lo), math.log(hi))))
        else:
            values[name] = float(rng.uniform(lo, hi))
    # keep the spectrum within ~6 decades so that 1e-6 relative is a fair demand of eigh
    for k in ("k1x_N_per_m", "k1y_N_per_m", "k2x_N_per_m", "k2y_N_per_m", "k3x_N_per_m"):
        values[k] = float(np.exp(rng.uniform(math.log(1e5), math.log(1e9))))
    for m in ("m1_kg", "m2_kg"):
        values[m] = float(np.exp(rng.uniform(math.log(1e2), math.log(1e5))))
    values["J1_kg_m2"] = float(np.exp(rng.uniform(math.log(1e2), math.log(1e6))))
    values["l2_m"] = float(rng.uniform(0.3, 5))
    values["centroid_angle_deg"] = float(rng.uniform(0, values["arc_angle_deg"]))
    for opt in OPTION_FIELDS:
        values[opt] = base[opt]
    values["mass_placement"] = str(rng.choice(["floating", "split", "main", "none"]))
    return resolve("paper-calibrated", values)


def pair_roots(k1: float, k2: float, m1: float, m2: float) -> list[float]:
    """ω² of the x (or y) pair: det([[k1 - λ(m1+m2), -λm2], [-λm2, k2 - λm2]]) = 0, stable roots."""
    a, b, c = m1 * m2, -(k1 * m2 + k2 * (m1 + m2)), k1 * k2
    q = -0.5 * (b - math.sqrt(b * b - 4 * a * c))  # b < 0
    return [q / a, c / q]


def closed_form_frequencies(s) -> np.ndarray:
    m1, m2 = frame_masses(s)
    lam = pair_roots(s.k1x_N_per_m, s.k2x_N_per_m + s.k3x_N_per_m, m1, m2)
    lam += pair_roots(s.k1y_N_per_m, s.k2y_N_per_m, m1, m2)
    lam.append(s.k1y_N_per_m * s.l2_m**2 / s.J1_kg_m2)
    return np.sort(np.sqrt(lam))


def check_frequencies(s):
    M, K, C = matrices(s)
    got = run_modal(SystemMatrices.of(to_si(s))).natural_frequencies_rad_s
    assert np.all(np.diff(got) >= 0), "natural frequencies must be ascending"
    eig = np.sqrt(scipy.linalg.eigh(K, M, eigvals_only=True))
    np.testing.assert_allclose(got, eig, rtol=TOL_NATURAL_FREQ_REL, atol=0)
    np.testing.assert_allclose(got, closed_form_frequencies(s), rtol=TOL_NATURAL_FREQ_REL, atol=0)


@pytest.mark.parametrize("preset", PRESETS)
def test_natural_frequencies_presets(preset):
    check_frequencies(resolve(preset))


@pytest.mark.parametrize("placement", ["floating", "split", "main", "none"])
def test_natural_frequencies_every_mass_placement(placement):
    check_frequencies(resolve("paper-printed", {"mass_placement": placement}))


def test_natural_frequencies_random_valid_scenarios():
    rng = np.random.default_rng(20240611)
    for _ in range(40):
        check_frequencies(random_scenario(rng))


@pytest.mark.parametrize("preset", PRESETS)
def test_natural_frequencies_reference(preset):
    """reference-cases.json (Hz) and the values printed in presets.json / MODEL.md s.8."""
    ref = reference()["presets"][preset]["solve"]["natural_frequencies_hz"]
    got = FlipFlowModel(resolve(preset)).run_modal().natural_frequencies_rad_s / (2 * math.pi)
    np.testing.assert_allclose(got, ref, rtol=TOL_NATURAL_FREQ_REL, atol=0)


def test_natural_frequencies_quoted_in_model_md():
    """MODEL.md s.8 / presets.json: paper-calibrated 1.891, 2.711, 5.492, 14.14, 43.61 Hz;
    paper-printed puts a mode at 13.71 Hz next to the 13.55 Hz operating speed."""
    cal = FlipFlowModel(resolve("paper-calibrated")).run_modal().natural_frequencies_rad_s / (2 * math.pi)
    np.testing.assert_allclose(cal, [1.891, 2.711, 5.492, 14.14, 43.61], rtol=6e-4)
    printed = FlipFlowModel(resolve("paper-printed")).run_modal()
    f = printed.natural_frequencies_rad_s / (2 * math.pi)
    i = int(np.argmin(abs(f - 13.71)))
    assert f[i] == pytest.approx(13.71, abs=0.005)
    assert printed.dominant_dof(i) == "y2"
    assert 813 / 60 == pytest.approx(13.55, abs=0.005)


@pytest.mark.parametrize("preset", PRESETS)
def test_mode_shapes_solve_the_eigenproblem(preset):
    s = resolve(preset)
    M, K, _ = matrices(s)
    modal = run_modal(SystemMatrices.of(to_si(s)))
    for i, w in enumerate(modal.natural_frequencies_rad_s):
        v = modal.mode_shapes[:, i]
        assert np.max(np.abs(v)) == pytest.approx(1.0, rel=1e-12)
        r = K @ v - w * w * M @ v
        assert np.linalg.norm(r) <= 1e-9 * np.linalg.norm(K @ v)


@pytest.mark.parametrize("preset", PRESETS)
def test_damping_ratios_from_complex_eigenvalues(preset):
    """ζ = -Re λ/|λ| of the damped system (MODEL.md s.6), from our own state matrix, and the
    decoupled φ mode's analytic ζ = c1y l2² / (2 sqrt(k1y l2² J1))."""
    s = resolve(preset)
    M, K, C = matrices(s)
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((5, 5)), np.eye(5)], [-Minv @ K, -Minv @ C]])
    lam = np.linalg.eigvals(A)
    lam = lam[lam.imag > 0]
    lam = lam[np.argsort(np.abs(lam))]
    assert len(lam) == 5, "all modes of the presets are underdamped"
    modal = run_modal(SystemMatrices.of(to_si(s)))
    np.testing.assert_allclose(modal.damping_ratios, -lam.real / np.abs(lam), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(modal.damped_frequencies_rad_s, lam.imag, rtol=1e-9)
    k, m, c = s.k1y_N_per_m * s.l2_m**2, s.J1_kg_m2, s.c1y_N_s_per_m * s.l2_m**2
    i_phi = int(np.argmin(abs(modal.natural_frequencies_rad_s - math.sqrt(k / m))))
    assert modal.dominant_dof(i_phi) == "phi"
    assert modal.damping_ratios[i_phi] == pytest.approx(c / (2 * math.sqrt(k * m)), rel=1e-9)
    assert 1e-3 < modal.damping_ratios.min() and modal.damping_ratios.max() < 0.3  # MODEL.md s.7
    assert set(DOFS) >= {modal.dominant_dof(i) for i in range(5)}


def test_heavy_vertical_damping_leaves_the_decoupled_x_modes_alone():
    """c1y acts on y1 and φ only: the x1 and x2 modes keep their damping ratios (MODEL.md s.6),
    and the overdamped y1 and φ modes are attributed to their own modes, not swapped."""
    from flipflow.core.model import FlipFlowModel
    from flipflow.core.scenario import resolve

    base = FlipFlowModel(resolve()).run_modal()
    heavy = FlipFlowModel(resolve(None, {"c1y_N_s_per_m": 3e6})).run_modal()
    dofs = [heavy.dominant_dof(i) for i in range(5)]
    for dof in ("x1", "x2"):
        i = dofs.index(dof)
        assert heavy.damping_ratios[i] == pytest.approx(base.damping_ratios[i], rel=1e-9)
    assert heavy.damping_ratios[dofs.index("y1")] > 1 and heavy.damping_ratios[dofs.index("phi")] > 1


def test_an_overdamped_decoupled_mode_has_the_single_dof_damping_ratio():
    """φ couples to no other DOF (checked on the independently built matrices): its two real poles
    give ω_n = √(λa·λb) = √(K_φφ/J) and ζ = C_φφ / (2·√(K_φφ·J)) > 1."""
    s = resolve(None, {"c1y_N_s_per_m": 3e6})
    M, K, C = matrices(s)
    for A in (M, K, C):
        assert np.all(A[4, :4] == 0) and np.all(A[:4, 4] == 0)
    zeta = C[4, 4] / (2 * math.sqrt(K[4, 4] * M[4, 4]))
    assert zeta > 1
    modal = FlipFlowModel(s).run_modal()
    i = [modal.dominant_dof(j) for j in range(5)].index("phi")
    assert modal.damping_ratios[i] == pytest.approx(zeta, rel=1e-9)
