"""The scenario schema and its valid ranges (MODEL.md s.7): every value outside its range, every
unknown field, bad option and broken cross-field rule is refused, naming the field."""

from __future__ import annotations

import math

import numpy as np
import pytest
from pydantic import ValidationError

from flipflow.core.scenario import (NUMERIC_FIELDS, OPTION_FIELDS, Scenario, UnknownPreset, field_range,
                           presets, resolve)
from flipflow.core.si import G_M_S2, to_si

# MODEL.md s.7's table
RANGES = {
    "speed_rpm": (30, 3000), "gamma_deg": (0, 45), "beta_deg": (0, 90),
    "m1_kg": (1, 1e6), "m2_kg": (1, 1e6), "J1_kg_m2": (1, 1e8), "m0e_kg_m": (1e-3, 1e4),
    "l1_m": (-2, 2), "l2_m": (0.01, 20),
    "k1x_N_per_m": (1e3, 1e11), "k1y_N_per_m": (1e3, 1e11), "k2x_N_per_m": (1e3, 1e11),
    "k2y_N_per_m": (1e3, 1e11), "k3x_N_per_m": (0, 1e11),
    "c1x_N_s_per_m": (0, 1e9), "c1y_N_s_per_m": (0, 1e9), "c2x_N_s_per_m": (0, 1e9),
    "c2y_N_s_per_m": (0, 1e9), "c3x_N_s_per_m": (0, 1e9),
    "material_mass_kg": (0, 1e5), "binding_coefficient": (0, 1), "panel_accel_g": (0, 100),
    "panel_work_time_s": (1e-5, 0.1), "impact_duration_s": (1e-4, 1), "arc_angle_deg": (1, 85),
    "arc_radius_m": (0.1, 100), "centroid_radius_m": (0.1, 100), "centroid_angle_deg": (0, 85),
}
OPTIONS = {
    "mass_placement": ("floating", "split", "main", "none"),
    "excitation": ("unbalance", "constant_force"),
    "impact_feedback": ("none", "self_consistent"),
    "force_split": ("paper", "lagrange"),
    "panel_scaling": ("omega2", "constant"),
}


def base_dict() -> dict:
    return resolve("paper-calibrated").model_dump()


def companion(field: str, value: float) -> dict:
    """Changes that keep the cross-field rule σ1 <= δ satisfied while `field` sits at `value`."""
    if field == "centroid_angle_deg":
        return {"arc_angle_deg": 85.0}
    if field == "arc_angle_deg":
        return {"centroid_angle_deg": 0.0}
    return {}


def errors_for(data: dict) -> list[dict]:
    with pytest.raises(ValidationError) as exc:
        Scenario.model_validate(data)
    return exc.value.errors()


def test_ranges_are_those_of_model_md():
    assert set(NUMERIC_FIELDS) == set(RANGES)
    assert set(OPTION_FIELDS) == set(OPTIONS)
    for name, (lo, hi) in RANGES.items():
        assert field_range(name) == (lo, hi), name


@pytest.mark.parametrize("field", sorted(RANGES))
def test_bounds_accepted_and_just_outside_rejected(field):
    lo, hi = RANGES[field]
    for v in (lo, hi):
        s = Scenario.model_validate({**base_dict(), **companion(field, v), field: v})
        assert getattr(s, field) == v
    for v in (np.nextafter(lo, -math.inf), lo - 1e-9 * max(abs(lo), 1.0),
              np.nextafter(hi, math.inf), hi * (1 + 1e-9)):
        errs = errors_for({**base_dict(), **companion(field, float(v)), field: float(v)})
        assert any(e["loc"] == (field,) for e in errs), (field, v, errs)
        assert any(e["type"] in ("greater_than_equal", "less_than_equal") for e in errs)


@pytest.mark.parametrize("field", sorted(RANGES))
@pytest.mark.parametrize("bad", [math.nan, math.inf, -math.inf, "abc", None, True, "1.0", [1.0]])
def test_non_finite_and_non_numbers_rejected(field, bad):
    """NaN/inf are refused (allow_inf_nan=False); numbers must be numbers (strict: no "1.0", no
    bool)."""
    errs = errors_for({**base_dict(), field: bad})
    assert any(e["loc"] == (field,) for e in errs)


def test_integers_are_numbers():
    assert resolve(None, {"speed_rpm": 800}).speed_rpm == 800.0


def test_unknown_field_rejected():
    errs = errors_for({**base_dict(), "k4x_N_per_m": 1.0})
    assert errs[0]["loc"] == ("k4x_N_per_m",) and errs[0]["type"] == "extra_forbidden"
    with pytest.raises(ValidationError):
        resolve("paper-calibrated", {"speed": 800})
    with pytest.raises(ValidationError):
        resolve("paper-calibrated").with_changes(speed=800)


@pytest.mark.parametrize("option", sorted(OPTIONS))
def test_options(option):
    for value in OPTIONS[option]:
        assert getattr(resolve(None, {option: value}), option) == value
    for bad in ("bogus", "", 1, None, OPTIONS[option][0].upper()):
        errs = errors_for({**base_dict(), option: bad})
        assert any(e["loc"] == (option,) for e in errs)


def test_missing_field_rejected():
    d = base_dict()
    del d["m1_kg"]
    assert any(e["loc"] == ("m1_kg",) and e["type"] == "missing" for e in errors_for(d))


def test_centroid_angle_inside_arc():
    d = base_dict()
    ok = Scenario.model_validate({**d, "arc_angle_deg": 30.0, "centroid_angle_deg": 30.0})
    assert ok.centroid_angle_deg == 30.0
    with pytest.raises(ValidationError) as exc:
        Scenario.model_validate({**d, "arc_angle_deg": 30.0, "centroid_angle_deg": 30.000001})
    assert "centroid_angle_deg" in str(exc.value) and "arc_angle_deg" in str(exc.value)
    with pytest.raises(ValidationError):
        resolve("paper-calibrated").with_changes(arc_angle_deg=10.0)  # σ1 = 35.6 deg


def test_frozen_and_presets():
    s = resolve()
    assert s == presets()["paper-calibrated"].scenario  # the default preset
    with pytest.raises(ValidationError):
        s.speed_rpm = 900.0  # type: ignore[misc]
    with pytest.raises(UnknownPreset):
        resolve("no-such-preset")
    assert set(presets()) >= {"paper-calibrated", "paper-printed"}
    for p in presets().values():
        for field in Scenario.model_fields:
            assert p.provenance_kind(field) in ("paper", "assumed", "calibrated"), field


def test_si_boundary():
    """g = 9.81 (s.0 item 1); degrees and rpm to rad, rad/s; T = panel_accel_g·g."""
    s = resolve("paper-printed")
    m = to_si(s)
    assert G_M_S2 == 9.81
    assert m.omega == pytest.approx(813 * 2 * math.pi / 60, rel=1e-15)
    assert m.gamma == pytest.approx(math.radians(22), rel=1e-15)
    assert m.beta == pytest.approx(math.radians(64), rel=1e-15)
    assert m.delta == pytest.approx(math.radians(44), rel=1e-15)
    assert m.sigma1 == pytest.approx(math.radians(22), rel=1e-15)
    assert m.panel_accel == pytest.approx(40 * 9.81, rel=1e-15)
    assert m.m3 == pytest.approx(0.2 * 6000, rel=1e-15)
