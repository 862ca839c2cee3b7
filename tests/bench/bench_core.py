#!/usr/bin/env python
"""Timings of the flipflow core, and the scipy time-integration baseline.

    python tests/bench/bench_core.py            # a small table
    python tests/bench/bench_core.py --json     # the same numbers as JSON

(a) one full solve: FlipFlowModel(default preset).run_solve(), model construction included;
(b) 400-frequency sweeps, 1-30 Hz, with and without the impact (model.run_sweep);
(c) the scipy baseline for the same single case (periodic state with impact at the operating
    speed): solve_ivp (DOP853) of M q'' + C q' + K q = F(t), the impact evaluated directly by
    core.impact.impact_forces at τ = t + ψ/ω at every RHS call (eq 41, force split as the
    scenario says), started at the harmonic periodic state and integrated over several periods;
    the statistics of its last period are compared with (a). Starting from rest instead, the
    preset's lightly damped modes need hundreds of periods to settle: that cost is extrapolated
    from the measured cost per period and reported separately.

Every timing is the median of repeated runs after a warm-up (numba's compilation and caches are
not timed).
"""

from __future__ import annotations

import argparse
import json
import math
import statistics
import sys
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from flipflow.core.impact import impact_forces  # noqa: E402
from flipflow.core.matrices import DOFS  # noqa: E402
from flipflow.core.model import FlipFlowModel  # noqa: E402
from flipflow.core.scenario import resolve  # noqa: E402
from flipflow.core.steady import excitation_vector  # noqa: E402


def median_time(fn, repeat: int) -> tuple[float, object]:
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def full_solve(scenario):
    return FlipFlowModel(scenario).run_solve()


def ivp_periodic(model: FlipFlowModel, n_periods: int, samples: int, rtol: float, atol_q: float):
    """solve_ivp from the harmonic periodic state at t = 0 over n_periods; returns (t, q) of the
    last period on `samples` points and the solver's RHS evaluation count."""
    st = model.run_steady_state()
    m, sm = model.machine, model.matrices
    w = st.omega
    period = 2 * math.pi / w
    Minv = np.linalg.inv(sm.M)
    K, C = sm.K, sm.C
    e = excitation_vector(m) * m.excitation_force(w)
    inputs = st.impact.inputs
    main = 1.0 if m.force_split == "lagrange" else 0.5
    shift = st.psi / w

    def rhs(t, z):
        f = impact_forces(np.array([t + shift]), inputs)
        Fx, Fy, M1 = f.Fx[0], f.Fy[0], f.M1[0]
        F = e * math.sin(w * t) + np.array([main * Fx, main * Fy, 0.5 * Fx, 0.5 * Fy, M1])
        q, v = z[:5], z[5:]
        return np.concatenate([v, Minv @ (F - C @ v - K @ q)])

    H = st.with_impact.harmonics.shape[0]
    _, q0 = st.with_impact.waveform(2 * H)
    v0 = st.with_impact.velocity_waveform(2 * H)
    z0 = np.concatenate([q0[:, 0], v0[:, 0]])
    t_last = (n_periods - 1) * period + np.arange(samples) * (period / samples)
    atol = np.concatenate([np.full(5, atol_q), np.full(5, atol_q * w)])
    sol = solve_ivp(rhs, (0.0, n_periods * period), z0, method="DOP853", t_eval=t_last,
                    rtol=rtol, atol=atol, max_step=period / 64)
    if not sol.success:
        raise RuntimeError(sol.message)
    return t_last, sol.y[:5], sol.nfev


