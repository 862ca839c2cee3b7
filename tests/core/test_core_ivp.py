"""The harmonic steady state and the exact transient against scipy solve_ivp (DOP853).

The right-hand side is M q'' + C q' + K q = F(t) with our own M, K, C (eqs 15-17) and F of eq 41
(force split `paper`): [P cosβ s + Fx/2, P sinβ s + Fy/2, Fx/2, Fy/2, -P l1 s + M1], s = sin ωt,
the impact evaluated directly by core.impact.impact_forces at τ = t + ψ/ω (MODEL.md s.0 item 4)
at every RHS call, with B, ψ from our own no-impact solve — never from the FFT harmonics.

Two independent routes to the steady state:
- start at the harmonic periodic state at t = 0 and integrate several periods: any error in the
  harmonic solution excites a homogeneous part that does not decay within the run;
- integrate from rest a raised-damping scenario (both methods solve the same scenario) until the
  transient has decayed by e^-16, then compare the last period.
Tolerances (MODEL.md s.6): without impact 1e-4 × amplitude, with impact 1e-3 × max(amplitude,
|offset|), per DOF, pointwise.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from flipflow.core.matrices import SystemMatrices
from flipflow.core.model import FlipFlowModel
from flipflow.core.scenario import resolve
from flipflow.core.si import to_si
from flipflow.core.transient import from_rest

from tests.support.core_support import (DOFS, PRESETS, TOL_AMP_NOIMPACT_REL, TOL_WITH_IMPACT_REL_SCALE, integrate,
                                        motion_phase, omega_of, period_stats, raised_damping, slowest_decay_rate)

pytestmark = pytest.mark.slow

SAMPLES = 64  # comparison points per period


def periodic_state(resp, n_fine: int) -> np.ndarray:
    """[q(0), q'(0)] of a PeriodicResponse."""
    _, q = resp.waveform(n_fine)
    v = resp.velocity_waveform(n_fine)
    return np.concatenate([q[:, 0], v[:, 0]])


def steady(s):
    model = FlipFlowModel(s)
    st = model.run_steady_state()
    B, psi = motion_phase(s, omega_of(s))
    assert st.B == pytest.approx(B, rel=1e-12) and abs(st.psi - psi) < 1e-12
    return model, st


def tolerances(resp, with_impact: bool) -> np.ndarray:
    stats = resp.stats()
    if with_impact:
        return np.array([TOL_WITH_IMPACT_REL_SCALE * max(stats[d].amplitude, abs(stats[d].offset))
                         for d in DOFS])
    return np.array([TOL_AMP_NOIMPACT_REL * stats[d].amplitude for d in DOFS])


def assert_pointwise(q_ivp: np.ndarray, q_ref: np.ndarray, tol: np.ndarray, what: str):
    err = np.max(np.abs(q_ivp - q_ref), axis=1)
    bad = {d: f"{e:.3g} > {t:.3g}" for d, e, t in zip(DOFS, err, tol) if not e <= t}
    assert not bad, f"{what}: {bad}"


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("with_impact", [False, True], ids=["without", "with"])
def test_periodic_start_stays_on_the_harmonic_solution(preset, with_impact):
    s = resolve(preset)
    model, st = steady(s)
    resp = st.with_impact if with_impact else st.without_impact
    period = 2 * math.pi / st.omega
    n_periods = 6
    t = np.arange(n_periods * SAMPLES + 1) * (period / SAMPLES)
    z0 = periodic_state(resp, 2 * max(resp.harmonics.shape[0], 2))
    q = integrate(s, z0, t, with_impact)
    assert_pointwise(q, resp.at(t), tolerances(resp, with_impact), f"{preset} periodic start")


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("with_impact", [False, True], ids=["without", "with"])
def test_from_rest_converges_to_the_harmonic_solution(preset, with_impact):
    s = raised_damping(preset)
    model, st = steady(s)
    resp = st.with_impact if with_impact else st.without_impact
    period = 2 * math.pi / st.omega
    n_periods = math.ceil(16.0 / slowest_decay_rate(s) / period) + 1
    assert n_periods <= 30
    t = np.arange(n_periods * SAMPLES + 1) * (period / SAMPLES)
    q = integrate(s, np.zeros(10), t, with_impact)
    last_t, last_q = t[-SAMPLES:], q[:, -SAMPLES:]
    ref = resp.at(last_t)
    tol = tolerances(resp, with_impact)
    assert_pointwise(last_q, ref, tol, f"{preset} from rest, last period")
    # amplitude, offset, max and min of the integrated last period (same sample grid)
    a, b = period_stats(last_q), period_stats(ref)
    for i, dof in enumerate(DOFS):
        for key in ("amplitude", "offset", "max", "min"):
            assert abs(a[dof][key] - b[dof][key]) <= tol[i], (dof, key)
    if with_impact:  # the impact did act: the offsets are not zero
        assert abs(b["x1"]["offset"]) > 0.5 * b["x1"]["amplitude"]


@pytest.mark.parametrize("preset", PRESETS)
@pytest.mark.parametrize("with_impact", [False, True], ids=["without", "with"])
def test_exact_transient_from_rest(preset, with_impact):
    """core.transient.from_rest (periodic part + decaying homogeneous part, MODEL.md s.6) vs
    solve_ivp from q = q' = 0 over 2 s, pointwise on 64 samples per period."""
    s = resolve(preset)
    model, st = steady(s)
    resp = st.with_impact if with_impact else st.without_impact
    tr = from_rest(SystemMatrices.of(to_si(s)), resp, duration=2.0, samples_per_period=SAMPLES)
    assert tr.t[0] == 0.0 and tr.t[-1] <= 2.0 and tr.q.shape == (5, len(tr.t))
    np.testing.assert_allclose(tr.q[:, 0], 0.0, atol=1e-15)
    q = integrate(s, np.zeros(10), tr.t, with_impact)
    assert_pointwise(q, tr.q, tolerances(resp, with_impact), f"{preset} transient")
    # the transient is visible: early on it is far from the periodic state
    early = np.max(np.abs(tr.q[:, :SAMPLES] - resp.at(tr.t[:SAMPLES])), axis=1)
    assert np.all(early > 10 * tolerances(resp, with_impact))
