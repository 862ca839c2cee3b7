"""Design and plausible ranges (core.fields, core.ranges) and the same-machine speed range (core.speed)."""

from __future__ import annotations

import math

import pytest
from pydantic import ValidationError

from flipflow.core.fields import FIELDS, PLAUSIBLE
from flipflow.core.ranges import design_ranges, implausible_fields, implausible_key_figures
from flipflow.core.scenario import NUMERIC_FIELDS, field_range, presets
from flipflow.core.speed import same_machine_at, same_machine_speed_range

CALIBRATED = presets()["paper-calibrated"].scenario


def test_every_numeric_field_has_a_plausible_range_inside_its_valid_range():
    assert set(PLAUSIBLE) == set(NUMERIC_FIELDS) == set(FIELDS)
    for name, p in PLAUSIBLE.items():
        lo, hi = field_range(name)
        assert lo <= p.lo < p.hi <= hi and p.reason, name


def test_design_ranges_halve_and_double_and_span_a_decade_for_stiffness():
    d = design_ranges(CALIBRATED)
    assert d["material_mass_kg"] == (3000.0, 12000.0)
    assert d["k1y_N_per_m"] == pytest.approx((8.6e5, 8.6e7), rel=1e-12)
    assert d["c2x_N_s_per_m"] == pytest.approx((3e3, 3e5), rel=1e-12)
    assert d["beta_deg"] == (32.0, 90.0)  # ×2 clipped to the valid 90°
    assert d["centroid_angle_deg"][1] == CALIBRATED.arc_angle_deg  # the centroid stays inside the arc
    for name, (lo, hi) in d.items():
        vlo, vhi = field_range(name)
        assert vlo <= lo < hi <= vhi, name


def test_the_speed_range_ends_where_the_panels_reach_100_g():
    lo, hi = same_machine_speed_range(CALIBRATED)
    assert hi == pytest.approx(813 * math.sqrt(100 / 50), rel=1e-8)  # T = 50 g at 813 rpm
    assert same_machine_at(CALIBRATED, hi).panel_accel_g <= 100
    with pytest.raises(ValidationError, match="panel_accel_g"):
        same_machine_at(CALIBRATED, hi * 1.001)
    assert same_machine_at(CALIBRATED, lo).speed_rpm == pytest.approx(30, rel=1e-6)
    assert design_ranges(CALIBRATED)["speed_rpm"] == (813 / 2, hi)


def test_constant_force_limits_the_speed_by_the_unbalance_it_writes_out():
    s = CALIBRATED.with_changes(excitation="constant_force", panel_scaling="constant", m0e_kg_m=5e3)
    lo, hi = same_machine_speed_range(s)
    assert lo == pytest.approx(813 * math.sqrt(5e3 / 1e4), rel=1e-8)  # m0e·(n0/n)² ≤ 1e4 kg·m
    same_machine_at(s, lo)
    with pytest.raises(ValidationError, match="m0e_kg_m"):
        same_machine_at(s, lo * 0.999)


def test_implausible_inputs_and_key_figures_are_named_with_their_reason():
    assert implausible_fields(CALIBRATED) == []
    found = implausible_fields(CALIBRATED.with_changes(m1_kg=1.0, k1y_N_per_m=1e11))
    assert [(f.name, f.value) for f in found] == [("m1_kg", 1.0), ("k1y_N_per_m", 1e11)]
    assert all(f.kind == "field" and f.plausible.reason for f in found)
    k = implausible_key_figures({"machine_index": 565.0, "main_stroke": 8e-3})
    assert [(f.name, f.kind, f.value) for f in k] == [("machine_index", "key_figure", 565.0)]
