"""Design checks against independent computations (core/checks.py) and eq 8's nonlinear term."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flipflow.core.checks import (CAMPBELL_SPEED_SPAN, CheckLimits, WindowLimits, campbell_crossings, campbell_diagram,
                                  operating_window, resonance_margins, run_design_checks, run_up, transmitted_forces)
from flipflow.core.model import FlipFlowModel
from flipflow.core.scenario import resolve
from flipflow.core.si import G_M_S2
from flipflow.core.springs import compression_stiffness


@pytest.fixture(scope="module")
def model():
    return FlipFlowModel(resolve())


def test_resonance_margins_are_relative_distances_to_k_omega(model):
    modal = model.run_modal()
    w = model.machine.omega
    rows = resonance_margins(modal, w, 0.10)
    assert len(rows) == 15
    for r in rows:
        expected = (modal.natural_frequencies_rad_s[r.mode] - r.harmonic * w) / (r.harmonic * w)
        assert r.relative_distance == pytest.approx(expected, rel=1e-12)
        assert r.flagged == (abs(expected) < 0.10)
    flagged = {(r.dominant_dof, r.harmonic) for r in rows if r.flagged}
    assert flagged == {("phi", 1), ("y2", 3)}  # the default preset: φ +4.3 %, y2 +7.3 % of 3ω


def test_campbell_crossings_sit_at_omega_n_over_k_at_the_resonance_margins_distance(model):
    """Mode n meets the k× speed line at ω_n/k; its distance from ω, ω_n/k/ω − 1, is the resonance margin's."""
    modal, w = model.run_modal(), model.machine.omega
    every = campbell_crossings(modal, w, 0.10)
    margins = resonance_margins(modal, w, 0.10)
    assert len(every) == len(margins) == 15
    for c, r in zip(every, margins, strict=True):
        assert c.speed_rad_s == pytest.approx(modal.natural_frequencies_rad_s[c.mode] / c.harmonic, rel=1e-12)
        assert c.relative_distance == pytest.approx(c.speed_rad_s / w - 1, rel=1e-9)
        assert (c.mode, c.harmonic, c.relative_distance, c.flagged) == (r.mode, r.harmonic, r.relative_distance, r.flagged)
    diagram = campbell_diagram(modal, w, 0.10)
    assert diagram.max_speed_rad_s == pytest.approx(CAMPBELL_SPEED_SPAN * w, rel=1e-15)
    assert diagram.crossings == [c for c in every if c.speed_rad_s <= 2 * w] and 0 < len(diagram.crossings) < 15
    assert diagram.max_frequency_rad_s > max(diagram.natural_frequencies_rad_s) and diagram.max_frequency_rad_s > 3 * w
    assert run_design_checks(model).campbell == diagram


def test_machine_index_and_strains_from_the_waveform(model):
    checks = run_design_checks(model, CheckLimits(rubber_height=0.05))
    st = model.run_steady_state()
    _, q = st.with_impact.waveform(4096)
    b = model.machine.beta
    s = q[0] * math.cos(b) + q[1] * math.sin(b)
    A = (s.max() - s.min()) / 2
    ind = checks.indicators
    assert ind.excitation_line_amplitude == pytest.approx(A, rel=1e-5)
    assert ind.machine_index == pytest.approx(A * st.omega**2 / G_M_S2, rel=1e-5)
    assert ind.shear_strain == pytest.approx((q[2].max() - q[2].min()) / 2 / 0.05, rel=1e-5)
    assert ind.compression_strain == pytest.approx((q[3].max() - q[3].min()) / 2 / 0.05, rel=1e-5)
    assert ind.panel_accel_m_s2 / G_M_S2 == pytest.approx(50.0, rel=1e-12)


def test_transmitted_force_mean_is_the_static_spring_force(model):
    """Mean of (k·q + c·q')/2 per side is k·offset/2 (the velocity has zero mean)."""
    m = model.machine
    st = model.run_steady_state()
    sides, _ = transmitted_forces(model, st.with_impact)
    off = st.with_impact.harmonics[0].real
    assert sides[0].horizontal_mean == pytest.approx(m.k1x * off[0] / 2, rel=1e-9)
    for side, sign in zip(sides, (1.0, -1.0)):
        assert side.vertical_mean == pytest.approx(m.k1y * (off[1] + sign * m.l2 * off[4]) / 2, rel=1e-9)


def test_operating_window_recommends_an_admissible_speed(model):
    w = operating_window(model, 2 * np.pi * np.linspace(5, 25, 41), WindowLimits(0.002, 0.006, 0.005, 0.10))
    assert w.inside.any()
    assert w.recommended is not None and np.min(np.abs(w.omega[w.inside] - w.recommended)) < 2 * np.pi * 0.6
    assert not (w.inside & ~w.resonance_clear).any()


