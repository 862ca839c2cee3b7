"""Independent re-implementations of MODEL.md used by the core physics tests.

Nothing here calls the core's matrices, harmonic solver or arc quadrature: the
matrices are rebuilt from the scenario fields (eqs 15-17, MODEL.md s.1), the
no-impact response is a plain complex solve, the arc integral (eqs 35-38) is
scipy.integrate.quad in α, and time integration uses scipy's solve_ivp. The
only core pieces used are the `Scenario` schema and, for the time integrators,
the impact kernel `core.impact.impact_forces` evaluated at one launch time τ
(itself cross-checked against quad in test_core_impact.py).
"""

from __future__ import annotations

import json
import math
from decimal import Decimal
from pathlib import Path

import numpy as np
from scipy.integrate import quad, solve_ivp

from flipflow.core.impact import ImpactInputs, impact_forces
from flipflow.core.scenario import Scenario, resolve

G = 9.81  # MODEL.md s.0 item 1
DOFS = ("x1", "y1", "x2", "y2", "phi")
PRESETS = ("paper-calibrated", "paper-printed")
REFERENCE_PATH = Path(__file__).parent.parent / "data" / "reference-cases.json"

# Accuracy table of MODEL.md s.6
TOL_NATURAL_FREQ_REL = 1e-6
TOL_AMP_NOIMPACT_REL = 1e-4
TOL_WITH_IMPACT_REL_SCALE = 1e-3  # × max(amplitude, |offset|) of that DOF
TOL_AMP_CHANGE_ABS = 1e-3
TOL_F_OVER_P_ABS = 1e-3
TOL_FORCE_EXTREMA_REL_P = 1e-3  # × P (moments × P·1 m)

# schema-valid overrides of the default preset that the arc quadrature refuses (core.impact.QuadratureTooLarge):
# at 314 rad/s the flight phase ω·t2 spans more than 200 panels of 300 rad; resolved below about 40 Hz
REFUSED_BY_QUADRATURE = {"speed_rpm": 3000, "m0e_kg_m": 1e4, "panel_accel_g": 100, "panel_work_time_s": 0.1,
                         "arc_angle_deg": 85}


def reference() -> dict:
    """tests/data/reference-cases.json (units: mm for x/y, rad for φ, N, N·m, Hz)."""
    return json.loads(REFERENCE_PATH.read_text(encoding="utf-8"))


def reference_unit(dof: str) -> float:
    """Factor from SI to the reference file's unit of a DOF (mm for x/y, rad for φ)."""
    return 1.0 if dof == "phi" else 1e3


def omega_of(s: Scenario) -> float:
    return s.speed_rpm * 2 * math.pi / 60


# ---------------------------------------------------------------- matrices (eqs 15-17)


def frame_masses(s: Scenario) -> tuple[float, float]:
    """(m1, m2) with m_p = η·m placed per MODEL.md s.1 (`mass_placement`)."""
    mp = s.binding_coefficient * s.material_mass_kg
    add_main = {"floating": 0.0, "split": 0.5 * mp, "main": mp, "none": 0.0}[s.mass_placement]
    add_float = {"floating": mp, "split": 0.5 * mp, "main": 0.0, "none": 0.0}[s.mass_placement]
    return s.m1_kg + add_main, s.m2_kg + add_float


def matrices(s: Scenario) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """M, K, C of eqs 15-17, built from the scenario fields."""
    m1, m2 = frame_masses(s)
    M = np.zeros((5, 5))
    M[0, 0] = M[1, 1] = m1 + m2
    M[0, 2] = M[2, 0] = M[1, 3] = M[3, 1] = M[2, 2] = M[3, 3] = m2
    M[4, 4] = s.J1_kg_m2
    l2sq = s.l2_m ** 2
    K = np.diag([s.k1x_N_per_m, s.k1y_N_per_m, s.k2x_N_per_m + s.k3x_N_per_m, s.k2y_N_per_m,
                 s.k1y_N_per_m * l2sq])
    C = np.diag([s.c1x_N_s_per_m, s.c1y_N_s_per_m, s.c2x_N_s_per_m + s.c3x_N_s_per_m,
                 s.c2y_N_s_per_m, s.c1y_N_s_per_m * l2sq])
    return M, K, C


