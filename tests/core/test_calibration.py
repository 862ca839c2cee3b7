"""Calibration: the model's value of each row, the fit, its uncertainties and its warnings."""

from __future__ import annotations

import math
import threading

import numpy as np
import pytest

from flipflow.core.calibration import CalibrationCancelled, CalibrationError, calibrate, fit_field
from flipflow.core.row_model import RowModel, simulate
from flipflow.core.speed import same_machine_at
from flipflow.core.matrices import DOFS
from flipflow.core.measurements import builtin_dataset, builtin_dataset_info, measurements_from_records
from flipflow.core.model import FlipFlowModel
from flipflow.core.scenario import paper_figures, resolve
from flipflow.core.si import rpm_to_rad_s

SPEEDS = (700.0, 760.0, 813.0, 870.0, 930.0)
SYNTHETIC_QUANTITIES = (("x1_amplitude", "mm"), ("y1_amplitude", "mm"), ("y2_amplitude", "mm"),
                        ("phi_amplitude", "rad"), ("x1_offset", "mm"))
SYNTHETIC_FIELDS = ("m0e_kg_m", "k2y_N_per_m", "J1_kg_m2", "impact_duration_s")


def rows(cells: list[dict]) -> object:
    return measurements_from_records("test", [{"value": 1.0, **c} for c in cells])


def synthetic_template():
    """50 rows: five speeds, loaded with impact and empty (x2 instead of the empty offset, which is 0)."""
    cells = []
    for n in SPEEDS:
        cells += [{"speed_rpm": n, "quantity": q, "condition": "with_impact", "unit": u}
                  for q, u in SYNTHETIC_QUANTITIES]
        cells += [{"speed_rpm": n, "quantity": q, "condition": "empty", "unit": u}
                  for q, u in SYNTHETIC_QUANTITIES[:4] + (("x2_amplitude", "mm"),)]
    return rows(cells)


def synthetic_truth():
    base = resolve("paper-calibrated")
    return base, base.with_changes(m0e_kg_m=base.m0e_kg_m * 1.2, k2y_N_per_m=base.k2y_N_per_m * 0.8,
                                   J1_kg_m2=base.J1_kg_m2 * 1.3, impact_duration_s=base.impact_duration_s * 1.5)


@pytest.mark.parametrize("option", [{}, {"excitation": "constant_force"}, {"panel_scaling": "constant"}])
def test_a_row_at_another_speed_is_the_same_machine_moved(option):
    s = resolve("paper-calibrated", option)
    moved = FlipFlowModel(same_machine_at(s, 900.0)).run_steady_state()
    swept = FlipFlowModel(s).run_steady_state(rpm_to_rad_s(900.0))  # the sweep's rule at that speed
    assert moved.P == pytest.approx(swept.P, rel=1e-12)
    assert np.allclose(moved.with_impact.harmonics, swept.with_impact.harmonics, rtol=1e-9, atol=1e-15)


def test_amplitudes_at_five_speeds_agree_with_the_sweep():
    s = resolve("paper-calibrated")
    data = rows([{"speed_rpm": n, "quantity": f"{d}_amplitude", "condition": "with_impact",
                  "unit": "rad" if d == "phi" else "m"} for n in SPEEDS for d in DOFS])
    model = RowModel(data)(s).reshape(len(SPEEDS), 5).T
    sweep = FlipFlowModel(s).run_sweep(rpm_to_rad_s(np.array(SPEEDS)))
    assert np.allclose(model, sweep.amplitude_with, rtol=1e-6)  # measured 7.5e-8: the sweep keeps 128 harmonics


def _loaded_and_empty():
    s = resolve("paper-calibrated")
    return s, FlipFlowModel(s).run_solve(), FlipFlowModel(s.with_changes(material_mass_kg=0.0)).run_solve()


