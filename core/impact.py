"""Material motion and the material impact force and moment (sections 3.1-3.3, eqs 19-40).

The impact formulas are evaluated at the launch time τ = t + ψ/ω (MODEL.md
section 0, items 3-4). Per τ the arc integral of eqs 37-38 runs over the
flying interval α ∈ [0, δ] ∩ (-θ, π - θ), whose ends move with τ. With
u = tan α the flight time of eq 28 is linear in u,

    t2 = c·(sin θ + cos θ·u),   c = 2·v0/g,

so the oscillating factor cos ω(τ + t2) has a constant rate in u. The kernel
integrates in u with Gauss-Legendre rules whose size follows the phase change
of ω·t2 and the poles of 1/(1+u²) at ±i, so the resolution adapts to ω·t2
however many periods it spans.

The kernel is compiled with numba: the arc quadrature runs for every one of
the 2048 launch times of every frequency of a sweep, which plain numpy cannot
do at slider speed. numba caches the machine code in __pycache__ beside this
file, keyed by the file's path and time stamp but storing the module's import
name (flipflow.core.impact): a rename of the package must also change this file,
so that old caches are rebuilt instead of importing a name that is gone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numba
import numpy as np

from .si import G_M_S2, Machine

MAX_NODES_PER_PANEL = 256
GL_SIZES = np.array(list(range(2, 33, 2)) + list(range(40, 129, 8)) + list(range(144, 257, 16)))
MAX_PANELS_PER_LAUNCH = 200  # beyond this the arc integral is refused as unresolvable
QUADRATURE_DIGITS = 11.0  # target: relative error about 10^-11 per panel


def _gauss_legendre_tables() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nodes and weights of every size in GL_SIZES, padded, and a lookup n -> table row."""
    nodes = np.zeros((len(GL_SIZES), MAX_NODES_PER_PANEL))
    weights = np.zeros_like(nodes)
    for i, n in enumerate(GL_SIZES):
        nodes[i, :n], weights[i, :n] = np.polynomial.legendre.leggauss(int(n))
    row_for_n = np.searchsorted(GL_SIZES, np.arange(MAX_NODES_PER_PANEL + 1))
    return nodes, weights, row_for_n.astype(np.int64)


GL_NODES, GL_WEIGHTS, GL_ROW_FOR_N = _gauss_legendre_tables()

# columns of the kernel output
_FX1, _FY1, _MX1, _MY1, _FRACTION, _PANELS = range(6)


class QuadratureTooLarge(ValueError):
    """ω·t2 spans more periods than the arc quadrature is allowed to resolve."""


@numba.njit(cache=True, nogil=True)
def _pos_cos_antiderivative(u: float) -> float:
    w = u + 0.5 * math.pi
    k = math.floor(w / (2.0 * math.pi))
    r = w - 2.0 * math.pi * k
    part = 1.0 - math.cos(r) if r < math.pi else 2.0
    return 2.0 * k + part - 1.0


def pos_cos_antiderivative(u: np.ndarray | float) -> np.ndarray:
    """∫_0^u max(cos s, 0) ds, the periodic antiderivative of MODEL.md section 0 item 5."""
    u = np.asarray(u, dtype=float)
    w = u + 0.5 * np.pi
    k = np.floor(w / (2 * np.pi))
    r = w - 2 * np.pi * k
    return 2 * k + np.where(r < np.pi, 1 - np.cos(r), 2.0) - 1.0


@dataclass(frozen=True)
class ImpactInputs:
    """Everything the impact model needs at one frequency, in SI."""

    omega: float
    B: float  # amplitude of s along the excitation direction [m]
    T: float  # panel acceleration amplitude [m/s²]
    t1: float  # panel working time [s]
    beta: float
    gamma: float
    delta: float
    R: float
    R1: float
    sigma1: float
    m3: float
    impact_duration: float
    g: float = G_M_S2

    @classmethod
    def of(cls, m: Machine, omega: float, B: float) -> "ImpactInputs":
        T, t1 = m.panel_at(omega)
        return cls(omega, B, T, t1, m.beta, m.gamma, m.delta, m.R, m.R1, m.sigma1,
                   m.m3, m.impact_duration)

    @property
    def coefficient(self) -> float:
        """m3 / (δ·Δt) of eqs 35-38 (one 1/(δΔt), MODEL.md s.3)."""
        return self.m3 / (self.delta * self.impact_duration)


