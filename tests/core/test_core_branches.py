"""The core's less travelled branches, each reached by a real input and checked against an
independent computation: the direct complex solve for ill-conditioned eigenvectors (core/harmonic.py),
expm stepping of the transient (core/transient.py), the quadrature refusal (core/impact.py), the
"material never leaves the deck" warning (core/model.py), coarser sweep sampling, run-down, the
Radau switch for stiff run-ups and the run-up's time budget (core/checks.py)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import scipy.linalg
from scipy.integrate import solve_ivp

import flipflow.core.checks
from flipflow.core.checks import (RUNUP_EVALUATION_BUDGET, RUNUP_MAX_EVALUATIONS, RunUpFailed, run_up,
                                  run_up_evaluations)
from flipflow.core.harmonic import EIGENVECTOR_CONDITION_LIMIT, FrequencyResponse, direct_response
from flipflow.core.impact import MAX_PANELS_PER_LAUNCH, QuadratureTooLarge
from flipflow.core.model import FlipFlowModel, design_warnings
from flipflow.core.scenario import resolve
from flipflow.core.transient import from_rest, homogeneous

from tests.support.core_support import (DOFS, PRESETS, REFUSED_BY_QUADRATURE, TOL_AMP_NOIMPACT_REL, integrate, matrices,
                                        omega_of, raised_damping)


def critically_damped_phi(factor: float = 1.0):
    """The default preset with the decoupled φ row (J1·φ'' + c1y·l2²·φ' + k1y·l2²·φ, eqs 15-17)
    critically damped, c1y·l2² = 2·sqrt(k1y·l2²·J1), times `factor`: at factor 1 its double
    eigenvalue is defective and the state matrix's eigenvectors are (numerically) parallel."""
    s = resolve()
    c = 2 * math.sqrt(s.k1y_N_per_m * s.J1_kg_m2) / s.l2_m
    return resolve(None, {"c1y_N_s_per_m": c * factor})


def eigenvector_condition(model: FlipFlowModel) -> float:
    _, V = np.linalg.eig(model.matrices.state_matrix())
    return float(np.linalg.cond(V))


@pytest.fixture(scope="module")
def critical():
    model = FlipFlowModel(critically_damped_phi())
    assert eigenvector_condition(model) >= EIGENVECTOR_CONDITION_LIMIT, "the input must reach the fallback"
    return model


# ---------------------------------------------------------------- ill-conditioned eigenvectors


def test_ill_conditioned_eigenvectors_fall_back_to_the_direct_solve(critical):
    """FrequencyResponse equals (K - Ω²M + iΩC)⁻¹F of our own matrices (eqs 15-17) at 1e-12, single and
    batched; its φ row equals the critically damped single-DOF response F/(k - JΩ² + iΩc)."""
    s = critical.scenario
    M, K, C = matrices(s)
    fr = FrequencyResponse(critical.matrices)
    rng = np.random.default_rng(12)
    w0 = omega_of(s)
    wn_phi = math.sqrt(s.k1y_N_per_m * s.l2_m**2 / s.J1_kg_m2)
    Omega = np.concatenate([np.arange(0, 8) * w0, [wn_phi, 0.5 * wn_phi, 2 * wn_phi], rng.uniform(1, 300, 8)])
    F = rng.normal(size=(len(Omega), 5)) + 1j * rng.normal(size=(len(Omega), 5))
    X = fr.solve(Omega, F)
    for w, f, x in zip(Omega, F, X):
        ref = np.linalg.solve(K - w * w * M + 1j * w * C, f)
        assert np.linalg.norm(x - ref) <= 1e-12 * np.linalg.norm(ref)
        assert np.linalg.norm(direct_response(critical.matrices, w, f) - x) <= 1e-12 * np.linalg.norm(ref)
        J, k, c = s.J1_kg_m2, s.k1y_N_per_m * s.l2_m**2, s.c1y_N_s_per_m * s.l2_m**2
        assert abs(x[4] - f[4] / (k - J * w * w + 1j * c * w)) <= 1e-12 * abs(x[4])
    many = fr.solve_many(np.stack([Omega, 2 * Omega]), np.stack([F, F]))
    np.testing.assert_allclose(many[0], X, rtol=1e-14, atol=0)
    np.testing.assert_allclose(many[1], fr.solve(2 * Omega, F), rtol=1e-14, atol=0)


def test_fallback_joins_the_modal_path_continuously(critical):
    """A damping 1e-6 above critical keeps well-conditioned eigenvectors (modal path): its solve, sweep
    and steady state differ from the critically damped one's (direct path) by about 1e-6, not more."""
    near = FlipFlowModel(critically_damped_phi(1 + 1e-6))
    assert eigenvector_condition(near) < 1e-3 * EIGENVECTOR_CONDITION_LIMIT
    a, b = critical.run_solve().to_dict(), near.run_solve().to_dict()
    for which in ("without_impact", "with_impact"):
        for dof in DOFS:
            assert b[which][dof]["amplitude"] == pytest.approx(a[which][dof]["amplitude"], rel=1e-5), (which, dof)
    omegas = 2 * math.pi * np.linspace(2, 30, 15)
    sa, sb = critical.run_sweep(omegas), near.run_sweep(omegas)
    np.testing.assert_allclose(sb.amplitude_with, sa.amplitude_with, rtol=1e-5, atol=0)
    np.testing.assert_allclose(sb.amplitude_without, sa.amplitude_without, rtol=1e-5, atol=0)


# ---------------------------------------------------------------- transient by expm stepping


def test_expm_stepping_equals_solve_ivp_of_the_free_motion(critical):
    """homogeneous() steps z_{j+1} = e^{AΔt} z_j (eigenvectors ill-conditioned); z' = A z by DOP853 at
    rtol 1e-12 from the same start agrees to 1e-9 of the largest displacement."""
    sm = critical.matrices
    A = sm.state_matrix()
    z0 = np.array([1e-3, -2e-3, 5e-4, 1e-4, 3e-3, 0.02, 0.01, -0.03, 0.004, -0.05])
    dt, n = 2 * math.pi / critical.machine.omega / 64, 64 * 20
    q = homogeneous(sm, z0, dt, n)
    t = np.arange(n) * dt
    sol = solve_ivp(lambda _, z: A @ z, (0, t[-1]), z0, method="DOP853", t_eval=t, rtol=1e-12, atol=1e-16)
    assert sol.success
    np.testing.assert_allclose(q, sol.y[:5], rtol=0, atol=1e-9 * np.abs(sol.y[:5]).max())
    # and the critically damped φ row is (φ0 + (φ0' + ωn φ0)·t)·e^{-ωn t}
    s = critical.scenario
    wn = math.sqrt(s.k1y_N_per_m * s.l2_m**2 / s.J1_kg_m2)
    phi = (z0[4] + (z0[9] + wn * z0[4]) * t) * np.exp(-wn * t)
    np.testing.assert_allclose(q[4], phi, rtol=0, atol=1e-9 * abs(z0[4]))
    np.testing.assert_allclose(q[:, 7], (scipy.linalg.expm(A * t[7]) @ z0)[:5], rtol=0, atol=1e-12)


def test_transient_from_rest_by_expm_equals_solve_ivp(critical):
    """from_rest of the ill-conditioned model (expm path) against solve_ivp DOP853 of eq 41 without
    impact, from q = q' = 0 over 1 s: MODEL.md's 1e-4 of each amplitude, pointwise."""
    s = critical.scenario
    st = critical.run_steady_state()
    tr = from_rest(critical.matrices, st.without_impact, duration=1.0, samples_per_period=64)
    q = integrate(s, np.zeros(10), tr.t, with_impact=False)
    amp = np.array([st.without_impact.stats()[d].amplitude for d in DOFS])
    assert np.all(np.max(np.abs(tr.q - q), axis=1) <= TOL_AMP_NOIMPACT_REL * amp)
    assert np.all(np.max(np.abs(tr.q[:, :64] - st.without_impact.at(tr.t[:64])), axis=1) > 10 * TOL_AMP_NOIMPACT_REL * amp)


# ---------------------------------------------------------------- quadrature refusal

def test_quadrature_refuses_an_unresolvable_flight_phase():
    model = FlipFlowModel(resolve(None, REFUSED_BY_QUADRATURE))
    with pytest.raises(QuadratureTooLarge, match=f"more than {MAX_PANELS_PER_LAUNCH} quadrature panels"):
        model.run_solve()
    with pytest.raises(QuadratureTooLarge, match="314.159 rad/s"):
        model.run_sweep(np.array([2 * math.pi * 50.0]))
    # one step less extreme it is resolved: the refusal is the panel limit, not the input
    ok = FlipFlowModel(resolve(None, {**REFUSED_BY_QUADRATURE, "m0e_kg_m": 5e3})).run_steady_state()
    assert 100 < ok.impact.forces.panels.max() <= MAX_PANELS_PER_LAUNCH


# ---------------------------------------------------------------- "material never leaves the deck"


def test_no_flight_warning_follows_the_mean_flying_fraction():
    """design_warnings names a deck the material never leaves (mean flying fraction 0) and says nothing
    while material flies. No schema-valid scenario has fraction 0 (the launch velocity changes sign over
    a period, and MODEL.md counts every upward launch as flight: β = 0, T = 0 still gives 0.5), so the
    rule is checked on the real summary of such a scenario with only the fraction set to 0."""
    model = FlipFlowModel(resolve(None, {"beta_deg": 0, "panel_accel_g": 0}))
    solved = model.run_solve()
    assert solved.impact.mean_flying_fraction == pytest.approx(0.5, abs=1e-12)
    assert not any("never leaves the deck" in w for w in solved.warnings)
    grounded = dataclasses.replace(solved.impact, mean_flying_fraction=0.0)
    warnings = design_warnings(solved.modal, solved.steady.omega, grounded)
    assert "the material never leaves the deck: no impact force" in warnings
    assert warnings[:-1] == design_warnings(solved.modal, solved.steady.omega, solved.impact)


# ---------------------------------------------------------------- samples per period in sweeps


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("samples, tol", [(1024, 1e-3), (512, 2e-3)])
def test_coarser_sweep_sampling_stays_close_to_2048(preset, samples, tol):
    """The API's 1024 and 512 launch times per period against 2048, on the API's default sweep
    (1-30 Hz, 200 points), relative to each amplitude: 1024 within the documented 1e-3 (measured
    2.3e-4 / 4.7e-4); 512 measured 6.0e-4 / 1.7e-3 (paper-printed y2 at 13.8 Hz), so 2e-3 here."""
    s = resolve(preset)
    omegas = 2 * math.pi * np.linspace(1, 30, 200)
    fine = FlipFlowModel(s).run_sweep(omegas)
    coarse = FlipFlowModel(s, n_samples=samples).run_sweep(omegas)
    np.testing.assert_allclose(coarse.amplitude_with, fine.amplitude_with, rtol=tol, atol=0)
    np.testing.assert_allclose(coarse.amplitude_without, fine.amplitude_without, rtol=1e-12, atol=0)
    assert not np.array_equal(coarse.amplitude_with, fine.amplitude_with), "the sampling must take effect"


# ---------------------------------------------------------------- run-down, Radau, budget


def test_run_down_starts_in_the_steady_state_and_comes_to_rest():
    """direction="down": ω falls linearly from the operating speed to 0, starting from the no-impact
    steady state, which the first instants follow; after the ramp the free motion decays (damping
    raised: slowest pole about -10 /s, 2 s of plateau)."""
    model = FlipFlowModel(raised_damping("paper-calibrated"))
    w_op = model.machine.omega
    r = run_up(model, ramp_time=2.0, direction="down", settle_time=2.0, points=8000)
    assert r.direction == "down" and r.omega[0] == pytest.approx(w_op, rel=1e-12)
    np.testing.assert_allclose(r.omega, w_op * np.clip(1 - r.t / 2.0, 0, None), rtol=0, atol=1e-9 * w_op)
    steady = model.run_steady_state().without_impact
    amp = np.array([steady.stats()[d].amplitude for d in DOFS])
    np.testing.assert_allclose(r.q[:, 0], steady.at(np.zeros(1))[:, 0], rtol=0, atol=1e-12 * amp.max())
    early = r.t < 0.125 * 2 * math.pi / w_op  # an eighth of a period: the ramp's phase lag ω·t²/(2·ramp) < 2e-3 rad
    assert np.all(np.max(np.abs(r.q[:, early] - steady.at(r.t[early])), axis=1) <= 1e-2 * amp)
    assert np.all(np.max(np.abs(r.q[:, r.t > 3.5]), axis=1) <= 1e-3 * amp)


def test_run_down_meets_the_y1_resonance_below_its_natural_frequency():
    """Over a 4 s ramp of the default preset the y1 mode (17 rad/s) rings up to several times its
    steady amplitude at the operating speed; the response lags the sweep, so the peak comes at a speed
    below ω_n on the way down and above it on the way up."""
    model = FlipFlowModel(resolve())
    modal = model.run_modal()
    wn_y1 = next(w for i, w in enumerate(modal.natural_frequencies_rad_s) if modal.dominant_dof(i) == "y1")
    steady_y1 = abs(model.steady_solver.no_impact_first_harmonic(model.machine.omega)[1])
    down = run_up(model, ramp_time=4.0, direction="down", points=4000)
    up = run_up(model, ramp_time=4.0, direction="up", points=4000)
    assert down.peak_amplitude["y1"] > 3 * steady_y1
    assert 0.3 * wn_y1 < down.peak_speed["y1"] < wn_y1 < up.peak_speed["y1"] < 2 * wn_y1


def test_stiff_run_up_switches_to_radau_and_settles_to_the_steady_state(monkeypatch):
    """A rubber spring k2y of 1e11 N/m puts an eigenvalue of about 3e3 rad/s beyond RK45's stability
    region at the step limit T/16: the run-up must integrate with Radau (seen by recording the method
    solve_ivp is called with) and end in the harmonic steady state."""
    methods = []

    def recording_solve_ivp(*args, **kw):
        methods.append(kw["method"])
        return solve_ivp(*args, **kw)

    monkeypatch.setattr(flipflow.core.checks, "solve_ivp", recording_solve_ivp)
    stiff = FlipFlowModel(resolve("paper-calibrated", {**raised_damping("paper-calibrated").model_dump(),
                                                       "k2y_N_per_m": 1e11}))
    r = run_up(stiff, ramp_time=1.0, settle_time=2.0, points=6000)
    soft = run_up(FlipFlowModel(raised_damping("paper-calibrated")), ramp_time=1.0, settle_time=0.5, points=500)
    assert methods == ["Radau", "RK45"] and soft.t[-1] == pytest.approx(1.5)
    X1 = stiff.steady_solver.no_impact_first_harmonic(stiff.machine.omega)
    tail = r.t > r.t[-1] - 6 * 2 * math.pi / stiff.machine.omega
    for i, dof in enumerate(DOFS):
        if abs(X1[i]) > 1e-9:
            amp = (r.q[i, tail].max() - r.q[i, tail].min()) / 2
            assert amp == pytest.approx(abs(X1[i]), rel=2e-3), dof


def test_run_up_over_its_evaluation_budget_fails_naming_it():
    model = FlipFlowModel(resolve())
    with pytest.raises(RunUpFailed, match="exceeded its budget of 5000 evaluations"):
        run_up(model, ramp_time=30.0, settle_time=10.0, max_evaluations=5000)


@pytest.mark.parametrize("with_impact", [False, True])
def test_a_run_up_spends_about_its_estimated_evaluations(with_impact):
    """The API refuses run-ups estimated above RUNUP_MAX_EVALUATIONS; the budget is twice that, so the
    estimate must not undercount by 2x: measured within 0.4x-1.6x of it (2 s ramp, 0.5 s plateau)."""
    model = FlipFlowModel(resolve())
    r = run_up(model, ramp_time=2.0, settle_time=0.5, with_impact=with_impact)
    estimate = run_up_evaluations(model, 2.0, 0.5, with_impact)
    assert 0.4 * estimate <= r.evaluations <= 1.6 * estimate
    assert RUNUP_EVALUATION_BUDGET == 2 * RUNUP_MAX_EVALUATIONS