@pytest.mark.parametrize("quantity, condition, unit, expected", [
    ("x1_amplitude", "with_impact", "mm", lambda L, E, w: L.with_impact["x1"].amplitude * 1e3),
    ("x1_stroke", "with_impact", "um", lambda L, E, w: 2 * L.with_impact["x1"].amplitude * 1e6),
    ("y1_amplitude_rms", "without_impact", "mm", lambda L, E, w: L.without_impact["y1"].amplitude * 1e3 / math.sqrt(2)),
    ("x2_amplitude", "empty", "mm/s", lambda L, E, w: E.without_impact["x2"].amplitude * w * 1e3),
    ("y2_amplitude", "with_impact", "m/s2", lambda L, E, w: L.with_impact["y2"].amplitude * w**2),
    ("y1_stroke", "empty", "g", lambda L, E, w: 2 * E.without_impact["y1"].amplitude * w**2 / 9.81),
    ("phi_amplitude", "with_impact", "mrad", lambda L, E, w: L.with_impact["phi"].amplitude * 1e3),
    ("x1_offset", "with_impact", "m", lambda L, E, w: L.with_impact["x1"].offset),
    ("y1_max", "with_impact", "mm", lambda L, E, w: L.with_impact["y1"].max * 1e3),
    ("phi_min", "with_impact", "rad", lambda L, E, w: L.with_impact["phi"].min),
    ("y2_min", "empty", "mm", lambda L, E, w: -E.without_impact["y2"].amplitude * 1e3),
    ("x1_change", "without_impact", "%", lambda L, E, w: L.amplitude_change["x1"] * 100),
    ("y2_change", "empty", "-", lambda L, E, w: L.with_impact["y2"].amplitude / E.without_impact["y2"].amplitude - 1),
    ("Fx_max_over_P", "with_impact", "-", lambda L, E, w: L.impact.Fx_max_over_P),
    ("Fy_max_over_P", "with_impact", "%", lambda L, E, w: L.impact.Fy_max_over_P * 100),
    ("natural_frequency_2", "with_impact", "Hz", lambda L, E, w: L.modal.natural_frequencies_rad_s[1] / (2 * math.pi)),
    ("natural_frequency_5", "empty", "rpm", lambda L, E, w: E.modal.natural_frequencies_rad_s[4] * 60 / (2 * math.pi)),
    ("natural_frequency_phi", "without_impact", "Hz", lambda L, E, w: L.modal.natural_frequencies_rad_s[
        [L.modal.dominant_dof(i) for i in range(5)].index("phi")] / (2 * math.pi)),
])
def test_each_quantity_is_the_solve_result_in_the_row_unit(quantity, condition, unit, expected):
    s, loaded, empty = _loaded_and_empty()
    data = rows([{"speed_rpm": s.speed_rpm, "quantity": quantity, "condition": condition, "unit": unit}])
    got = RowModel(data).in_row_units(s)[0]
    assert got == pytest.approx(expected(loaded, empty, rpm_to_rad_s(s.speed_rpm)), rel=1e-9, abs=1e-15)


def test_builtin_dataset_rows_are_the_papers_consistent_figures():
    figures = {f["quantity"]: f for f in paper_figures() if f["section"] == "4"}
    data = builtin_dataset("paper-section4")
    for r in data.rows:
        figure = figures[r.note.removeprefix("section 4: ")]
        assert figure["consistent_with_model"] and figure["paper_value"] == r.value and figure["unit"] == r.unit
    left_out = {q for q, f in figures.items() if f["consistent_with_model"]} - {r.note[11:] for r in data.rows}
    assert left_out == {"y2 secondary (cyclical) peak with impact, fraction of amplitude"}
    # the model values presets.json notes for paper-calibrated ("model: calibrated 0.3692", ...)
    values = RowModel(data).in_row_units(resolve("paper-calibrated"))
    assert values[:2] == pytest.approx([0.3692, 0.4828], abs=1e-4)
    chi = RowModel(data).residuals(resolve("paper-calibrated"))
    assert float(chi @ chi) == pytest.approx(10438.6, rel=1e-5)