@dataclass(frozen=True)
class Launch:
    """Material launch state per launch time τ (eqs 20-22, 25-26)."""

    v2: np.ndarray
    v3: np.ndarray
    vx0: np.ndarray
    vy0: np.ndarray
    v0: np.ndarray
    theta: np.ndarray
    flying_lo: np.ndarray  # flying interval [lo, hi] in α (empty where hi <= lo)
    flying_hi: np.ndarray


def launch(tau: np.ndarray, p: ImpactInputs) -> Launch:
    """v2 (eq 20), v3 (eq 25, read as MODEL.md s.0 item 5), v0 and θ (eqs 21, 22, 26)."""
    tau = np.asarray(tau, dtype=float)
    wt = p.omega * tau
    v2 = p.B * p.omega * np.cos(wt)
    v3 = p.T / p.omega * (pos_cos_antiderivative(wt + p.omega * p.t1) - pos_cos_antiderivative(wt))
    vx0 = v2 * np.cos(p.beta) + v3 * np.sin(p.gamma)
    vy0 = v2 * np.sin(p.beta) + v3 * np.cos(p.gamma)
    theta = np.arctan2(vy0, vx0)
    lo = np.maximum(0.0, -theta)
    hi = np.minimum(p.delta, np.pi - theta)
    return Launch(v2, v3, vx0, vy0, np.hypot(vx0, vy0), theta, lo, hi)


def flight_time(alpha: np.ndarray, v0: np.ndarray, theta: np.ndarray, g: float = G_M_S2) -> np.ndarray:
    """t2 = 2·v0·sin(α + θ) / (g·cos α): eq 28, landing on the local tangent plane."""
    return 2 * v0 * np.sin(alpha + theta) / (g * np.cos(alpha))


MAX_HALF_PHASE = 150.0  # half of the largest ω·t2 change that one panel resolves


_TWO_PI_HI = 6.283185307179586  # 2π in two parts: the reduction below loses no digits
_TWO_PI_LO = 2.4492935982947064e-16
_INV_TWO_PI = 0.15915494309189535


@numba.njit(cache=True, nogil=True, inline="always", fastmath={"contract"})
def _cos(x: float) -> float:
    """cos x for the arc quadrature's inner loop (the kernel runs about 15 % faster than with libm's):
    x reduced to [-π, π] with a two-part 2π (fused multiply-adds), folded to [0, π/2], then the Taylor
    series to x^22 (truncation below 2e-17; error against math.cos below 1e-15 for |x| < 1e4, tested)."""
    k = math.floor(x * _INV_TWO_PI + 0.5)
    r = (x - k * _TWO_PI_HI) - k * _TWO_PI_LO
    a = abs(r)
    flip = a > 0.5 * math.pi
    a = math.pi - a if flip else a
    z = a * a
    p = ((((((((((-1.0 / 1.1240007277776077e21 * z + 1.0 / 2432902008176640000) * z
                  - 1.0 / 6402373705728000) * z + 1.0 / 20922789888000) * z - 1.0 / 87178291200) * z
               + 1.0 / 479001600) * z - 1.0 / 3628800) * z + 1.0 / 40320) * z - 1.0 / 720) * z
           + 1.0 / 24) * z - 0.5) * z + 1.0
    return -p if flip else p


