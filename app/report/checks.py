"""Independent physics checks computed live for the report.

Each check re-derives a result another way and compares it with flipflow's: the harmonic steady
state against solve_ivp (DOP853), 2048 against 4096 time samples, the arc integrals against scipy
quad, the natural frequencies against scipy eigh, MODEL.md's worked sample and the printed
rubber-spring figures. A check is {group, name, labels, flipflow, reference, difference, tolerance,
unit, passed, detail}.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import scipy.linalg
from scipy.integrate import quad, solve_ivp

from flipflow.core.impact import ImpactInputs, impact_forces
from flipflow.core.matrices import DOFS
from flipflow.core.presentation import dof_unit
from flipflow.core.model import FlipFlowModel
from flipflow.core.scenario import Scenario, default_preset_name
from flipflow.core.springs import rubber_spring
from flipflow.core.steady import PeriodicResponse, excitation_vector, generalized_impact_force

from .reproduction import half_unit_of_last_digit
from .preset_runs import SPRING_A_M, SPRING_B_M, SPRING_H_M, SPRING_SHORE_HS, TWO_PI, PresetRun, dof_scale, springs_eg

def _check(group: str, name: str, labels: list[str], flipflow: list[float], reference: list[float],
           tolerance: list[float] | float, unit: str, detail: str = "",
           difference: list[float] | None = None) -> dict[str, Any]:
    diff = difference if difference is not None else [a - b for a, b in zip(flipflow, reference)]
    tols = tolerance if isinstance(tolerance, list) else [tolerance] * len(diff)
    passed = all(abs(d) <= t for d, t in zip(diff, tols))
    return {"group": group, "name": name, "labels": labels, "flipflow": [float(x) for x in flipflow],
            "reference": [float(x) for x in reference], "difference": [float(x) for x in diff],
            "tolerance": [float(t) for t in tols], "unit": unit, "passed": bool(passed), "detail": detail}


def _matrices_from_fields(s: Scenario) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """M, K, C of eqs 15-17 rebuilt from the scenario fields (mass placement per MODEL.md s.1)."""
    mp = s.binding_coefficient * s.material_mass_kg
    add_main, add_float = {"floating": (0.0, mp), "split": (mp / 2, mp / 2), "main": (mp, 0.0),
                           "none": (0.0, 0.0)}[s.mass_placement]
    m1, m2 = s.m1_kg + add_main, s.m2_kg + add_float
    M = np.zeros((5, 5))
    M[0, 0] = M[1, 1] = m1 + m2
    M[0, 2] = M[2, 0] = M[1, 3] = M[3, 1] = M[2, 2] = M[3, 3] = m2
    M[4, 4] = s.J1_kg_m2
    K = np.diag([s.k1x_N_per_m, s.k1y_N_per_m, s.k2x_N_per_m + s.k3x_N_per_m, s.k2y_N_per_m,
                 s.k1y_N_per_m * s.l2_m ** 2])
    C = np.diag([s.c1x_N_s_per_m, s.c1y_N_s_per_m, s.c2x_N_s_per_m + s.c3x_N_s_per_m, s.c2y_N_s_per_m,
                 s.c1y_N_s_per_m * s.l2_m ** 2])
    return M, K, C


def check_natural_frequencies(run: PresetRun) -> dict[str, Any]:
    M, K, _ = _matrices_from_fields(run.scenario)
    ref = np.sqrt(np.clip(scipy.linalg.eigh(K, M, eigvals_only=True), 0, None)) / TWO_PI
    ours = run.solve.modal.natural_frequencies_rad_s / TWO_PI
    return _check("natural frequencies", f"natural frequencies vs scipy.linalg.eigh(K, M), {run.name}",
                  [f"f{i + 1}" for i in range(5)], list(ours), list(ref), [1e-6 * f for f in ref], "Hz",
                  "K, M rebuilt from the scenario fields (eqs 15-16); tolerance 1e-6 relative (MODEL.md s.6)")


def _ivp_period_stats(model: FlipFlowModel, response: PeriodicResponse, psi: float | None,
                      inputs: ImpactInputs | None, periods: int = 3, samples: int = 2048) -> np.ndarray:
    """Integrate M q'' + C q' + K q = F(t) with DOP853 from the periodic state at t = 0 over
    `periods` periods; (amplitude, offset) per DOF over the last period, shape (5, 2)."""
    m = model.machine
    M, K, C = _matrices_from_fields(model.scenario)
    Minv = np.linalg.inv(M)
    omega = response.omega
    P = m.excitation_force(omega)
    e = excitation_vector(m)

    def force(t: float) -> np.ndarray:
        f = P * math.sin(omega * t) * e
        if inputs is not None:
            fi = impact_forces(np.array([t + psi / omega]), inputs)  # τ = t + ψ/ω (MODEL.md s.0 item 4)
            f = f + generalized_impact_force(fi, m.force_split)[:, 0]
        return f

    def rhs(t: float, z: np.ndarray) -> np.ndarray:
        return np.concatenate([z[5:], Minv @ (force(t) - C @ z[5:] - K @ z[:5])])

    z0 = np.concatenate([response.at(np.zeros(1))[:, 0], response.derivative().at(np.zeros(1))[:, 0]])
    period = TWO_PI / omega
    t_eval = (periods - 1) * period + np.arange(samples) * period / samples
    scale = np.maximum(np.abs(z0), 1e-6)
    sol = solve_ivp(rhs, (0.0, periods * period), z0, method="DOP853", t_eval=t_eval, rtol=1e-10,
                    atol=1e-10 * np.concatenate([scale[:5], scale[5:]]), max_step=period / 64)
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    q = sol.y[:5]
    return np.stack([(q.max(axis=1) - q.min(axis=1)) / 2, q.mean(axis=1)], axis=1)


def check_ivp(run: PresetRun) -> list[dict[str, Any]]:
    """Harmonic steady states vs solve_ivp (DOP853) started on them, with and without impact."""
    st = run.solve.steady
    out = []
    cases = (("with impact", st.with_impact, run.solve.with_impact, st.psi, st.impact.inputs),
             ("without impact", st.without_impact, run.solve.without_impact, None, None))
    for case, response, stats, psi, inputs in cases:
        ref = _ivp_period_stats(run.model, response, psi, inputs)
        for i, dof in enumerate(DOFS):
            s = stats[dof]
            scale = dof_scale(dof)
            unit = dof_unit(dof)
            if case == "with impact":
                tol = 1e-3 * max(s.amplitude, abs(s.offset))  # MODEL.md s.6
                rule = "1e-3 × max(amplitude, |offset|) (MODEL.md s.6)"
            else:
                tol = 1e-4 * s.amplitude
                rule = "1e-4 × amplitude (MODEL.md s.6)"
            out.append(_check(
                "steady state vs solve_ivp", f"harmonic steady state vs solve_ivp DOP853, {case}, {dof}",
                ["amplitude", "offset"], [s.amplitude * scale, s.offset * scale],
                [ref[i, 0] * scale, ref[i, 1] * scale], tol * scale, unit,
                f"{run.name}: integrated from the harmonic periodic state at t = 0 over 3 periods "
                f"(rtol 1e-10), last period compared; tolerance {rule}"))
    return out


def check_sample_convergence(run: PresetRun) -> list[dict[str, Any]]:
    """The reported figures with 4096 time samples per period against the default 2048."""
    fine = FlipFlowModel(run.scenario, n_samples=4096).run_solve()
    coarse = run.solve
    rows = []
    # DOF statistics with impact, normalized by max(amplitude, |offset|) of the DOF (MODEL.md s.6)
    worst, worst_name, vals = -1.0, "", (0.0, 0.0)
    for dof in DOFS:
        c, f = coarse.with_impact[dof], fine.with_impact[dof]
        scale = max(f.amplitude, abs(f.offset))
        for k in ("amplitude", "offset", "max", "min"):
            d = abs(getattr(c, k) - getattr(f, k)) / scale
            if d > worst:
                worst, worst_name, vals = d, f"{dof} {k}", (getattr(c, k) / scale, getattr(f, k) / scale)
    rows.append(_check("convergence", "time samples 2048 vs 4096: with-impact amplitude/offset/max/min",
                       [worst_name + " / max(amp, |off|)"], [vals[0]], [vals[1]], 1e-3, "-",
                       f"{run.name}: largest change over all DOFs and statistics, relative to "
                       f"max(amplitude, |offset|); tolerance 1e-3 (MODEL.md s.6)"))
    worst, worst_name, vals = -1.0, "", (0.0, 0.0)
    for dof in DOFS:
        c, f = coarse.amplitude_change[dof], fine.amplitude_change[dof]
        if c is None or f is None:
            continue
        if abs(c - f) > worst:
            worst, worst_name, vals = abs(c - f), f"{dof} amplitude change", (c, f)
    rows.append(_check("convergence", "time samples 2048 vs 4096: amplitude changes with impact",
                       [worst_name], [vals[0]], [vals[1]], 1e-3, "-",
                       f"{run.name}: largest change (amp_with/amp_without - 1); tolerance 1e-3 absolute"))
    rows.append(_check("convergence", "time samples 2048 vs 4096: max|F_x|/P, max|F_y|/P",
                       ["max|F_x|/P", "max|F_y|/P"],
                       [coarse.impact.Fx_max_over_P, coarse.impact.Fy_max_over_P],
                       [fine.impact.Fx_max_over_P, fine.impact.Fy_max_over_P], 1e-3, "-",
                       f"{run.name}: tolerance 1e-3 absolute (MODEL.md s.6)"))
    return rows


def _quad_pos_cos(omega: float, a: float, b: float) -> float:
    """∫_a^b max(cos ωt, 0) dt by quad, split at the kinks."""
    kinks = []
    k = math.ceil((omega * a - 0.5 * math.pi) / math.pi)
    while (0.5 * math.pi + k * math.pi) / omega < b:
        kinks.append((0.5 * math.pi + k * math.pi) / omega)
        k += 1
    edges = [a] + kinks + [b]
    return sum(quad(lambda t: max(math.cos(omega * t), 0.0), lo, hi, epsabs=0, epsrel=1e-13, limit=200)[0]
               for lo, hi in zip(edges[:-1], edges[1:]) if hi > lo)


def arc_integrals_by_quad(tau: float, p: ImpactInputs) -> dict[str, float]:
    """F_x1, F_y1, M_x1, M_y1, M1, F_x, F_y at one launch time, eqs 20-40 as MODEL.md s.3 reads them,
    with scipy.integrate.quad in α over the flying interval, cut every π/2 of phase ω·t2."""
    g, w, Bw = p.g, p.omega, p.B * p.omega
    v2 = Bw * math.cos(w * tau)
    v3 = p.T * _quad_pos_cos(w, tau, tau + p.t1)
    vx0 = v2 * math.cos(p.beta) + v3 * math.sin(p.gamma)
    vy0 = v2 * math.sin(p.beta) + v3 * math.cos(p.gamma)
    v0, th = math.hypot(vx0, vy0), math.atan2(vy0, vx0)
    lo, hi = max(0.0, -th), min(p.delta, math.pi - th)
    out = {"Fx1": 0.0, "Fy1": 0.0, "Mx1": 0.0, "My1": 0.0}
    if hi > lo and v0 > 0:
        ct, st = math.cos(th), math.sin(th)
        yc, xc = p.R1 * math.cos(p.sigma1), p.R1 * math.sin(p.sigma1)

        def t2(a: float) -> float:
            return 2 * v0 * math.sin(a + th) / (g * math.cos(a))

        def dv(a: float) -> tuple[float, float]:
            cp = math.cos(w * (tau + t2(a)))
            return v0 * ct - Bw * ct * cp, v0 * st - g * t2(a) - Bw * st * cp

        f = {"Fx1": lambda a: dv(a)[0], "Fy1": lambda a: dv(a)[1],
             "Mx1": lambda a: dv(a)[0] * (p.R * math.cos(a) - yc),
             "My1": lambda a: dv(a)[1] * (xc - p.R * math.sin(a))}
        n = max(1, math.ceil(abs(w * (t2(hi) - t2(lo))) / (0.5 * math.pi)))
        cuts = np.arctan(np.linspace(math.tan(lo), math.tan(hi), n + 1))
        cuts[0], cuts[-1] = lo, hi
        coef = p.m3 / (p.delta * p.impact_duration)
        for key, fn in f.items():
            out[key] = coef * sum(quad(fn, a, b, epsabs=0, epsrel=1e-12, limit=200)[0]
                                  for a, b in zip(cuts[:-1], cuts[1:]))
    cg, sg = math.cos(p.gamma), math.sin(p.gamma)
    out["M1"] = out["Mx1"] + out["My1"]
    out["Fx"] = out["Fx1"] * cg - out["Fy1"] * sg
    out["Fy"] = out["Fx1"] * sg + out["Fy1"] * cg
    return out


QUAD_REL_TOL = 1e-9


def check_arc_quadrature(run: PresetRun) -> list[dict[str, Any]]:
    """core.impact.impact_forces against scipy quad at a few launch times τ."""
    st = run.solve.steady
    p = st.impact.inputs
    # MODEL.md's two sample launch times, four spread over the flying part of the period, one at rest
    flying = np.flatnonzero(st.impact.forces.flying_fraction > 0)
    resting = np.flatnonzero(st.impact.forces.flying_fraction == 0)
    picks = list(flying[np.linspace(0, len(flying) - 1, 4).astype(int)]) if len(flying) else []
    picks += list(resting[len(resting) // 2: len(resting) // 2 + 1])
    taus = [0.0, 0.004] + [float(st.impact.tau[i]) for i in picks]
    rows = []
    for tau in taus:
        ref = arc_integrals_by_quad(tau, p)
        f = impact_forces(np.array([tau]), p)
        ours = [f.Fx1[0], f.Fy1[0], f.Mx1[0], f.My1[0]]
        refs = [ref["Fx1"], ref["Fy1"], ref["Mx1"], ref["My1"]]
        fscale = max(abs(ref["Fx1"]), abs(ref["Fy1"]), 1e-6 * st.P)
        mscale = max(abs(ref["Mx1"]), abs(ref["My1"]), 1e-6 * st.P)
        rows.append(_check("arc quadrature", f"impact_forces vs scipy quad at τ = {tau:.6f} s",
                           ["F_x1 [N]", "F_y1 [N]", "M_x1 [N·m]", "M_y1 [N·m]"], ours, refs,
                           [QUAD_REL_TOL * fscale] * 2 + [QUAD_REL_TOL * mscale] * 2, "N, N·m",
                           f"{run.name}: eqs 20-38 integrated in α by quad (epsrel 1e-12, cut every π/2 of "
                           f"ω·t2); tolerance {QUAD_REL_TOL:g} × the largest component"))
    return rows


# MODEL.md s.0: the worked sample (paper-calibrated, 813 rpm)
WORKED_SAMPLE = (
    (0.0, {"Fx": "331015", "Fy": "-420642", "M1": "-418466"}),
    (0.004, {"Fx": "308701", "Fy": "-413060", "M1": "-434496"}),
)


def check_worked_sample(run: PresetRun) -> list[dict[str, Any]]:
    p = run.solve.steady.impact.inputs
    rows = []
    for tau, printed in WORKED_SAMPLE:
        f = impact_forces(np.array([tau]), p)
        ours = [f.Fx[0], f.Fy[0], f.M1[0]]
        refs = [float(printed[k]) for k in ("Fx", "Fy", "M1")]
        rows.append(_check("worked sample", f"MODEL.md s.0 worked sample at τ = {tau:g} s",
                           ["F_x [N]", "F_y [N]", "M1 [N·m]"], ours, refs,
                           [half_unit_of_last_digit(printed[k]) + 1e-6 * abs(float(printed[k]))
                            for k in ("Fx", "Fy", "M1")], "N, N·m",
                           f"{run.name}: the printed values of MODEL.md s.0 (6 digits; tolerance half a unit "
                           f"of the last digit plus 1e-6 relative for the rounded B and ψ)"))
    return rows


# MODEL.md s.7: the rubber-spring values it prints
SPRING_PRINTED = {"kx_EG": "285.36", "ky_EG": "2331.5", "ratio_EG": "8.170",
                  "E_shore": "1.823", "G_shore": "0.6077", "kx_shore": "289.0", "ky_shore": "2361.2"}


def check_springs() -> list[dict[str, Any]]:
    eg = springs_eg()
    sh = rubber_spring(SPRING_A_M, SPRING_B_M, SPRING_H_M, hardness_hs=SPRING_SHORE_HS)
    P = SPRING_PRINTED
    rows = [
        _check("rubber springs", "eqs 3-9 from E = 1.8, G = 0.6 MPa vs MODEL.md s.7",
               ["K_x [kN/m]", "K_y [kN/m]", "K_y/K_x"], [eg.kx_one / 1e3, eg.ky_one / 1e3, eg.ratio],
               [float(P["kx_EG"]), float(P["ky_EG"]), float(P["ratio_EG"])],
               [half_unit_of_last_digit(P[k]) for k in ("kx_EG", "ky_EG", "ratio_EG")], "kN/m, -",
               "a = 240, b = 80, h = 40 mm; must round to the printed digits"),
        _check("rubber springs", "eqs 1-2 at 50 HS vs MODEL.md s.7", ["E [MPa]", "G [MPa]"],
               [sh.E / 1e6, sh.G / 1e6], [float(P["E_shore"]), float(P["G_shore"])],
               [half_unit_of_last_digit(P[k]) for k in ("E_shore", "G_shore")], "MPa",
               "E = 3.57·e^{0.033·HS}, G = 1.19·e^{0.033·HS} kgf/cm²; must round to the printed digits"),
        _check("rubber springs", "eqs 1-9 from Shore 50 vs MODEL.md s.7", ["K_x [kN/m]", "K_y [kN/m]"],
               [sh.kx_one / 1e3, sh.ky_one / 1e3], [float(P["kx_shore"]), float(P["ky_shore"])],
               [half_unit_of_last_digit(P[k]) for k in ("kx_shore", "ky_shore")], "kN/m",
               "a = 240, b = 80, h = 40 mm; must round to the printed digits"),
    ]
    return rows


def live_checks(runs: dict[str, PresetRun]) -> list[dict[str, Any]]:
    default = runs[default_preset_name()]
    rows: list[dict[str, Any]] = []
    rows += check_ivp(default)
    rows += check_sample_convergence(default)
    rows += check_arc_quadrature(default)
    rows += check_worked_sample(default)
    rows += [check_natural_frequencies(r) for r in runs.values()]
    rows += check_springs()
    return rows
