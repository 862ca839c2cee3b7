"""The material impact model (paper section 3, eqs 19-40; MODEL.md s.0 and s.3).

The kernel's arc quadrature is compared with scipy.integrate.quad of the integrands as MODEL.md
writes them (tests/support/core_support.arc_integrals_quad); the launch state with an independent quad of
eq 25; the worked sample of MODEL.md s.0 to its printed digits.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from flipflow.core.impact import (ImpactInputs, flight_time, impact_forces, launch,
                         pos_cos_antiderivative)
from flipflow.core.model import FlipFlowModel
from flipflow.core.scenario import resolve
from flipflow.core.si import to_si

from tests.support.core_support import (PRESETS, arc_integrals_quad, assert_printed, impact_inputs, launch_state,
                                        motion_phase, omega_of)

COMPONENTS = ("Fx1", "Fy1", "Mx1", "My1", "M1", "Fx", "Fy")


def preset_inputs(preset: str, overrides: dict | None = None) -> ImpactInputs:
    s = resolve(preset, overrides)
    w = omega_of(s)
    B, _ = motion_phase(s, w)
    return impact_inputs(s, w, B)


# A high-speed case: 3000 rpm, 100 g panels working 5 ms: ω·t2 spans ~ 60 periods of the arc.
HIGH_SPEED = {"speed_rpm": 3000.0, "panel_accel_g": 100.0, "panel_work_time_s": 0.005}


# ---------------------------------------------------------------- worked sample (MODEL.md s.0)


def test_worked_sample_of_model_md_section_0():
    """paper-calibrated at 813 rpm: every figure of MODEL.md s.0's worked sample, to its printed
    digits. B, ψ come from our own no-impact solve; 't2(α = 0.5236)' is at α = π/6 (the flying
    interval [0, 1.0472] is [0, π/3])."""
    s = resolve("paper-calibrated")
    w = omega_of(s)
    assert_printed(w, "85.137", "ω")
    B, psi = motion_phase(s, w)
    assert_printed(s.m0e_kg_m * w * w, "896909", "P")
    assert_printed(B, "3.7772e-3", "B")
    assert_printed(psi, "3.09334", "ψ")
    m = to_si(s)
    p = ImpactInputs.of(m, w, B)
    assert_printed(p.T, "490.5", "T")
    assert_printed(p.t1, "1.000e-3", "t1")
    # the model's own B, ψ (MODEL.md s.0 item 3) are the same
    st = FlipFlowModel(s).run_steady_state()
    assert st.B == pytest.approx(B, rel=1e-12)
    assert abs(st.psi - psi) < 1e-12

    tau = np.array([0.0, 0.004])
    L = launch(tau, p)
    f = impact_forces(tau, p)
    assert_printed(L.v2[0], "0.321582", "v2(0)")
    assert_printed(L.v3[0], "0.489908", "v3(0)")
    assert_printed(L.v0[0], "0.811017", "v0(0)")
    assert_printed(L.theta[0], "1.15916", "θ(0)")
    assert_printed(L.flying_lo[0], "0", "flying interval start")
    assert_printed(L.flying_hi[0], "1.0472", "flying interval end")
    assert_printed(float(flight_time(math.pi / 6, L.v0[0], L.theta[0])), "0.189728", "t2(π/6)")
    assert_printed(f.Fx1[0], "149337", "F_x1(0)")
    assert_printed(f.Fy1[0], "-514013", "F_y1(0)")
    assert_printed(f.Mx1[0], "-69484.5", "M_x1(0)")
    assert_printed(f.My1[0], "-348981", "M_y1(0)")
    assert_printed(f.M1[0], "-418466", "M1(0)")
    assert_printed(f.Fx[0], "331015", "F_x(0)")
    assert_printed(f.Fy[0], "-420642", "F_y(0)")
    assert_printed(L.v2[1], "0.303114", "v2(0.004)")
    assert_printed(L.v3[1], "0.454803", "v3(0.004)")
    assert_printed(L.v0[1], "0.757474", "v0(0.004)")
    assert_printed(L.theta[1], "1.15891", "θ(0.004)")
    assert_printed(f.Fx[1], "308701", "F_x(0.004)")
    assert_printed(f.Fy[1], "-413060", "F_y(0.004)")
    assert_printed(f.M1[1], "-434496", "M1(0.004)")
    # and the independent quadrature gives the same sample
    for k, t in enumerate(tau):
        q = arc_integrals_quad(float(t), p)
        for name in COMPONENTS:
            assert getattr(f, name)[k] == pytest.approx(q[name], rel=1e-9)


# ---------------------------------------------------------------- launch state (eqs 20-26)


@pytest.mark.parametrize("case", ["paper-calibrated", "paper-printed", "high-speed"])
def test_launch_state_matches_independent_evaluation(case):
    """v2 = Bω cos ωτ (eq 20), v3 = ∫_τ^{τ+t1} T max(cos ωτ', 0) (eq 25 / s.0 item 5, here by quad),
    eqs 21-22, θ = atan2 (eq 26), flying interval [max(0, -θ), min(δ, π - θ)]."""
    p = preset_inputs("paper-calibrated", HIGH_SPEED) if case == "high-speed" else preset_inputs(case)
    period = 2 * math.pi / p.omega
    taus = np.linspace(-1.3 * period, 2.1 * period, 57)
    L = launch(taus, p)
    for i, t in enumerate(taus):
        ref = launch_state(float(t), p)
        vscale = p.B * p.omega + p.T * p.t1
        for name in ("v2", "v3", "vx0", "vy0", "v0"):
            assert abs(getattr(L, name)[i] - ref[name]) <= 1e-12 * vscale, name
        if ref["v0"] > 1e-9 * vscale:
            assert abs(math.remainder(L.theta[i] - ref["theta"], 2 * math.pi)) <= 1e-9
            assert L.flying_lo[i] == pytest.approx(ref["lo"], abs=1e-9)
            assert L.flying_hi[i] == pytest.approx(ref["hi"], abs=1e-9)


def test_positive_cosine_antiderivative():
    """∫_0^u max(cos s, 0) ds: 0 at 0, 1 at π/2, 2 per period, flat where cos < 0."""
    u = np.array([0.0, 0.5 * math.pi, math.pi, 1.5 * math.pi, 2 * math.pi, -0.5 * math.pi,
                  -2 * math.pi, 10 * math.pi + 0.3])
    expected = np.array([0.0, 1.0, 1.0, 1.0, 2.0, -1.0, -2.0, 10.0 + math.sin(0.3)])
    np.testing.assert_allclose(pos_cos_antiderivative(u), expected, atol=1e-12)


# ---------------------------------------------------------------- arc quadrature vs quad


@pytest.mark.parametrize("case", ["paper-calibrated", "paper-printed", "high-speed"])
def test_arc_quadrature_matches_scipy_quad(case):
    """Eqs 35-40 by the kernel vs scipy quad in α at a handful of launch times (1e-9 relative to
    the magnitude of the force vector, resp. of the moment pair)."""
    p = preset_inputs("paper-calibrated", HIGH_SPEED) if case == "high-speed" else preset_inputs(case)
    period = 2 * math.pi / p.omega
    taus = np.array([0.0, 0.004, 0.05, 0.11, 0.2, 0.23, 0.3, 0.62, 0.71, 0.74, 0.97]) * period
    f = impact_forces(taus, p)
    flying = 0
    for i, t in enumerate(taus):
        q = arc_integrals_quad(float(t), p)
        fscale = math.hypot(q["Fx1"], q["Fy1"])
        mscale = math.hypot(q["Mx1"], q["My1"])
        if q["hi"] > q["lo"]:
            flying += 1
            assert fscale > 0
        for name in ("Fx1", "Fy1", "Fx", "Fy"):
            assert abs(getattr(f, name)[i] - q[name]) <= 1e-9 * fscale, (name, t / period)
        for name in ("Mx1", "My1", "M1"):
            assert abs(getattr(f, name)[i] - q[name]) <= 1e-9 * mscale, (name, t / period)
        assert f.flying_fraction[i] == pytest.approx(max(q["hi"] - q["lo"], 0) / p.delta, abs=1e-12)
    assert flying >= 4
    if case == "high-speed":
        L = launch(taus, p)
        alpha = 0.5 * (L.flying_lo + L.flying_hi)
        phase = p.omega * flight_time(alpha, L.v0, L.theta)
        assert np.nanmax(phase) > 2 * math.pi * 20  # the case does stress the oscillation


# ---------------------------------------------------------------- invariants


@pytest.mark.parametrize("preset", PRESETS)
def test_forces_linear_in_impacting_mass(preset):
    """Eqs 35-38 are linear in m3 (dm = m3/δ dα): doubling m3 at fixed B doubles every force and
    moment exactly; m3 = η·m so η and m scale it alike (MODEL.md s.1, s.3)."""
    p = preset_inputs(preset)
    tau = np.linspace(0, 2 * math.pi / p.omega, 301)
    f1 = impact_forces(tau, p)
    f2 = impact_forces(tau, dataclasses.replace(p, m3=2 * p.m3))
    for name in COMPONENTS:
        np.testing.assert_array_equal(getattr(f2, name), 2 * getattr(f1, name))
    np.testing.assert_array_equal(f2.flying_fraction, f1.flying_fraction)
    s = resolve(preset)
    B = p.B
    via_mass = ImpactInputs.of(to_si(s.with_changes(material_mass_kg=2 * s.material_mass_kg)), p.omega, B)
    via_eta = ImpactInputs.of(to_si(s.with_changes(binding_coefficient=2 * s.binding_coefficient)), p.omega, B)
    for q in (via_mass, via_eta):
        assert q.m3 == pytest.approx(2 * p.m3, rel=1e-15)
        f = impact_forces(tau, q)
        for name in COMPONENTS:
            np.testing.assert_allclose(getattr(f, name), 2 * getattr(f1, name), rtol=1e-14, atol=0)


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("field", ["material_mass_kg", "binding_coefficient"])
def test_no_material_no_impact(preset, field):
    """m = 0 or η = 0: no impact force, with-impact offsets 0 and with == without (MODEL.md s.0
    item 8, s.3)."""
    s = resolve(preset, {field: 0.0})
    r = FlipFlowModel(s).run_solve()
    f = r.steady.impact.forces
    for name in COMPONENTS:
        assert np.all(getattr(f, name) == 0.0)
    for dof, w in r.with_impact.items():
        wo = r.without_impact[dof]
        assert abs(w.offset) <= 1e-15 * wo.amplitude
        assert w.amplitude == pytest.approx(wo.amplitude, rel=1e-7)  # sampled extrema: 1 - cos(pi/16384)
        assert w.max == pytest.approx(wo.max, rel=1e-7)
        assert w.min == pytest.approx(wo.min, rel=1e-7)
        assert abs(r.amplitude_change[dof]) < 1e-7
    d = r.to_dict()["impact"]
    assert d["Fx_max_over_P"] == 0.0 and d["Fy_max_over_P"] == 0.0


@pytest.mark.parametrize("case", ["paper-calibrated", "paper-printed", "high-speed"])
def test_forces_periodic_in_launch_time(case):
    """F(τ) = F(τ + 2π/ω): the impact of eqs 35-40 is periodic with the excitation."""
    p = preset_inputs("paper-calibrated", HIGH_SPEED) if case == "high-speed" else preset_inputs(case)
    period = 2 * math.pi / p.omega
    tau = np.linspace(0, period, 257)
    f0, f1, f3 = (impact_forces(tau + k * period, p) for k in (0, 1, -3))
    for name in COMPONENTS:
        scale = np.max(np.abs(getattr(f0, name)))
        assert scale > 0
        np.testing.assert_allclose(getattr(f1, name), getattr(f0, name), rtol=0, atol=1e-9 * scale)
        np.testing.assert_allclose(getattr(f3, name), getattr(f0, name), rtol=0, atol=1e-9 * scale)


@pytest.mark.parametrize("preset", PRESETS)
def test_no_flight_no_force(preset):
    """Where the material does not fly (α + θ ∉ (0, π) over the whole arc) it contributes nothing
    (MODEL.md s.3 / s.0 item 6)."""
    p = preset_inputs(preset)
    tau = np.linspace(0, 2 * math.pi / p.omega, 2001)
    L = launch(tau, p)
    f = impact_forces(tau, p)
    idle = L.flying_hi <= L.flying_lo
    assert idle.any() and (~idle).any()
    for name in COMPONENTS:
        assert np.all(getattr(f, name)[idle] == 0.0)
    np.testing.assert_allclose(f.flying_fraction[~idle], (L.flying_hi - L.flying_lo)[~idle] / p.delta,
                               atol=1e-12)


def test_screen_axis_rotation_and_moment_sum():
    """F_x = F_x1 cos γ - F_y1 sin γ, F_y = F_x1 sin γ + F_y1 cos γ (eq 39 as MODEL.md s.3 reads
    it), M1 = M_x1 + M_y1 (eq 40); impact pushes the deck down (F_y mostly negative, Fig. 10)."""
    p = preset_inputs("paper-calibrated")
    tau = np.linspace(0, 2 * math.pi / p.omega, 513)
    f = impact_forces(tau, p)
    c, s = math.cos(p.gamma), math.sin(p.gamma)
    np.testing.assert_allclose(f.Fx, f.Fx1 * c - f.Fy1 * s, rtol=1e-14, atol=1e-9)
    np.testing.assert_allclose(f.Fy, f.Fx1 * s + f.Fy1 * c, rtol=1e-14, atol=1e-9)
    np.testing.assert_allclose(f.M1, f.Mx1 + f.My1, rtol=1e-14, atol=1e-9)
    assert f.Fy.mean() < 0 and f.Fx.mean() > 0


def test_fast_cosine_of_the_arc_quadrature_matches_math_cos():
    """The kernel's branch-free cosine: error below 1e-15 against math.cos for |x| up to 1e4 rad."""
    from flipflow.core.impact import _cos

    xs = np.concatenate([np.linspace(-1e4, 1e4, 200_001), np.linspace(-7, 7, 20_001),
                         np.array([0.0, math.pi / 2, math.pi, 2 * math.pi, -math.pi / 2])])
    err = max(abs(_cos(float(x)) - math.cos(x)) for x in xs)
    assert err < 1e-15


@pytest.mark.parametrize("preset", PRESETS)
def test_many_frequency_kernel_equals_the_single_frequency_one(preset):
    """The sweep's batched kernel (launch times built inside, screen axes, M1) gives what
    impact_forces gives frequency by frequency at τ_j = j·T/N + ψ/ω, to rounding."""
    from flipflow.core.impact import impact_screen_forces_many
    from flipflow.core.steady import sample_times

    model = FlipFlowModel(resolve(preset))
    m = model.machine
    omegas = m.omega * np.array([0.6, 1.0, 1.7])
    psi = np.array([0.3, 3.09, -1.2])
    B = np.array([2e-3, 3.8e-3, 6e-3])
    T, t1 = np.array([m.panel_at(w) for w in omegas]).T
    n = 512
    many = impact_screen_forces_many(n, omegas, psi, B, T, t1, ImpactInputs.of(m, float(omegas[0]), 0.0))
    for f, w in enumerate(omegas):
        p = dataclasses.replace(ImpactInputs.of(m, float(w), float(B[f])), T=float(T[f]), t1=float(t1[f]))
        single = impact_forces(sample_times(float(w), n) + psi[f] / w, p)
        for row, values in enumerate((single.Fx, single.Fy, single.M1)):
            scale = max(np.max(np.abs(values)), 1.0)
            assert np.max(np.abs(many[f, row] - values)) <= 1e-12 * scale