def test_default_bounds_are_a_factor_three_in_log_scale():
    s = resolve("paper-printed")
    f = fit_field(s, "J1_kg_m2")
    assert (f.min, f.max, f.log, f.start) == pytest.approx((46261 / 3, 46261 * 3, True, 46261))
    assert fit_field(s, "l1_m").log and fit_field(s, "k3x_N_per_m", (0.0, 1e7)).log is False
    moved = fit_field(s, "k2y_N_per_m", (3e7, 5e8))  # paper-printed's 2.9931e7 lies below the paper fit's bounds
    assert moved.start == 3e7 and moved.start_moved
    for name, bounds, message in [("speed_rpm", None, "the speed is measured"), ("nope", None, "not a numeric"),
                                  ("mass_placement", None, "not a numeric"),
                                  ("gamma_deg", (10, 50), "0 <= MIN < MAX <= 45"),
                                  ("gamma_deg", (20, 10), "bounds 20:10")]:
        with pytest.raises(CalibrationError, match=message):
            fit_field(s, name, bounds)


def _fit_synthetic(data, base, starts=1, **kws):
    return calibrate(base, data, [fit_field(base, n) for n in SYNTHETIC_FIELDS], starts=starts, **kws)


@pytest.mark.slow
def test_synthetic_truth_is_recovered_with_honest_standard_errors():
    """Four fields, five speeds, empty and loaded, 1 % noise: each fitted value lies within 3 standard
    errors of the truth, and the standard error is within a factor 2 of the spread over 20 noise draws."""
    base, truth = synthetic_truth()
    template = synthetic_template()
    # the first draw fitted from the preset's values; the other 19 from the truth (the same optimum, sooner)
    fits = [_fit_synthetic(simulate(truth, template, 0.01, seed), base if seed == 0 else truth) for seed in range(20)]
    values = np.array([[f.value for f in fit.fitted] for fit in fits])
    stderr = np.array([[f.stderr for f in fit.fitted] for fit in fits])
    expected = np.array([getattr(truth, n) for n in SYNTHETIC_FIELDS])
    assert np.all(np.abs(values[0] - expected) < 3 * stderr[0]), (values[0], expected, stderr[0])
    spread = values.std(axis=0, ddof=1)
    ratio = np.median(stderr, axis=0) / spread
    assert np.all((ratio > 0.5) & (ratio < 2.0)), ratio
    assert all(fit.reduced_chi_square == pytest.approx(1.0, abs=0.5) for fit in fits)
    assert not fits[0].warnings


def test_the_fit_reports_rows_correlations_and_the_scenario():
    base, truth = synthetic_truth()
    data = simulate(truth, synthetic_template(), 0.01, 0)
    progress = []
    result = _fit_synthetic(data, base, starts=2, progress=lambda *a: progress.append(a))
    d = result.to_dict()
    assert set(d) >= {"fitted", "correlation", "chi_square", "reduced_chi_square", "rows", "warnings", "params"}
    assert set(d["fitted"]) == set(SYNTHETIC_FIELDS)
    assert set(d["fitted"]["J1_kg_m2"]) == {"value", "stderr", "start", "min", "max", "at_bound"}
    assert d["params"]["J1_kg_m2"] == d["fitted"]["J1_kg_m2"]["value"]
    assert d["correlation"]["J1_kg_m2"]["J1_kg_m2"] == pytest.approx(1.0)
    assert d["chi_square"] == pytest.approx(sum(r["residual"] ** 2 for r in d["rows"]), rel=1e-9)
    assert d["start_chi_square"] > 100 * d["chi_square"]
    row = d["rows"][7]
    assert row["residual"] == pytest.approx((row["value"] - row["model"]) / row["sigma"])
    assert {p[0] for p in progress} == {0, 1}
    for start in (0, 1):
        chi = [p[2] for p in progress if p[0] == start]
        assert chi == sorted(chi, reverse=True)  # each start's best χ² so far


def test_m1_with_k1y_from_one_speed_is_flagged_undetermined():
    """y1, y2 at one speed see m1 and k1y only as k1y - ω²m1: a rank-deficient pair."""
    base = resolve("paper-calibrated")
    data = simulate(base.with_changes(m1_kg=26000.0), rows(
        [{"speed_rpm": 813.0, "quantity": q, "condition": c, "unit": "mm"}
         for q in ("y1_amplitude", "y2_amplitude") for c in ("without_impact", "empty")]), 0.01, 5)
    result = calibrate(base, data, [fit_field(base, "m1_kg"), fit_field(base, "k1y_N_per_m")], starts=2)
    text = " | ".join(result.warnings)
    assert "cannot determine m1_kg, k1y_N_per_m" in text or "do not determine" in text, text
    assert "m1_kg and k1y_N_per_m are correlated" in text, text