def test_run_up_settles_to_the_steady_state_without_impact(model):
    """After the ramp and a long plateau the motion is the harmonic steady state (independent check)."""
    r = run_up(model, ramp_time=4.0, settle_time=40.0, points=20000)
    X1 = model.steady_solver.no_impact_first_harmonic(model.machine.omega)
    tail = r.t > r.t[-1] - 1.0
    for i in (0, 1, 2):
        amp = (r.q[i, tail].max() - r.q[i, tail].min()) / 2
        assert amp == pytest.approx(abs(X1[i]), rel=2e-2)
    assert r.peak_amplitude["y1"] > 3 * abs(X1[1]), "the ramp passes through the y1 resonance"


def test_run_up_with_impact_settles_to_the_steady_state_with_impact():
    """With the quasi-steady impact (B, ψ of the no-impact motion at the current speed, interpolated
    from a table) the plateau ends in the harmonic steady state with impact; damping raised so that
    the transient is gone after 3 s."""
    from tests.support.core_support import raised_damping

    model = FlipFlowModel(raised_damping("paper-calibrated"))
    r = run_up(model, ramp_time=1.0, settle_time=3.0, with_impact=True, points=8000)
    steady = model.run_steady_state().with_impact.stats()
    tail = r.t > r.t[-1] - 6 * 2 * math.pi / model.machine.omega  # six whole periods
    for i, dof in enumerate(("x1", "y1", "x2", "y2", "phi")):
        amp = (r.q[i, tail].max() - r.q[i, tail].min()) / 2
        assert amp == pytest.approx(steady[dof].amplitude, rel=2e-3), dof
        assert abs(r.q[i, tail].mean() - steady[dof].offset) <= 5e-3 * steady[dof].amplitude, dof


def test_compression_stiffness_eq8_grows_linearly_with_deflection():
    k0 = compression_stiffness(1.8e6, 0.24, 0.08, 0.04)
    assert compression_stiffness(1.8e6, 0.24, 0.08, 0.04, y=0.004) == pytest.approx(1.1 * k0, rel=1e-12)


def test_design_checks_follow_a_finer_steady_state():
    """With 4096 samples per period (2048 harmonics) the checks use every harmonic and agree with
    the default resolution to the MODEL.md s.6 tolerance."""
    fine = FlipFlowModel(resolve("paper-calibrated"), n_samples=4096)
    coarse = FlipFlowModel(resolve("paper-calibrated"))
    a = run_design_checks(fine, CheckLimits(), fine.run_solve())
    b = run_design_checks(coarse, CheckLimits(), coarse.run_solve())
    assert a.indicators.machine_index == pytest.approx(b.indicators.machine_index, rel=1e-3)
    assert a.indicators.stroke_y2_pp == pytest.approx(b.indicators.stroke_y2_pp, rel=1e-3)


def test_transmitted_force_amplitudes_without_impact_are_the_spring_and_damper_forces(model):
    """Without impact every DOF is one harmonic X̂: per side the horizontal amplitude is
    |k1x + iω·c1x|·|X̂_x1|/2 and the vertical one |k1y + iω·c1y|·|X̂_y1 ± l2·X̂_φ|/2."""
    m = model.machine
    st = model.run_steady_state()
    X = st.without_impact.harmonics[1]
    sides, _ = transmitted_forces(model, st.without_impact)
    w = st.omega
    for side, sign in zip(sides, (1.0, -1.0)):
        assert side.horizontal_amplitude == pytest.approx(abs(m.k1x + 1j * w * m.c1x) * abs(X[0]) / 2, rel=1e-6)
        assert side.vertical_amplitude == pytest.approx(
            abs(m.k1y + 1j * w * m.c1y) * abs(X[1] + sign * m.l2 * X[4]) / 2, rel=1e-6)


def test_operating_window_amplitudes_are_the_steady_states_at_each_speed(model):
    """Each speed of the window gives the main-frame amplitude along the excitation line and the larger
    relative stroke of the full steady state with impact at that speed (MODEL.md s.6 tolerance)."""
    omegas = 2 * math.pi * np.array([9.0, 13.55, 18.0])
    w = operating_window(model, omegas, WindowLimits())
    beta = model.machine.beta
    for j, om in enumerate(omegas):
        _, q = model.run_steady_state(float(om)).with_impact.waveform(4096)
        s = q[0] * math.cos(beta) + q[1] * math.sin(beta)
        main = (s.max() - s.min()) / 2
        rel = max((q[2].max() - q[2].min()) / 2, (q[3].max() - q[3].min()) / 2)
        assert w.main_amplitude[j] == pytest.approx(main, rel=1e-3)
        assert w.relative_amplitude[j] == pytest.approx(rel, rel=1e-3)