def excitation_direction(s: Scenario) -> np.ndarray:
    """[cos β, sin β, 0, 0, -l1] (MODEL.md s.2)."""
    b = math.radians(s.beta_deg)
    return np.array([math.cos(b), math.sin(b), 0.0, 0.0, -s.l1_m])


def excitation_force(s: Scenario, omega: float) -> float:
    """P = m0e·ω² (unbalance) or fixed at the operating speed (constant_force)."""
    w = omega if s.excitation == "unbalance" else omega_of(s)
    return s.m0e_kg_m * w * w


def no_impact_phasor(s: Scenario, omega: float) -> np.ndarray:
    """X of MODEL.md s.0 item 3 (q = Im(X e^{iωt})) for P·sin ωt, by a plain complex solve."""
    M, K, C = matrices(s)
    return np.linalg.solve(K - omega**2 * M + 1j * omega * C,
                           excitation_force(s, omega) * excitation_direction(s).astype(complex))


def motion_phase(s: Scenario, omega: float) -> tuple[float, float]:
    """B = |S|, ψ = arg S, S = (X_x1 + X_x2) cos β + (X_y1 + X_y2) sin β (MODEL.md s.0 item 3)."""
    X = no_impact_phasor(s, omega)
    b = math.radians(s.beta_deg)
    S = (X[0] + X[2]) * math.cos(b) + (X[1] + X[3]) * math.sin(b)
    return float(abs(S)), float(np.angle(S))


# ---------------------------------------------------------------- impact inputs (MODEL.md s.3, s.5)


def panel_at(s: Scenario, omega: float) -> tuple[float, float]:
    """T and t1 at ω (MODEL.md s.5, `panel_scaling`)."""
    T0, t10 = s.panel_accel_g * G, s.panel_work_time_s
    if s.panel_scaling == "constant":
        return T0, t10
    r = omega / omega_of(s)
    return T0 * r * r, t10 / r


def impact_inputs(s: Scenario, omega: float, B: float) -> ImpactInputs:
    """The kernel's inputs built from the scenario fields (not through core.si)."""
    T, t1 = panel_at(s, omega)
    rad = math.radians
    return ImpactInputs(omega=omega, B=B, T=T, t1=t1, beta=rad(s.beta_deg), gamma=rad(s.gamma_deg),
                        delta=rad(s.arc_angle_deg), R=s.arc_radius_m, R1=s.centroid_radius_m,
                        sigma1=rad(s.centroid_angle_deg),
                        m3=s.binding_coefficient * s.material_mass_kg,
                        impact_duration=s.impact_duration_s, g=G)


# ---------------------------------------------------------------- eqs 20-40 by scipy quad


def _v3_quad(tau: float, omega: float, T: float, t1: float) -> float:
    """Eq 25 as MODEL.md s.0 item 5: ∫_τ^{τ+t1} T·max(cos ωτ', 0) dτ', by quad with the kinks as points."""
    k0 = math.ceil((omega * tau - 0.5 * math.pi) / math.pi)
    kinks = []
    k = k0
    while (0.5 * math.pi + k * math.pi) / omega < tau + t1:
        kinks.append((0.5 * math.pi + k * math.pi) / omega)
        k += 1
    edges = [tau] + kinks + [tau + t1]
    total = 0.0
    for a, b in zip(edges[:-1], edges[1:]):
        if b > a:
            total += quad(lambda x: max(math.cos(omega * x), 0.0), a, b, epsabs=0, epsrel=1e-13, limit=200)[0]
    return T * total