def test_cancel_stops_and_the_time_budget_reports_what_ran():
    base, truth = synthetic_truth()
    data = simulate(truth, synthetic_template(), 0.01, 0)
    stop = threading.Event()
    with pytest.raises(CalibrationCancelled):
        _fit_synthetic(data, base, progress=lambda s, i, c: stop.set() if i >= 3 else None, cancelled=stop.is_set)
    result = _fit_synthetic(data, base, starts=3, time_budget_s=0.05)
    assert result.starts[0].status == "stopped: time budget" and result.starts[2].status == "skipped: time budget"
    assert any("time budget of 0.05 s ran out" in w for w in result.warnings)
    assert all(f.stderr is not None for f in result.fitted)  # the Jacobian at the best point that ran


def test_a_speed_the_same_machine_cannot_reach_is_refused_naming_it():
    base = resolve("paper-calibrated")  # panel_accel_g 50 at 813 rpm: 109 g at 1200 rpm, beyond 100
    data = rows([{"speed_rpm": 1200.0, "quantity": "x1_amplitude", "condition": "with_impact", "unit": "mm"}])
    with pytest.raises(CalibrationError, match="the same machine at 1200 rpm leaves the valid ranges: panel_accel_g"):
        calibrate(base, data, [fit_field(base, "J1_kg_m2")], starts=1)


def test_bad_requests_are_refused():
    base = resolve("paper-calibrated")
    data = builtin_dataset("paper-section4")
    f = fit_field(base, "J1_kg_m2")
    for kwargs, message in [({"fields": []}, "at least one field"), ({"fields": [f, f]}, "given twice"),
                            ({"fields": [f], "starts": 0}, "starts: 0"),
                            ({"fields": [f], "time_budget_s": -1.0}, "time budget")]:
        with pytest.raises(CalibrationError, match=message):
            calibrate(base, data, **kwargs)


@pytest.mark.slow
def test_paper_printed_fitted_to_section4_is_no_worse_than_paper_calibrated():
    data = builtin_dataset("paper-section4")
    printed = resolve("paper-printed")
    fit = builtin_dataset_info("paper-section4")["fit"]
    result = calibrate(printed, data, [fit_field(printed, k, v) for k, v in fit.items()], starts=2)
    own = RowModel(data).residuals(resolve("paper-calibrated"))
    assert result.chi_square <= float(own @ own)
    assert any("k2y_N_per_m: the scenario's value lies outside the bounds" in w for w in result.warnings)


def test_panel_accel_over_rows_at_700_to_930_rpm_runs_every_start():
    """T scales with (n/n0)² at a row's speed: the default upper bound is narrowed so that the machine
    moved to 930 rpm keeps T/g <= 100 (150 g at 813 rpm would be 196 g there), and every start runs."""
    base, truth = synthetic_truth()
    data = simulate(truth.with_changes(panel_accel_g=70.0), synthetic_template(), 0.01, 3)
    field = fit_field(base, "panel_accel_g", rows=data.rows)
    assert field.max == pytest.approx(100 / (930 / 813) ** 2, rel=1e-9) and field.min == pytest.approx(50 / 3)
    res = calibrate(base, data, [field, fit_field(base, "m0e_kg_m", rows=data.rows)], starts=4, seed=2)
    assert len(res.starts) == 4 and not any(s.status.startswith(("failed", "skipped")) for s in res.starts), res.starts
    assert not any("failed" in w for w in res.warnings)


def test_an_explicit_bound_no_row_can_reach_is_refused_naming_row_and_speed():
    base, _ = synthetic_truth()
    data = synthetic_template()
    with pytest.raises(CalibrationError, match=r"upper bound 100 cannot be reached: at row \d+ \(930 rpm\)"):
        fit_field(base, "panel_accel_g", (10.0, 100.0), rows=data.rows)
    with pytest.raises(CalibrationError, match=r"lower bound 1e-05 cannot be reached: at row \d+ \(930 rpm\)"):
        fit_field(base, "panel_work_time_s", (1e-5, 0.002), rows=data.rows)
