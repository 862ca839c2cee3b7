"""The periodic steady state with impact (MODEL.md s.0, s.4, s.6) and the option switches (s.1-s.5).

Static offsets are K⁻¹ times the mean generalized force (MODEL.md s.9), with the mean computed here
by scipy quad of the impact force over one period — independent of the solver's sample grid and
FFT. Time-origin invariance (s.0: the steady state does not depend on where one period's sample
grid starts), sample-count convergence and the option switches follow.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from flipflow.core.impact import ImpactInputs, impact_forces
from flipflow.core.matrices import SystemMatrices
from flipflow.core.model import FlipFlowModel
from flipflow.core.scenario import ValidationError, resolve
from flipflow.core.si import to_si
from flipflow.core.steady import generalized_impact_force, motion_phase as core_motion_phase
from flipflow.core.study import paper_study, run_study

from tests.support.core_support import (DOFS, PRESETS, TOL_WITH_IMPACT_REL_SCALE, excitation_force, frame_masses,
                                        impact_inputs, matrices, motion_phase, omega_of)


def stats_dict(stats) -> dict:
    return {d: v.to_dict() for d, v in stats.items()}


def scale_of(stats: dict, dof: str) -> float:
    return max(stats[dof]["amplitude"], abs(stats[dof]["offset"]))


def assert_stats_close(a: dict, b: dict, rel_scale: float = TOL_WITH_IMPACT_REL_SCALE):
    """amplitude, offset, max, min of every DOF within rel_scale × max(amplitude, |offset|)."""
    for dof in DOFS:
        tol = rel_scale * scale_of(b, dof)
        for key in ("amplitude", "offset", "max", "min"):
            assert abs(a[dof][key] - b[dof][key]) <= tol, (dof, key, a[dof][key], b[dof][key])


# ---------------------------------------------------------------- static offset = K⁻¹ · mean force


def mean_impact_force_by_quad(s, B: float, psi: float) -> np.ndarray:
    """(1/T)∫ over one period of [Fx, Fy, M1](τ), by scipy quad of the kernel at single launch
    times, with the kinks of the force (panel push starts/ends, flight opens/closes) as points."""
    w = omega_of(s)
    period = 2 * math.pi / w
    p = impact_inputs(s, w, B)
    a0 = psi / w  # τ runs over [ψ/ω, ψ/ω + T] as t runs over one period
    grid = a0 + np.linspace(0, period, 4001)
    fl = impact_forces(grid, p).flying_fraction > 0
    points = [0.5 * (grid[i] + grid[i + 1]) for i in np.nonzero(np.diff(fl.astype(int)))[0]]
    for k in range(-2, 4):  # ωτ = π/2 (cos turns negative), ω(τ + t1) = ±π/2
        for c in (0.5 * math.pi + 2 * math.pi * k, -0.5 * math.pi + 2 * math.pi * k):
            for t in (c / w, c / w - p.t1):
                if a0 < t < a0 + period:
                    points.append(t)
    points = sorted(points)
    out = []
    for name in ("Fx", "Fy", "M1"):
        def f(tau, name=name):
            return float(getattr(impact_forces(np.array([tau]), p), name)[0])
        val, _ = quad(f, a0, a0 + period, points=points, limit=400, epsabs=0, epsrel=1e-10)
        out.append(val / period)
    return np.array(out)


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("split", ["paper", "lagrange"])
def test_static_offset_is_K_inverse_mean_force(preset, split):
    """Offsets with impact = K⁻¹ · mean(F) (MODEL.md s.9), mean(F) of eq 41 by quad; tolerance
    1e-3 × max(amplitude, |offset|) per DOF (MODEL.md s.6)."""
    s = resolve(preset, {"force_split": split})
    _, K, _ = matrices(s)
    r = FlipFlowModel(s).run_solve()
    B, psi = motion_phase(s, omega_of(s))
    Fx, Fy, M1 = mean_impact_force_by_quad(s, B, psi)
    main = 1.0 if split == "lagrange" else 0.5
    mean_F = np.array([main * Fx, main * Fy, 0.5 * Fx, 0.5 * Fy, M1])
    expected = np.linalg.solve(K, mean_F)
    with_ = stats_dict(r.with_impact)
    for i, dof in enumerate(DOFS):
        assert abs(with_[dof]["offset"] - expected[i]) <= TOL_WITH_IMPACT_REL_SCALE * scale_of(with_, dof), dof
    # the reported mean forces (grid means) agree with the quad means (MODEL.md s.6: 1e-3·P)
    P = excitation_force(s, omega_of(s))
    for name, v in zip(("Fx", "Fy", "M1"), (Fx, Fy, M1)):
        assert abs(getattr(r.impact, name).mean - v) <= 1e-3 * P


@pytest.mark.parametrize("preset", PRESETS)
def test_offset_ratios_forced_by_eq_41(preset):
    """MODEL.md s.9: with eq 41 x2_off/x1_off = k1x/(k2x + k3x) (0.913 for Table 1) and
    y2_off/y1_off = k1y/k2y, whatever the impact force."""
    s = resolve(preset)
    r = FlipFlowModel(s).run_solve().with_impact
    assert r["x2"].offset / r["x1"].offset == pytest.approx(
        s.k1x_N_per_m / (s.k2x_N_per_m + s.k3x_N_per_m), rel=1e-9)
    assert r["y2"].offset / r["y1"].offset == pytest.approx(s.k1y_N_per_m / s.k2y_N_per_m, rel=1e-9)
    assert s.k1x_N_per_m / (s.k2x_N_per_m + s.k3x_N_per_m) == pytest.approx(0.913, abs=5e-4)


# ---------------------------------------------------------------- time origin (MODEL.md s.0)


@pytest.mark.parametrize("preset", PRESETS)
def test_time_origin_of_the_sample_grid_does_not_matter(preset):
    """run_steady_state(t0=...) shifts the sample grid; the periodic solution (referred to t = 0)
    stays: amplitude/offset/max/min within 1e-3 × max(amplitude, |offset|) (MODEL.md s.6); a whole
    period of shift reproduces the t0 = 0 result to rounding."""
    model = FlipFlowModel(resolve(preset))
    period = 2 * math.pi / model.machine.omega
    base = model.run_steady_state()
    ref = stats_dict(base.with_impact.stats())
    for frac in (0.37, -0.123, 0.5 / 2048, 5.5):
        st = model.run_steady_state(t0=frac * period)
        assert_stats_close(stats_dict(st.with_impact.stats()), ref)
        # the low harmonics themselves are the same functions of t
        for i, dof in enumerate(DOFS):
            tol = TOL_WITH_IMPACT_REL_SCALE * scale_of(ref, dof)
            assert np.max(np.abs(st.with_impact.harmonics[:16, i] - base.with_impact.harmonics[:16, i])) <= tol
        assert st.B == base.B and st.psi == base.psi
    whole = model.run_steady_state(t0=period)
    assert_stats_close(stats_dict(whole.with_impact.stats()), ref, rel_scale=1e-9)


@pytest.mark.parametrize("preset", PRESETS)
def test_motion_phase_matches_the_no_impact_waveform(preset):
    """s(t) = (x1 + x2) cos β + (y1 + y2) sin β of the no-impact state is B·sin(ωt + ψ) (eq 19 with
    τ = t + ψ/ω, MODEL.md s.0 items 3-4), and v2(τ) of eq 20 is ds/dt at the same t."""
    s = resolve(preset)
    model = FlipFlowModel(s)
    st = model.run_steady_state()
    w, b = model.machine.omega, model.machine.beta
    t, q = st.without_impact.waveform(256)
    sig = (q[0] + q[2]) * math.cos(b) + (q[1] + q[3]) * math.sin(b)
    np.testing.assert_allclose(sig, st.B * np.sin(w * t + st.psi), rtol=0, atol=1e-12 * st.B)
    v = st.without_impact.velocity_waveform(256)
    ds = (v[0] + v[2]) * math.cos(b) + (v[1] + v[3]) * math.sin(b)
    from flipflow.core.impact import launch
    L = launch(t + st.psi / w, st.impact.inputs)
    np.testing.assert_allclose(L.v2, ds, rtol=0, atol=1e-12 * st.B * w)


@pytest.mark.parametrize("preset", PRESETS)
def test_launch_phase_shift_shifts_the_impact_response(preset):
    """Linear time invariance: evaluating the impact at ψ + ωΔ (MODEL.md s.0 item 4) moves the
    impact part of the response by Δ in time (exactly for Δ on the grid, to s.6 tolerance off it)."""
    model = FlipFlowModel(resolve(preset))
    solver = model.steady_solver
    st = model.run_steady_state()
    w, period = st.omega, 2 * math.pi / st.omega
    t = np.linspace(0, period, 97)
    base = st.with_impact.at(t + 0.0) - st.without_impact.at(t)
    ref = stats_dict(st.with_impact.stats())
    for steps, exact in ((512, True), (37, True), (100.4, False)):
        dt = steps * period / solver.n
        moved = solver.with_impact(w, solver.impact_period(w, st.B, st.psi + w * dt))
        got = moved.at(t) - st.without_impact.at(t)
        want = st.with_impact.at(t + dt) - st.without_impact.at(t + dt)
        for i, dof in enumerate(DOFS):
            tol = (1e-9 if exact else TOL_WITH_IMPACT_REL_SCALE) * scale_of(ref, dof)
            assert np.max(np.abs(got[i] - want[i])) <= tol, (dof, steps)
        assert np.max(np.abs(got - base)) > 0  # the shift does move something


# ---------------------------------------------------------------- convergence (MODEL.md s.6)


def numeric_figures(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(numeric_figures(v, f"{prefix}{k}."))
        elif isinstance(v, list):
            out.update({f"{prefix}{k}[{i}]": x for i, x in enumerate(v) if isinstance(x, float)})
        elif isinstance(v, (int, float)) and not isinstance(v, bool):
            out[prefix + k] = float(v)
    return out


@pytest.mark.parametrize("preset", PRESETS)
def test_doubling_samples_changes_no_figure_by_more_than_0p1_percent(preset):
    s = resolve(preset)
    a = numeric_figures(FlipFlowModel(s, n_samples=2048).run_solve().to_dict())
    b = numeric_figures(FlipFlowModel(s, n_samples=4096).run_solve().to_dict())
    assert a.keys() == b.keys() and len(a) > 60
    for k in a:
        if a[k] == 0.0:
            assert b[k] == 0.0, k
        else:
            assert abs(b[k] - a[k]) <= 1e-3 * abs(a[k]), (k, a[k], b[k])


# ---------------------------------------------------------------- options (MODEL.md s.1-s.5)


@pytest.mark.parametrize("placement", ["floating", "split", "main", "none"])
def test_mass_placement(placement):
    """m_p = η·m goes to m2 (floating), half each (split), m1 (main) or nowhere (none); J1 and the
    impacting mass m3 = η·m do not change (MODEL.md s.1)."""
    s = resolve("paper-calibrated", {"mass_placement": placement})
    sm = SystemMatrices.of(to_si(s))
    mp = s.binding_coefficient * s.material_mass_kg
    add1, add2 = {"floating": (0, mp), "split": (mp / 2, mp / 2), "main": (mp, 0), "none": (0, 0)}[placement]
    m1, m2 = s.m1_kg + add1, s.m2_kg + add2
    assert frame_masses(s) == pytest.approx((m1, m2), rel=1e-15)
    expected = np.array([[m1 + m2, 0, m2, 0, 0], [0, m1 + m2, 0, m2, 0], [m2, 0, m2, 0, 0],
                         [0, m2, 0, m2, 0], [0, 0, 0, 0, s.J1_kg_m2]])
    np.testing.assert_allclose(sm.M, expected, rtol=1e-15)
    np.testing.assert_array_equal(sm.K, SystemMatrices.of(to_si(resolve("paper-calibrated"))).K)
    assert to_si(s).m3 == pytest.approx(mp, rel=1e-15)
    # the impact at a fixed B does not depend on where the mass sits
    w = omega_of(s)
    tau = np.linspace(0, 2 * math.pi / w, 64)
    f = impact_forces(tau, ImpactInputs.of(to_si(s), w, 3e-3))
    f0 = impact_forces(tau, ImpactInputs.of(to_si(resolve("paper-calibrated")), w, 3e-3))
    np.testing.assert_array_equal(f.Fx, f0.Fx)


def test_force_split_lagrange_doubles_rows_1_2():
    """`lagrange`: F_x, F_y on rows 1-2 instead of F_x/2, F_y/2; rows 3-5 unchanged (MODEL.md s.4).
    B, ψ come from the no-impact state, so the x1, y1 offsets double exactly and x2, y2, φ stay."""
    paper = FlipFlowModel(resolve("paper-calibrated"))
    lag = FlipFlowModel(resolve("paper-calibrated", {"force_split": "lagrange"}))
    sp, sl = paper.run_steady_state(), lag.run_steady_state()
    assert sp.B == sl.B and sp.psi == sl.psi
    gp = generalized_impact_force(sp.impact.forces, "paper")
    gl = sl.impact.generalized
    np.testing.assert_array_equal(gl[:2], 2 * gp[:2])
    np.testing.assert_array_equal(gl[2:], gp[2:])
    np.testing.assert_array_equal(sp.impact.generalized, gp)
    off_p, off_l = sp.with_impact.harmonics[0].real, sl.with_impact.harmonics[0].real
    np.testing.assert_allclose(off_l[:2], 2 * off_p[:2], rtol=1e-9)
    np.testing.assert_allclose(off_l[2:], off_p[2:], rtol=1e-9)


def test_excitation_constant_force_keeps_P_fixed_in_a_sweep():
    """`constant_force`: P = m0e·ω0² at every ω (MODEL.md s.2): the no-impact sweep equals the
    unbalance sweep times (ω0/ω)²; `unbalance`: P = m0e·ω²."""
    unb = FlipFlowModel(resolve("paper-calibrated"))
    cst = FlipFlowModel(resolve("paper-calibrated", {"excitation": "constant_force"}))
    w0 = unb.machine.omega
    omegas = 2 * math.pi * np.linspace(1, 30, 17)
    a = unb.run_sweep(omegas, with_impact=False)
    b = cst.run_sweep(omegas, with_impact=False)
    np.testing.assert_allclose(b.amplitude_without, a.amplitude_without * (w0 / omegas) ** 2, rtol=1e-12)
    np.testing.assert_allclose(b.B, a.B * (w0 / omegas) ** 2, rtol=1e-12)
    for w in omegas:
        assert cst.machine.excitation_force(w) == pytest.approx(cst.scenario.m0e_kg_m * w0**2, rel=1e-15)
        assert unb.machine.excitation_force(w) == pytest.approx(unb.scenario.m0e_kg_m * w**2, rel=1e-15)
    # the with-impact solve of constant_force at ω uses the same P
    st = cst.run_steady_state(omega=0.5 * w0)
    assert st.P == pytest.approx(cst.scenario.m0e_kg_m * w0**2, rel=1e-15)


def test_panel_scaling():
    """`omega2`: T ∝ (ω/ω0)², t1 ∝ ω0/ω; `constant`: T, t1 fixed (MODEL.md s.5); both agree at ω0."""
    s = resolve("paper-calibrated")
    m2 = to_si(s)
    mc = to_si(s.with_changes(panel_scaling="constant"))
    w0 = m2.omega
    T0, t10 = s.panel_accel_g * 9.81, s.panel_work_time_s
    for w in (0.3 * w0, w0, 1.7 * w0):
        pc = ImpactInputs.of(mc, w, 1e-3)
        assert pc.T == pytest.approx(T0, rel=1e-15) and pc.t1 == pytest.approx(t10, rel=1e-15)
        p2 = ImpactInputs.of(m2, w, 1e-3)
        assert p2.T == pytest.approx(T0 * (w / w0) ** 2, rel=1e-14)
        assert p2.t1 == pytest.approx(t10 * w0 / w, rel=1e-14)
    a = FlipFlowModel(s).run_sweep(np.array([w0, 1.5 * w0]))
    b = FlipFlowModel(s.with_changes(panel_scaling="constant")).run_sweep(np.array([w0, 1.5 * w0]))
    np.testing.assert_allclose(a.amplitude_with[:, 0], b.amplitude_with[:, 0], rtol=1e-12)
    assert not np.allclose(a.amplitude_with[:, 1], b.amplitude_with[:, 1], rtol=1e-3)


def test_self_consistent_feedback_paper_printed():
    """MODEL.md s.3: paper-printed at its operating speed needs the root solve and gives
    B = 16.87 mm, ψ = 1.670 rad (1e-3 relative); the result is a fixed point of (B, ψ) -> first
    harmonic of s with impact."""
    model = FlipFlowModel(resolve("paper-printed", {"impact_feedback": "self_consistent"}))
    st = model.run_steady_state()
    assert st.feedback_method == "root_hybr"
    assert st.B == pytest.approx(16.87e-3, rel=1e-3)
    assert st.psi == pytest.approx(1.670, rel=1e-3)
    check_fixed_point(model, st)


def test_self_consistent_feedback_paper_calibrated_fixed_point():
    model = FlipFlowModel(resolve("paper-calibrated", {"impact_feedback": "self_consistent"}))
    st = model.run_steady_state()
    assert st.feedback_method in ("fixed_point", "root_hybr")
    assert st.feedback_method != "fixed_point" or 1 <= st.feedback_iterations <= 30
    check_fixed_point(model, st)
    d = FlipFlowModel(model.scenario).run_solve().to_dict()
    assert d["impact_feedback_method"] == st.feedback_method
    assert d["B_m"] == pytest.approx(st.B, rel=1e-12)


def check_fixed_point(model, st):
    """s(t) of the with-impact waveform, first Fourier coefficient by our own DFT: B sin(ωt + ψ)."""
    w, b = st.omega, model.machine.beta
    t, q = st.with_impact.waveform(4096)
    sig = (q[0] + q[2]) * math.cos(b) + (q[1] + q[3]) * math.sin(b)
    c1 = 2 * np.mean(sig * np.exp(-1j * w * t))  # s ≈ Re(c1 e^{iωt}) = Im(i c1 e^{iωt})
    S = 1j * c1
    assert abs(S) == pytest.approx(st.B, rel=1e-7)
    assert abs(math.remainder(np.angle(S) - st.psi, 2 * math.pi)) < 1e-7
    Bc, psic = core_motion_phase(st.with_impact.harmonics[1], b)
    assert Bc == pytest.approx(st.B, rel=1e-8)


# ---------------------------------------------------------------- sweeps and studies (MODEL.md s.5)


@pytest.mark.parametrize("preset", PRESETS)
def test_sweep_point_at_operating_speed_equals_the_solve(preset):
    """A sweep (128 harmonics per frequency) at ω0 gives the solve's amplitudes: without impact to
    1e-9, with impact to 1e-3 × max(amplitude, |offset|); B, ψ identical."""
    model = FlipFlowModel(resolve(preset))
    r = model.run_solve()
    sw = model.run_sweep(np.array([model.machine.omega]))
    with_ = stats_dict(r.with_impact)
    for i, dof in enumerate(DOFS):
        assert sw.amplitude_without[i, 0] == pytest.approx(r.without_impact[dof].amplitude, rel=1e-9)
        tol = TOL_WITH_IMPACT_REL_SCALE * scale_of(with_, dof)
        assert abs(sw.amplitude_with[i, 0] - with_[dof]["amplitude"]) <= tol
        assert abs(sw.offset_with[i, 0] - with_[dof]["offset"]) <= tol
    assert sw.B[0] == pytest.approx(r.steady.B, rel=1e-12)


def test_paper_studies_values():
    """Section 5's studies: m = 5000/6000/7000 kg, η = 0.2/0.3/0.4, T = 0.8/1.0/1.2 × preset
    (MODEL.md s.5); a value outside its range is refused."""
    base = resolve("paper-calibrated")
    members = paper_study(base, "material_acceleration")
    assert [m.value for m in members] == pytest.approx([40.0, 50.0, 60.0])
    assert members[1].solve.to_dict()["B_m"] == pytest.approx(
        FlipFlowModel(base).run_solve().to_dict()["B_m"], rel=1e-15)
    assert [m.value for m in paper_study(base, "binding_coefficient")] == [0.2, 0.3, 0.4]
    assert [m.value for m in paper_study(base, "material_mass")] == [5000.0, 6000.0, 7000.0]
    # more material pushes harder: the mean F_x grows with m
    fx = [m.solve.impact.Fx.mean for m in paper_study(base, "material_mass")]
    assert fx[0] < fx[1] < fx[2]
    with pytest.raises(ValidationError):
        run_study(base, "binding_coefficient", [0.5, 1.5])


# ---------------------------------------------------------------- refusals (MODEL.md s.7)


def test_random_valid_scenarios_give_finite_results_or_a_named_refusal():
    """'A valid input whose result is not finite ... is refused with the reason, never returned
    as NaN' (MODEL.md s.7); a self-consistent feedback that does not converge is an error naming
    the frequency (s.3)."""
    from flipflow.core.harmonic import ModelNotFinite
    from flipflow.core.impact import QuadratureTooLarge
    from flipflow.core.scenario import NUMERIC_FIELDS, field_range
    from flipflow.core.steady import FeedbackNotConverged

    def finite(o):
        if isinstance(o, dict):
            return all(finite(v) for v in o.values())
        if isinstance(o, list):
            return all(finite(v) for v in o)
        return not isinstance(o, float) or math.isfinite(o)

    rng = np.random.default_rng(7)
    outcomes = {"ok": 0, "refused": 0}
    for _ in range(40):
        v = {}
        for name in NUMERIC_FIELDS:
            lo, hi = field_range(name)
            v[name] = float(np.exp(rng.uniform(math.log(max(lo, 1e-2)), math.log(hi)))) \
                if hi / max(lo, 1e-2) > 1e3 else float(rng.uniform(lo, hi))
        v["centroid_angle_deg"] = float(rng.uniform(0, v["arc_angle_deg"]))
        v["impact_feedback"] = str(rng.choice(["none", "self_consistent"]))
        try:
            d = FlipFlowModel(resolve(None, v)).run_solve().to_dict()
        except FeedbackNotConverged as exc:
            assert "rad/s" in str(exc)
            outcomes["refused"] += 1
            continue
        except (ModelNotFinite, QuadratureTooLarge) as exc:
            assert str(exc)
            outcomes["refused"] += 1
            continue
        assert finite(d), v
        outcomes["ok"] += 1
    assert outcomes["ok"] >= 20


def test_undamped_resonance_is_refused():
    """Zero damping with ω exactly at the φ natural frequency sqrt(k1y l2²/J1): ModelNotFinite."""
    from flipflow.core.harmonic import ModelNotFinite

    s = resolve("paper-calibrated")
    w = math.sqrt(s.k1y_N_per_m * s.l2_m**2 / s.J1_kg_m2)
    zero = {f: 0.0 for f in ("c1x_N_s_per_m", "c1y_N_s_per_m", "c2x_N_s_per_m", "c2y_N_s_per_m",
                             "c3x_N_s_per_m")}
    model = FlipFlowModel(resolve("paper-calibrated", {**zero, "speed_rpm": w * 60 / (2 * math.pi)}))
    assert model.machine.omega == w
    with pytest.raises(ModelNotFinite):
        model.run_solve()


@pytest.mark.parametrize("overrides, still", [({"l1_m": 0.0}, {"phi"}),
                                              ({"l1_m": 0.0, "beta_deg": 0.0}, {"y1", "y2", "phi"}),
                                              ({"l1_m": 0.0, "beta_deg": 90.0}, {"x1", "x2", "phi"})])
def test_amplitude_change_is_none_for_a_dof_that_does_not_move(overrides, still):
    """cos 90° = 6e-17 is not motion: the change of an unexcited DOF is undefined, never ~1e16."""
    from flipflow.core.model import FlipFlowModel
    from flipflow.core.scenario import resolve

    change = FlipFlowModel(resolve(None, overrides)).run_solve().amplitude_change
    assert {d for d, v in change.items() if v is None} == still
    assert all(abs(v) < 10 for v in change.values() if v is not None)


def test_sweep_does_not_depend_on_how_it_is_split_over_threads():
    """Frequencies split over threads (interleaved) and in blocks give the same curves, in order."""
    from flipflow.core.sweep import iter_sweep, concatenate

    model = FlipFlowModel(resolve("paper-calibrated"))
    omegas = 2 * math.pi * np.linspace(2, 25, 23)
    one = model.steady_solver
    serial = concatenate(list(iter_sweep(one, omegas, block=23, threads=1)))
    split = concatenate(list(iter_sweep(one, omegas, block=7, threads=3)))
    np.testing.assert_array_equal(split.omega, omegas)
    np.testing.assert_allclose(split.amplitude_with, serial.amplitude_with, rtol=1e-13, atol=0)
    np.testing.assert_allclose(split.offset_with, serial.offset_with, rtol=1e-12, atol=1e-18)


def test_self_consistent_sweep_point_equals_the_self_consistent_solve():
    """With impact_feedback = self_consistent the sweep iterates B, ψ at every frequency (MODEL.md s.5):
    at ω0 it gives the solve's B, ψ and amplitudes with impact (MODEL.md s.6 tolerance)."""
    model = FlipFlowModel(resolve(None, {"impact_feedback": "self_consistent"}))
    r = model.run_solve()
    assert r.steady.feedback_method != "none"
    sw = model.run_sweep(np.array([model.machine.omega]))
    with_ = stats_dict(r.with_impact)
    assert sw.B[0] == pytest.approx(r.steady.B, rel=1e-9)
    assert sw.psi[0] == pytest.approx(r.steady.psi, abs=1e-9)
    for i, dof in enumerate(DOFS):
        assert abs(sw.amplitude_with[i, 0] - with_[dof]["amplitude"]) <= TOL_WITH_IMPACT_REL_SCALE * scale_of(with_, dof)