def launch_state(tau: float, p: ImpactInputs) -> dict:
    """v2 (eq 20), v3 (eq 25), v_x0, v_y0, v0, θ (eqs 21, 22, 26 with atan2), flying interval."""
    v2 = p.B * p.omega * math.cos(p.omega * tau)
    v3 = _v3_quad(tau, p.omega, p.T, p.t1)
    vx0 = v2 * math.cos(p.beta) + v3 * math.sin(p.gamma)
    vy0 = v2 * math.sin(p.beta) + v3 * math.cos(p.gamma)
    theta = math.atan2(vy0, vx0)
    lo, hi = max(0.0, -theta), min(p.delta, math.pi - theta)
    return dict(v2=v2, v3=v3, vx0=vx0, vy0=vy0, v0=math.hypot(vx0, vy0), theta=theta, lo=lo, hi=hi)


def arc_integrals_quad(tau: float, p: ImpactInputs) -> dict:
    """F_x1, F_y1, M_x1, M_y1 (eqs 35-38, MODEL.md s.3), M1 (eq 40), F_x, F_y (eq 39 as MODEL.md
    reads it), by scipy quad in α over the flying interval. The interval is cut where the phase
    ω·t2 has advanced by π/2 so that quad never has to find the oscillation itself."""
    st = launch_state(tau, p)
    out = dict(st)
    zero = dict(Fx1=0.0, Fy1=0.0, Mx1=0.0, My1=0.0)
    if st["hi"] <= st["lo"] or st["v0"] == 0.0:
        out.update(zero)
    else:
        v0, th, w, Bw, g = st["v0"], st["theta"], p.omega, p.B * p.omega, p.g
        ct, sth = math.cos(th), math.sin(th)
        yc, xc = p.R1 * math.cos(p.sigma1), p.R1 * math.sin(p.sigma1)

        def t2(a):
            return 2 * v0 * math.sin(a + th) / (g * math.cos(a))  # eq 28 (MODEL.md s.3)

        def dv(a):
            cp = math.cos(w * (tau + t2(a)))
            return v0 * ct - Bw * ct * cp, v0 * sth - g * t2(a) - Bw * sth * cp  # eq 32

        integrands = {
            "Fx1": lambda a: dv(a)[0],
            "Fy1": lambda a: dv(a)[1],
            "Mx1": lambda a: dv(a)[0] * (p.R * math.cos(a) - yc),
            "My1": lambda a: dv(a)[1] * (xc - p.R * math.sin(a)),
        }
        # cut points: the phase ω t2 is monotone in α (t2 ∝ sin θ + cos θ tan α)
        phase_lo, phase_hi = w * t2(st["lo"]), w * t2(st["hi"])
        n = max(1, int(math.ceil(abs(phase_hi - phase_lo) / (0.5 * math.pi))))
        u_lo, u_hi = math.tan(st["lo"]), math.tan(st["hi"])
        cuts = np.arctan(np.linspace(u_lo, u_hi, n + 1))
        cuts[0], cuts[-1] = st["lo"], st["hi"]
        coef = p.m3 / (p.delta * p.impact_duration)
        # absolute floor far below the 1e-9 the tests ask for: velocity scale × arc length (× lever)
        v_scale = (v0 + Bw + g * max(abs(t2(st["lo"])), abs(t2(st["hi"])))) * (st["hi"] - st["lo"])
        for name, f in integrands.items():
            floor = 1e-15 * v_scale * (1.0 if name.startswith("F") else p.R + p.R1)
            total = 0.0
            for a, b in zip(cuts[:-1], cuts[1:]):
                total += quad(f, a, b, epsabs=floor / n, epsrel=1e-12, limit=200)[0]
            out[name] = coef * total
    cg, sg = math.cos(p.gamma), math.sin(p.gamma)
    out["M1"] = out["Mx1"] + out["My1"]
    out["Fx"] = out["Fx1"] * cg - out["Fy1"] * sg
    out["Fy"] = out["Fx1"] * sg + out["Fy1"] * cg
    return out


# ---------------------------------------------------------------- time integration (eq 41)


