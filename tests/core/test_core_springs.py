"""Rubber shear-spring calculator, eqs 1-9 (MODEL.md s.7 'Rubber spring calculator')."""

from __future__ import annotations

import math

import pytest

from flipflow.core.springs import KGF_PER_CM2_IN_PA, rubber_spring

from tests.support.core_support import assert_printed

A, B, H = 0.240, 0.080, 0.040  # a, b, h [m]


def test_from_E_and_G():
    """E = 1.8 MPa, G = 0.6 MPa: K_x = 285.36 kN/m, K_y = 2331.5 kN/m, ratio 8.170."""
    s = rubber_spring(A, B, H, E=1.8e6, G=0.6e6)
    assert_printed(s.kx_one / 1e3, "285.36", "K_x [kN/m]")
    assert_printed(s.ky_one / 1e3, "2331.5", "K_y [kN/m]")
    assert_printed(s.ratio, "8.170", "K_y/K_x")
    # the pieces, by hand: q (eq 3), φ (eq 7), K (eq 6), eq 4, eq 9
    q = 1 / (1 + (0.6 / 1.8) * (H / A) ** 2)
    phi = A * B / (2 * (A + B) * H)
    K = 1.2 * (1 + 2.22 * phi**2)
    assert s.shape_coefficient_q == pytest.approx(q, rel=1e-15)
    assert s.area_ratio_phi == pytest.approx(0.75, rel=1e-15)
    assert s.compression_factor_K == pytest.approx(K, rel=1e-15)
    assert s.kx_one == pytest.approx(A * B * 0.6e6 * q / H, rel=1e-15)
    assert s.ky_one == pytest.approx(K * 1.8e6 * A * B / H, rel=1e-15)


def test_from_shore_50():
    """Shore 50 via eqs 1-2 in kgf/cm² (1 kgf/cm² = 98 066.5 Pa): E = 1.823, G = 0.6077 MPa,
    K_x = 289.0 kN/m, K_y = 2361.2 kN/m."""
    s = rubber_spring(A, B, H, hardness_hs=50)
    assert KGF_PER_CM2_IN_PA == 98066.5
    assert s.E == pytest.approx(3.57 * math.exp(0.033 * 50) * 98066.5, rel=1e-15)
    assert s.G == pytest.approx(1.19 * math.exp(0.033 * 50) * 98066.5, rel=1e-15)
    assert_printed(s.E / 1e6, "1.823", "E [MPa]")
    assert_printed(s.G / 1e6, "0.6077", "G [MPa]")
    assert_printed(s.kx_one / 1e3, "289.0", "K_x [kN/m]")
    assert_printed(s.ky_one / 1e3, "2361.2", "K_y [kN/m]")


def test_paper_printed_values_are_not_reproduced():
    """MODEL.md s.7: the paper's 296.68 / 2529.2 / 8.525 follow from no reading of eqs 3-9."""
    s = rubber_spring(A, B, H, E=1.8e6, G=0.6e6)
    assert abs(s.kx_one / 1e3 - 296.68) > 5
    assert abs(s.ky_one / 1e3 - 2529.2) > 100
    assert abs(s.ratio - 8.525) > 0.3


def test_count_and_inputs():
    s = rubber_spring(A, B, H, E=1.8e6, G=0.6e6, count=12)
    assert s.kx_total == pytest.approx(12 * s.kx_one, rel=1e-15)
    assert s.ky_total == pytest.approx(12 * s.ky_one, rel=1e-15)
    assert s.ratio == pytest.approx(s.ky_one / s.kx_one, rel=1e-15)
    with pytest.raises(ValueError):
        rubber_spring(A, B, H, E=1.8e6)
