"""Frequency response against the analytic single-DOF oscillator (eqs 15-18, MODEL.md s.0, s.6).

Row 5 of eqs 15-17 is decoupled: J1·φ'' + c1y·l2²·φ' + k1y·l2²·φ = -P·l1·sin ωt (eq 18 / MODEL.md
s.2). Its steady state is the textbook |X| = F/sqrt((k - mω²)² + (cω)²) with lag atan2(cω, k - mω²).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from flipflow.core.harmonic import FrequencyResponse, direct_response
from flipflow.core.matrices import SystemMatrices
from flipflow.core.model import FlipFlowModel
from flipflow.core.scenario import resolve
from flipflow.core.si import to_si

from tests.support.core_support import PRESETS, excitation_direction, excitation_force, matrices, omega_of


def phi_oscillator(s):
    """(m, k, c) of the decoupled φ row: J1, k1y·l2², c1y·l2² (eqs 15-17)."""
    return s.J1_kg_m2, s.k1y_N_per_m * s.l2_m**2, s.c1y_N_s_per_m * s.l2_m**2


def analytic(F0: complex, m: float, k: float, c: float, w: float) -> complex:
    return F0 / (k - m * w * w + 1j * c * w)


@pytest.mark.parametrize("preset", PRESETS)
def test_phi_row_matches_single_dof_amplitude_and_phase(preset):
    """|X̂_φ| and arg X̂_φ of FrequencyResponse equal the analytic 1-DOF response to 1e-9 relative,
    at frequencies around and right at resonance; the other DOFs stay unforced."""
    s = resolve(preset)
    m, k, c = phi_oscillator(s)
    wn = math.sqrt(k / m)
    fr = FrequencyResponse(SystemMatrices.of(to_si(s)))
    ratios = np.array([0.05, 0.3, 0.9, 0.99, 0.999, 1.0, 1.001, 1.01, 1.1, 2.0, 10.0])
    Omega = ratios * wn
    F0 = -0.37 + 1.21j  # an arbitrary complex force on the φ row only
    F = np.zeros((len(Omega), 5), dtype=complex)
    F[:, 4] = F0
    X = fr.solve(Omega, F)
    for w, x in zip(Omega, X):
        ref = analytic(F0, m, k, c, w)
        amp = abs(F0) / math.sqrt((k - m * w * w) ** 2 + (c * w) ** 2)
        phase = math.atan2(F0.imag, F0.real) - math.atan2(c * w, k - m * w * w)
        assert abs(ref) == pytest.approx(amp, rel=1e-14)
        assert abs(x[4]) == pytest.approx(amp, rel=1e-9), f"amplitude at {w / wn:.4g} ω_n"
        assert abs(math.remainder(np.angle(x[4]) - phase, 2 * math.pi)) < 1e-9, f"phase at {w / wn:.4g} ω_n"
        assert abs(x[4] - ref) <= 1e-9 * abs(ref)
        assert np.all(np.abs(x[:4]) <= 1e-9 * abs(x[4])), "φ row must not force x1, y1, x2, y2"


@pytest.mark.parametrize("preset", PRESETS)
def test_model_phi_response_is_the_excited_oscillator(preset):
    """The no-impact φ(t) of the model at the operating speed is (-P·l1/|D|)·sin(ωt - lag),
    pointwise on one period (sign convention of MODEL.md s.0 item 3 and eq 18)."""
    s = resolve(preset)
    m, k, c = phi_oscillator(s)
    model = FlipFlowModel(s)
    st = model.run_steady_state()
    w = omega_of(s)
    P = excitation_force(s, w)
    assert st.P == pytest.approx(s.m0e_kg_m * w * w, rel=1e-14)
    D = math.hypot(k - m * w * w, c * w)
    lag = math.atan2(c * w, k - m * w * w)
    t, q = st.without_impact.waveform(64)
    expected = (-P * s.l1_m / D) * np.sin(w * t - lag)
    np.testing.assert_allclose(q[4], expected, rtol=0, atol=1e-9 * abs(P * s.l1_m / D))
    # MODEL.md's phasor X (φ = Im(X e^{iωt})) of the first harmonic
    X = st.without_impact.first_harmonic_phasor()[4]
    assert abs(X - (-P * s.l1_m) / (k - m * w * w + 1j * c * w)) <= 1e-9 * abs(X)


@pytest.mark.parametrize("c1y", [50.0, 300.0, 1500.0])
def test_resonance_peak_of_light_damping(c1y):
    """Constant force: the φ peak sits at ω_n·sqrt(1 - 2ζ²); unbalance (P ∝ ω², MODEL.md s.2) at
    ω_n / sqrt(1 - 2ζ²); ζ = c/(2 sqrt(k m)). Located by maximizing the computed response, 1e-6
    relative."""
    s = resolve("paper-calibrated", {"c1y_N_s_per_m": c1y})
    m, k, c = phi_oscillator(s)
    wn = math.sqrt(k / m)
    zeta = c / (2 * math.sqrt(k * m))
    assert zeta < 0.1
    model = FlipFlowModel(s)
    fr = model.response

    def amp_constant(w):
        F = np.zeros((1, 5), dtype=complex)
        F[0, 4] = 1.0
        return abs(fr.solve(np.array([w]), F)[0, 4])

    def amp_unbalance(w):
        return abs(model.steady_solver.no_impact_first_harmonic(w)[4])

    for fun, expected in ((amp_constant, wn * math.sqrt(1 - 2 * zeta**2)),
                          (amp_unbalance, wn / math.sqrt(1 - 2 * zeta**2))):
        res = minimize_scalar(lambda w: -fun(w) / fun(expected), bounds=(0.8 * wn, 1.2 * wn),
                              method="bounded", options={"xatol": 1e-9 * wn})
        assert res.x == pytest.approx(expected, rel=1e-6)
        # the peak height of the constant-force case: 1/(2ζk·sqrt(1-ζ²))
    peak = amp_constant(wn * math.sqrt(1 - 2 * zeta**2))
    assert peak == pytest.approx(1 / (2 * zeta * k * math.sqrt(1 - zeta**2)), rel=1e-9)


@pytest.mark.parametrize("preset", PRESETS)
def test_full_system_response_equals_direct_complex_solve(preset):
    """The modal FrequencyResponse of the 5-DOF system equals (K - Ω²M + iΩC)⁻¹F with our own
    matrices (eqs 15-17), 1e-9 relative, including the harmonics of the operating speed."""
    s = resolve(preset)
    M, K, C = matrices(s)
    sm = SystemMatrices.of(to_si(s))
    np.testing.assert_array_equal(sm.M, M)
    np.testing.assert_array_equal(sm.K, K)
    np.testing.assert_array_equal(sm.C, C)
    fr = FrequencyResponse(sm)
    rng = np.random.default_rng(5)
    w0 = omega_of(s)
    Omega = np.concatenate([np.arange(0, 12) * w0, rng.uniform(1, 300, 20)])
    F = rng.normal(size=(len(Omega), 5)) + 1j * rng.normal(size=(len(Omega), 5))
    X = fr.solve(Omega, F)
    for w, f, x in zip(Omega, F, X):
        ref = np.linalg.solve(K - w * w * M + 1j * w * C, f)
        assert np.linalg.norm(x - ref) <= 1e-9 * np.linalg.norm(ref)
        assert np.linalg.norm(direct_response(sm, w, f) - ref) <= 1e-12 * np.linalg.norm(ref)


@pytest.mark.parametrize("preset", PRESETS)
def test_no_impact_first_harmonic_is_the_excitation_response(preset):
    """The no-impact steady state is X = (K - ω²M + iωC)⁻¹·P·[cosβ, sinβ, 0, 0, -l1] (MODEL.md s.0
    item 3: q = Im(X e^{iωt})) at several ω (P = m0e ω²)."""
    s = resolve(preset)
    M, K, C = matrices(s)
    model = FlipFlowModel(s)
    for w in (6.0, 30.0, omega_of(s), 150.0):
        X = np.linalg.solve(K - w * w * M + 1j * w * C, excitation_force(s, w) * excitation_direction(s))
        got = model.steady_solver.no_impact_first_harmonic(w) * 1j
        assert np.linalg.norm(got - X) <= 1e-9 * np.linalg.norm(X)