def generalized_force(s: Scenario, omega: float, B: float, psi: float, with_impact: bool):
    """t -> F(t) of eq 41 with the impact evaluated directly by the kernel at τ = t + ψ/ω
    (MODEL.md s.0 item 4). Force split `paper`: [P cosβ s + Fx/2, P sinβ s + Fy/2, Fx/2, Fy/2,
    -P l1 s + M1] (or `lagrange`: Fx, Fy on rows 1-2)."""
    e = excitation_direction(s)
    P = excitation_force(s, omega)
    inputs = impact_inputs(s, omega, B)
    main = 1.0 if s.force_split == "lagrange" else 0.5
    has_impact = with_impact and inputs.m3 > 0

    def F(t: float) -> np.ndarray:
        f = P * math.sin(omega * t) * e
        if has_impact:
            fi = impact_forces(np.array([t + psi / omega]), inputs)
            f = f + np.array([main * fi.Fx[0], main * fi.Fy[0], 0.5 * fi.Fx[0], 0.5 * fi.Fy[0], fi.M1[0]])
        return f

    return F


def integrate(s: Scenario, z0: np.ndarray, t_eval: np.ndarray, with_impact: bool,
              omega: float | None = None, B_psi: tuple[float, float] | None = None,
              rtol: float = 1e-10, atol_q: float = 1e-13, steps_per_period: int = 64):
    """solve_ivp (DOP853) of M q'' + C q' + K q = F(t) from z0 = [q0, q0'] at t = 0."""
    omega = omega_of(s) if omega is None else omega
    B, psi = motion_phase(s, omega) if B_psi is None else B_psi
    M, K, C = matrices(s)
    Minv = np.linalg.inv(M)
    F = generalized_force(s, omega, B, psi, with_impact)

    def rhs(t, z):
        q, v = z[:5], z[5:]
        return np.concatenate([v, Minv @ (F(t) - C @ v - K @ q)])

    period = 2 * math.pi / omega
    atol = np.concatenate([np.full(5, atol_q), np.full(5, atol_q * omega)])
    sol = solve_ivp(rhs, (0.0, float(t_eval[-1])), z0, method="DOP853", t_eval=t_eval,
                    rtol=rtol, atol=atol, max_step=period / steps_per_period)
    assert sol.success, sol.message
    return sol.y[:5]


def raised_damping(preset: str) -> Scenario:
    """A preset with damping raised so that every transient decays by e^-16 within ~1.6 s
    (slowest pole ≈ -10 /s); both the harmonic solver and solve_ivp solve this same scenario."""
    return resolve(preset, {"c1x_N_s_per_m": 6e5, "c1y_N_s_per_m": 6e5, "c2x_N_s_per_m": 1.5e5,
                            "c3x_N_s_per_m": 1.5e5, "c2y_N_s_per_m": 1.5e6})


def slowest_decay_rate(s: Scenario) -> float:
    """min(-Re λ) of the damped system, from our own state matrix."""
    M, K, C = matrices(s)
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((5, 5)), np.eye(5)], [-Minv @ K, -Minv @ C]])
    return float(np.min(-np.linalg.eigvals(A).real))


# ---------------------------------------------------------------- assertions


def assert_printed(value: float, printed: str, what: str = "") -> None:
    """`value` rounds to the printed figure: |value - printed| <= half a unit of its last digit."""
    text = printed.replace(" ", "").replace("\u2212", "-")
    d = Decimal(text)
    half_unit = 0.5 * 10.0 ** d.as_tuple().exponent
    assert abs(value - float(d)) <= half_unit * (1 + 1e-9), \
        f"{what}: {value!r} does not round to the printed {printed} (±{half_unit:g})"


def with_impact_scale(stats: dict, dof: str) -> float:
    """max(amplitude, |offset|) of a DOF (MODEL.md s.6 tolerance scale)."""
    return max(stats[dof]["amplitude"], abs(stats[dof]["offset"]))


def period_stats(q: np.ndarray) -> dict:
    """amplitude = (max - min)/2, offset = mean, max, min of one sampled period per DOF (s.0 item 9)."""
    return {dof: {"amplitude": float((q[i].max() - q[i].min()) / 2), "offset": float(q[i].mean()),
                  "max": float(q[i].max()), "min": float(q[i].min())} for i, dof in enumerate(DOFS)}