@numba.njit(cache=True, nogil=True)
def _nodes_needed(mid: float, half: float, half_phase: float, n_max: int) -> int:
    """Gauss-Legendre nodes for one panel in u: resolve the factor 1/(1+u²), whose poles at
    ±i set the Bernstein ellipse ρ, and the oscillation cos(k·u) of half-phase k·half."""
    # ρ = a + sqrt(a² - 1) for the ellipse with foci ±1 through the pole i mapped onto the panel's
    # [-1, 1]: a is half the sum of the pole's distances to the panel ends (no complex arithmetic)
    a = 0.5 * (math.sqrt((mid + half) ** 2 + 1.0) + math.sqrt((mid - half) ** 2 + 1.0)) / half
    rho = a + math.sqrt(a * a - 1.0)
    n_geometry = 0.5 * QUADRATURE_DIGITS / math.log10(rho)
    n = int(math.ceil(0.62 * half_phase + n_geometry + 2.0))
    return min(max(n, 2), n_max)


@numba.njit(cache=True, nogil=True, fastmath={"contract"})  # fused multiply-adds only
def _arc_integrals(tau, omega, B, T, t1, beta, gamma, delta, R, R1, sigma1, g,
                   gl_x, gl_w, row_for_n, max_panels, out):
    """Eqs 35-38 integrated over the flying interval for every launch time."""
    cb, sb = math.cos(beta), math.sin(beta)
    sg, cg = math.sin(gamma), math.cos(gamma)
    y_c = R1 * math.cos(sigma1)
    x_c = R1 * math.sin(sigma1)
    b_omega = B * omega
    n_max = gl_x.shape[1]
    tan_delta = math.tan(delta)
    for i in range(tau.shape[0]):
        for j in range(out.shape[1]):
            out[i, j] = 0.0
        wt = omega * tau[i]
        v2 = b_omega * math.cos(wt)
        v3 = T / omega * (_pos_cos_antiderivative(wt + omega * t1) - _pos_cos_antiderivative(wt))
        vx0 = v2 * cb + v3 * sg
        vy0 = v2 * sb + v3 * cg
        if vy0 <= 0.0 and not (vx0 > 0.0 and -vy0 < tan_delta * vx0):
            continue  # θ ∉ (-δ, π) (δ < 90°, MODEL.md s.7): nothing flies; the test below without atan2
        v0 = math.sqrt(vx0 * vx0 + vy0 * vy0)
        if v0 == 0.0:
            continue
        theta = math.atan2(vy0, vx0)
        lo = max(0.0, -theta)
        hi = min(delta, math.pi - theta)
        if hi <= lo:
            continue
        # tan of the interval ends without trigonometry: tan(-θ) = tan(π-θ) = -vy0/vx0
        u = 0.0 if theta >= 0.0 else -vy0 / vx0
        u_end = tan_delta if hi == delta else -vy0 / vx0
        if u_end <= u:
            continue
        ct, st = vx0 / v0, vy0 / v0
        c = 2.0 * v0 / g
        k = omega * c * ct  # d(ω t2)/du
        a0 = omega * (tau[i] + c * st)
        half_phase = 0.5 * abs(k) * (u_end - u)
        panels = max(1, int(math.ceil(half_phase / MAX_HALF_PHASE)))
        if panels > max_panels:
            out[i, 5] = panels
            continue
        width = (u_end - u) / panels
        i0 = ic = i_s = 0.0  # ∫ s·cp, ∫ s·cos α·cp, ∫ s·sin α·cp du: the oscillating parts, by quadrature
        for p in range(panels):
            mid = u + (p + 0.5) * width
            half = 0.5 * width
            row = row_for_n[_nodes_needed(mid, half, 0.5 * abs(k) * width, n_max)]
            for q in range(n_max):
                wq0 = gl_w[row, q]
                if wq0 == 0.0:
                    break
                uq = mid + half * gl_x[row, q]
                ca = 1.0 / math.sqrt(1.0 + uq * uq)  # cos α
                wcp = half * wq0 * ca * ca * _cos(a0 + k * uq)  # ca² = dα/du
                i0 += wcp
                ic += wcp * ca
                i_s += wcp * uq * ca
        # the rest in closed form (s = dα/du): ∫ s = Δα, ∫ s·u = Δ ln sec α, ∫ s·cos α = Δ sin α,
        # ∫ s·sin α = ∫ s·u·cos α = -Δ cos α, ∫ s·u·sin α = Δ (asinh u - sin α)
        ca0, ca1 = 1.0 / math.sqrt(1.0 + u * u), 1.0 / math.sqrt(1.0 + u_end * u_end)
        sa0, sa1 = u * ca0, u_end * ca1
        j0 = hi - lo
        j1 = math.log(ca0 / ca1)
        jc = sa1 - sa0
        js = ca0 - ca1
        jsu = math.asinh(u_end) - math.asinh(u) - jc
        a_y = v0 * st - g * c * st  # Δv_y = a_y - g_u·u - Bω·sin θ·cp  (eq 32 with eq 28's t2)
        g_u = g * c * ct
        out[i, 0] = ct * (v0 * j0 - b_omega * i0)
        out[i, 1] = a_y * j0 - g_u * j1 - b_omega * st * i0
        out[i, 2] = ct * (v0 * (R * jc - y_c * j0) - b_omega * (R * ic - y_c * i0))
        out[i, 3] = (a_y * (x_c * j0 - R * js) - g_u * (x_c * j1 - R * jsu)
                     - b_omega * st * (x_c * i0 - R * i_s))
        out[i, 4] = (hi - lo) / delta
        out[i, 5] = panels