def accuracy(model: FlipFlowModel, t: np.ndarray, q_ivp: np.ndarray) -> dict:
    """Worst |difference| / max(amplitude, |offset|) over the DOFs, for the last-period statistics
    (same sample grid for both) and pointwise."""
    st = model.run_steady_state()
    q_ref = st.with_impact.at(t)
    worst_stat, worst_point = 0.0, 0.0
    for i, _ in enumerate(DOFS):
        a, b = q_ivp[i], q_ref[i]
        scale = max((b.max() - b.min()) / 2, abs(b.mean()))
        for fa, fb in (((a.max() - a.min()) / 2, (b.max() - b.min()) / 2), (a.mean(), b.mean()),
                       (a.max(), b.max()), (a.min(), b.min())):
            worst_stat = max(worst_stat, abs(fa - fb) / scale)
        worst_point = max(worst_point, float(np.max(np.abs(a - b))) / scale)
    return {"stats_rel": worst_stat, "pointwise_rel": worst_point}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    ap.add_argument("--preset", default=None, help="preset name (default: the default preset)")
    ap.add_argument("--repeat", type=int, default=7, help="repeats per timing (median)")
    ap.add_argument("--periods", type=int, default=10, help="periods integrated by solve_ivp")
    ap.add_argument("--rtol", type=float, default=1e-10, help="solve_ivp rtol")
    args = ap.parse_args(argv)

    scenario = resolve(args.preset)
    model = FlipFlowModel(scenario)
    omegas = 2 * math.pi * np.linspace(1.0, 30.0, 400)

    # warm-up: numba compilation / cache load, thread pool, scipy imports
    full_solve(scenario)
    model.run_sweep(omegas[:8])
    model.run_sweep(omegas[:8], with_impact=False)
    ivp_periodic(model, 1, 16, 1e-6, 1e-9)

    t_solve, result = median_time(lambda: full_solve(scenario), args.repeat)
    t_sweep_with, _ = median_time(lambda: FlipFlowModel(scenario).run_sweep(omegas), args.repeat)
    t_sweep_without, _ = median_time(lambda: FlipFlowModel(scenario).run_sweep(omegas, with_impact=False),
                                     args.repeat)
    fast = FlipFlowModel(scenario, n_samples=1024)
    fast.run_sweep(omegas[:8])
    t_sweep_1024, sweep_1024 = median_time(lambda: FlipFlowModel(scenario, n_samples=1024).run_sweep(omegas),
                                           max(3, args.repeat // 2))
    sweep_2048 = model.run_sweep(omegas)
    err_1024 = float(np.max(np.abs(sweep_1024.amplitude_with / sweep_2048.amplitude_with - 1)))
    ivp_repeat = max(1, min(3, args.repeat))
    t_ivp, (t_last, q_last, nfev) = median_time(
        lambda: ivp_periodic(model, args.periods, 256, args.rtol, 1e-13), ivp_repeat)
    acc = accuracy(model, t_last, q_last)

    # from rest the slowest mode must decay below the s.6 tolerance (1e-3): e^-7 ≈ 9e-4
    lam = np.linalg.eigvals(model.matrices.state_matrix())
    sigma = float(np.min(-lam.real))
    period = 2 * math.pi / model.machine.omega
    periods_from_rest = math.ceil(7.0 / sigma / period)
    t_from_rest_est = t_ivp / args.periods * periods_from_rest

    out = {
        "preset": args.preset or "default",
        "speed_rpm": scenario.speed_rpm,
        "n_samples": model.n_samples,
        "repeat": args.repeat,
        "a_full_solve_s": t_solve,
        "b_sweep_400_with_impact_s": t_sweep_with,
        "b_sweep_400_without_impact_s": t_sweep_without,
        "b_sweep_400_with_impact_1024_samples_s": t_sweep_1024,
        "b_sweep_1024_vs_2048_max_relative_difference": err_1024,
        "c_solve_ivp_periodic_start_s": t_ivp,
        "c_solve_ivp_periods": args.periods,
        "c_solve_ivp_rtol": args.rtol,
        "c_solve_ivp_rhs_evaluations": int(nfev),
        "c_over_a": t_ivp / t_solve,
        "c_accuracy_vs_a_stats_rel": acc["stats_rel"],
        "c_accuracy_vs_a_pointwise_rel": acc["pointwise_rel"],
        "from_rest_periods_to_settle": periods_from_rest,
        "from_rest_solve_ivp_estimate_s": t_from_rest_est,
        "from_rest_estimate_over_a": t_from_rest_est / t_solve,
        "x1_amplitude_with_impact_mm": result.with_impact["x1"].amplitude * 1e3,
    }
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    rows = [
        ("(a) full solve (construction + run_solve)", f"{t_solve * 1e3:10.2f} ms"),
        ("(b) sweep 400 freqs 1-30 Hz, with impact", f"{t_sweep_with * 1e3:10.2f} ms"),
        ("(b) sweep 400 freqs 1-30 Hz, without impact", f"{t_sweep_without * 1e3:10.2f} ms"),
        ("(b) sweep 400 freqs, with impact, 1024 samples/period", f"{t_sweep_1024 * 1e3:10.2f} ms"),
        ("    1024 vs 2048 samples, max relative difference", f"{err_1024:10.2e}"),
        (f"(c) solve_ivp DOP853, {args.periods} periods from periodic start", f"{t_ivp * 1e3:10.2f} ms"),
        ("    RHS evaluations", f"{nfev:10d}"),
        ("    ratio (c)/(a)", f"{t_ivp / t_solve:10.1f} x"),
        ("    accuracy (c) vs (a), last-period stats", f"{acc['stats_rel']:10.2e} of max(amp,|off|)"),
        ("    accuracy (c) vs (a), pointwise", f"{acc['pointwise_rel']:10.2e} of max(amp,|off|)"),
        (f"(c') from rest: {periods_from_rest} periods to settle (estimate)",
         f"{t_from_rest_est:10.2f} s  = {t_from_rest_est / t_solve:.0f} x (a)"),
    ]
    width = max(len(r[0]) for r in rows)
    print(f"flipflow core benchmark — preset {out['preset']}, {scenario.speed_rpm:g} rpm, "
          f"median of {args.repeat} (solve_ivp: {ivp_repeat})")
    for name, val in rows:
        print(f"  {name:<{width}}  {val}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
