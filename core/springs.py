"""Rubber shear-spring stiffness (section 2, eqs 1-9). SI in, SI out.

With a = 240 mm, b = 80 mm, h = 40 mm, E = 1.8 MPa, G = 0.6 MPa the equations
give K_x = 285.36 kN/m and K_y = 2331.5 kN/m (ratio 8.170); the paper prints
296.68, 2529.2 and 8.525, which no reading of eqs 3-9 reproduces (MODEL.md s.7).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from scipy.optimize import brentq

KGF_PER_CM2_IN_PA = 98_066.5


def tensile_modulus_from_shore(hardness_hs: float) -> float:
    """E = 3.57·e^{0.033·HS} kgf/cm² (eq 1), returned in Pa."""
    return 3.57 * math.exp(0.033 * hardness_hs) * KGF_PER_CM2_IN_PA


def shear_modulus_from_shore(hardness_hs: float) -> float:
    """G = 1.19·e^{0.033·HS} kgf/cm² (eq 2), returned in Pa."""
    return 1.19 * math.exp(0.033 * hardness_hs) * KGF_PER_CM2_IN_PA


def shear_shape_coefficient(E: float, G: float, a: float, h: float) -> float:
    """q = 1 / (1 + (G/E)·(h/a)²) (eq 3)."""
    return 1.0 / (1.0 + (G / E) * (h / a) ** 2)


def area_ratio(a: float, b: float, h: float) -> float:
    """φ = A_F / A_Z = a·b / (2·(a + b)·h) (eq 7)."""
    return a * b / (2.0 * (a + b) * h)


def compression_shape_factor(a: float, b: float, h: float) -> float:
    """K = 1.2·(1 + 2.22·φ²) (eq 6)."""
    return 1.2 * (1.0 + 2.22 * area_ratio(a, b, h) ** 2)


def shear_stiffness(E: float, G: float, a: float, b: float, h: float) -> float:
    """k_x = A_F·G·q / h (eq 4), A_F = a·b."""
    return a * b * G * shear_shape_coefficient(E, G, a, h) / h


def compression_stiffness(E: float, a: float, b: float, h: float, y: float = 0.0) -> float:
    """k_y = K·E·A_F/h·(1 + y/h) (eq 8; eq 9 at y = 0), E' = K·E (eq 5)."""
    return compression_shape_factor(a, b, h) * E * a * b / h * (1.0 + y / h)


@dataclass(frozen=True)
class SpringStiffness:
    """One rubber shear spring and a set of n in parallel."""

    E: float  # [Pa]
    G: float  # [Pa]
    shape_coefficient_q: float
    area_ratio_phi: float
    compression_factor_K: float
    kx_one: float  # [N/m]
    ky_one: float
    count: int

    @property
    def kx_total(self) -> float:
        return self.count * self.kx_one

    @property
    def ky_total(self) -> float:
        return self.count * self.ky_one

    @property
    def ratio(self) -> float:
        return self.ky_one / self.kx_one


def rubber_spring(a: float, b: float, h: float, E: float | None = None, G: float | None = None,
                  hardness_hs: float | None = None, count: int = 1) -> SpringStiffness:
    """Stiffness of `count` springs of a×b×h from E and G, or from Shore hardness (eqs 1-9)."""
    if hardness_hs is not None:
        E, G = tensile_modulus_from_shore(hardness_hs), shear_modulus_from_shore(hardness_hs)
    if E is None or G is None:
        raise ValueError("give E and G, or hardness_hs")
    return SpringStiffness(E, G, shear_shape_coefficient(E, G, a, h), area_ratio(a, b, h),
                           compression_shape_factor(a, b, h), shear_stiffness(E, G, a, b, h),
                           compression_stiffness(E, a, b, h), count)


MAX_SPRINGS = 10_000  # the most blocks a designer may ask for (the request's range of count)
BLOCK_LENGTH_RANGE_M = (1e-3, 2.0)  # the block length a the matching may choose (the request's range of a)
BLOCK_LENGTH_STEP_M = 1e-4  # a matched length is rounded to 0.1 mm


def matching_springs(k_shear: float, a: float, b: float, h: float, E: float, G: float) -> tuple[int, float]:
    """(count, length a) of blocks a×b×h whose shear stiffness in parallel is `k_shear` (eq 4 solved for a;
    eq 4 grows with a): the count of blocks of the given length nearest to it, then the length that makes
    that count exact, rounded to 0.1 mm and kept inside BLOCK_LENGTH_RANGE_M. Width, height and rubber stay."""
    count = min(MAX_SPRINGS, max(1, round(k_shear / shear_stiffness(E, G, a, b, h))))
    lo, hi = BLOCK_LENGTH_RANGE_M
    excess = lambda length: shear_stiffness(E, G, length, b, h) - k_shear / count  # noqa: E731 (increasing in a)
    if excess(lo) >= 0 or excess(hi) <= 0:  # the range cannot make the count exact: its nearer end
        return count, lo if excess(lo) >= 0 else hi
    length = brentq(excess, lo, hi, xtol=1e-12)
    return count, min(max(round(length / BLOCK_LENGTH_STEP_M) * BLOCK_LENGTH_STEP_M, lo), hi)