@numba.njit(cache=True, nogil=True)
def _screen_forces_many(omega, psi, B, T, t1, beta, gamma, delta, R, R1, sigma1, g, coef,
                        gl_x, gl_w, row_for_n, max_panels, out):
    """F_x, F_y (eq 39 in screen axes) and M1 (eq 40) for several frequencies at the launch times
    τ_j = j·T/N + ψ/ω (MODEL.md s.0 items 3-4): omega/psi/B/T/t1 (F,), out (F, 3, N).
    Returns the most quadrature panels any launch needed, per frequency."""
    cg, sg = math.cos(gamma), math.sin(gamma)
    n = out.shape[2]
    arc = np.empty((n, 6))
    tau = np.empty(n)
    panels = np.zeros(omega.shape[0])
    for f in range(omega.shape[0]):
        for i in range(n):
            tau[i] = i * (2.0 * math.pi / omega[f] / n) + psi[f] / omega[f]
        _arc_integrals(tau, omega[f], B[f], T[f], t1[f], beta, gamma, delta, R, R1, sigma1, g,
                       gl_x, gl_w, row_for_n, max_panels, arc)
        for i in range(n):
            fx1, fy1 = coef * arc[i, 0], coef * arc[i, 1]
            out[f, 0, i] = fx1 * cg - fy1 * sg
            out[f, 1, i] = fx1 * sg + fy1 * cg
            out[f, 2, i] = coef * (arc[i, 2] + arc[i, 3])
            panels[f] = max(panels[f], arc[i, 5])
    return panels


@dataclass(frozen=True)
class ImpactForces:
    """Impact force and moment per sample time (eqs 37-40), absolute and screen axes."""

    Fx1: np.ndarray  # absolute x (horizontal) [N]
    Fy1: np.ndarray  # absolute y (up) [N]
    Mx1: np.ndarray  # [N·m]
    My1: np.ndarray
    Fx: np.ndarray  # screen axes (eq 39 as MODEL.md s.3 reads it)
    Fy: np.ndarray
    M1: np.ndarray  # eq 40
    flying_fraction: np.ndarray  # flying length / δ
    panels: np.ndarray  # quadrature panels used per launch time


def to_screen_axes(Fx1: np.ndarray, Fy1: np.ndarray, gamma: float) -> tuple[np.ndarray, np.ndarray]:
    """Eq 39 rotated into screen axes with F_y1 up-positive (MODEL.md s.3)."""
    c, s = math.cos(gamma), math.sin(gamma)
    return Fx1 * c - Fy1 * s, Fx1 * s + Fy1 * c


def impact_forces(tau: np.ndarray, p: ImpactInputs) -> ImpactForces:
    """F_x1, F_y1 (eq 37), M_x1, M_y1 (eq 38, eq 34 with σ = α), M1 (eq 40), F_x, F_y (eq 39)."""
    tau = np.ascontiguousarray(tau, dtype=float)
    out = np.empty((tau.shape[0], 6))
    _arc_integrals(tau, p.omega, p.B, p.T, p.t1, p.beta, p.gamma, p.delta, p.R, p.R1, p.sigma1,
                   p.g, GL_NODES, GL_WEIGHTS, GL_ROW_FOR_N, MAX_PANELS_PER_LAUNCH, out)
    if np.any(out[:, _PANELS] > MAX_PANELS_PER_LAUNCH):
        raise QuadratureTooLarge(
            f"the flight phase ω·t2 at ω = {p.omega:.6g} rad/s spans more than "
            f"{MAX_PANELS_PER_LAUNCH} quadrature panels; the impact force cannot be resolved"
        )
    coef = p.coefficient
    Fx1, Fy1 = coef * out[:, _FX1], coef * out[:, _FY1]
    Mx1, My1 = coef * out[:, _MX1], coef * out[:, _MY1]
    Fx, Fy = to_screen_axes(Fx1, Fy1, p.gamma)
    return ImpactForces(Fx1, Fy1, Mx1, My1, Fx, Fy, Mx1 + My1,
                        out[:, _FRACTION], out[:, _PANELS])


def screen_forces_at(tau: float, p: ImpactInputs) -> tuple[float, float, float]:
    """F_x, F_y (eq 39, screen axes) and M1 (eq 40) at one launch time τ: `impact_forces` without
    its per-array bookkeeping, for time integrators that ask once per step."""
    out = np.empty((1, 6))
    _arc_integrals(np.array([tau]), p.omega, p.B, p.T, p.t1, p.beta, p.gamma, p.delta, p.R, p.R1, p.sigma1,
                   p.g, GL_NODES, GL_WEIGHTS, GL_ROW_FOR_N, MAX_PANELS_PER_LAUNCH, out)
    if out[0, _PANELS] > MAX_PANELS_PER_LAUNCH:
        raise QuadratureTooLarge(f"the flight phase ω·t2 at ω = {p.omega:.6g} rad/s spans more than "
                                 f"{MAX_PANELS_PER_LAUNCH} quadrature panels; the impact force cannot be resolved")
    c = p.coefficient
    Fx, Fy = to_screen_axes(c * out[0, _FX1], c * out[0, _FY1], p.gamma)
    return float(Fx), float(Fy), float(c * (out[0, _MX1] + out[0, _MY1]))


def impact_screen_forces_many(n: int, omega: np.ndarray, psi: np.ndarray, B: np.ndarray, T: np.ndarray,
                              t1: np.ndarray, p: ImpactInputs) -> np.ndarray:
    """F_x, F_y, M1 (eqs 39-40) as one (F, 3, n) array for F frequencies at once, at the n sample times
    t_j = j·T/n of each period (τ_j = t_j + ψ/ω); geometry and mass from `p`.

    The kernel releases the GIL: callers may run blocks of frequencies in threads.
    """
    out = np.empty((len(omega), 3, n))
    panels = _screen_forces_many(*(np.ascontiguousarray(a, dtype=float) for a in (omega, psi, B, T, t1)),
                                 p.beta, p.gamma, p.delta, p.R, p.R1, p.sigma1, p.g,
                                 p.coefficient, GL_NODES, GL_WEIGHTS, GL_ROW_FOR_N, MAX_PANELS_PER_LAUNCH, out)
    if np.any(panels > MAX_PANELS_PER_LAUNCH):
        w = float(omega[int(np.argmax(panels > MAX_PANELS_PER_LAUNCH))])
        raise QuadratureTooLarge(f"the flight phase ω·t2 at ω = {w:.6g} rad/s spans more than "
                                 f"{MAX_PANELS_PER_LAUNCH} quadrature panels; the impact force cannot be resolved")
    return out
