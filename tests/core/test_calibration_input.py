"""Measurement files: every bad input is refused naming row, column and reason; time series reduce to rows."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flipflow.core.matrices import DOFS
from flipflow.core.measurements import MAX_UPLOAD_BYTES, MeasurementError, builtin_dataset, parse_measurements, schema
from flipflow.core.time_series import reduce_time_series
from flipflow.core.model import FlipFlowModel
from flipflow.core.scenario import resolve
from flipflow.core.si import rpm_to_rad_s

HEADER = "speed_rpm,quantity,condition,value,unit,sigma\n"
GOOD = "813,x1_amplitude,with_impact,2.3,mm,0.05\n"


@pytest.mark.parametrize("text, row, column, reason", [
    ("speed_rpm,quantity,condition,value\n813,x1_amplitude,with_impact,2.3\n", None, "unit", "missing from the header"),
    (HEADER + GOOD + "813,x9_amplitude,with_impact,2.3,mm,\n", 2, "quantity", "unknown quantity 'x9_amplitude'"),
    (HEADER + "813,x1_stroke_rms,empty,2.3,mm,\n", 1, "quantity", "unknown quantity"),
    (HEADER + "813,x1_offset,with_impact,2.3,mm/s,\n", 1, "unit", "'mm/s' does not fit x1_offset"),
    (HEADER + "813,phi_amplitude,with_impact,2.3,mm,\n", 1, "unit", "use one of rad, mrad"),
    (HEADER + "813,natural_frequency_2,empty,2.3,mm,\n", 1, "unit", "use one of Hz, rpm"),
    (HEADER + GOOD + "813,y1_amplitude,with_impact,nan,mm,\n", 2, "value", "'nan' is not a finite number"),
    (HEADER + "813,y1_amplitude,with_impact,1.2,mm,inf\n", 1, "sigma", "not a finite number"),
    (HEADER + GOOD + "813,x1_stroke,with_impact,4.6,mm,\n", 2, "quantity", "duplicate of row 1"),
    (HEADER + "fast,x1_amplitude,with_impact,2.3,mm,\n", 1, "speed_rpm", "'fast' is not a number"),
    (HEADER + "5000,x1_amplitude,with_impact,2.3,mm,\n", 1, "speed_rpm", "outside the valid range [30, 3000]"),
    (HEADER + "813,x1_amplitude,loaded,2.3,mm,\n", 1, "condition", "unknown condition 'loaded'"),
    (HEADER + "813,x1_change,with_impact,10,%,\n", 1, "condition", "takes condition without_impact"),
    (HEADER + "813,Fx_max_over_P,empty,0.3,-,\n", 1, "condition", "only with condition with_impact"),
    (HEADER + "813,x1_amplitude,with_impact,2.3,mm,0\n", 1, "sigma", "is not positive"),
    (HEADER + "813,x1_amplitude,with_impact,,mm,\n", 1, "value", "empty"),
    ("speed_rpm,quantity,condition,value,unit,sigm\n" + GOOD, 1, "sigm", "unknown column"),
    ("", None, None, "the file is empty"),
    ("\n  \n", None, None, "the file is empty"),
    (HEADER, None, None, "no data rows"),
])
def test_bad_csv_names_row_column_and_reason(text, row, column, reason):
    with pytest.raises(MeasurementError) as err:
        parse_measurements(text, "upload")
    assert (err.value.row, err.value.column) == (row, column)
    assert reason in err.value.reason
    assert str(err.value).startswith(", ".join(p for p in (f"row {row}" if row else "",
                                                            f"column {column}" if column else "") if p))


def test_wrong_encoding_is_refused_and_a_bom_is_not():
    latin1 = (HEADER + "813,x1_amplitude,with_impact,2.3,mm,\n# Messung: Größe\n").encode("latin-1")
    with pytest.raises(MeasurementError, match=r"not UTF-8 text \(byte 0xf6 at offset"):
        parse_measurements(latin1, "upload")
    assert parse_measurements(("\ufeff" + HEADER + GOOD).encode("utf-8"), "upload").rows[0].value == 2.3


def test_upload_above_the_limit_is_refused_naming_it():
    big = (HEADER + GOOD).encode() + b"#" * MAX_UPLOAD_BYTES
    with pytest.raises(MeasurementError, match=f"more than the limit of {MAX_UPLOAD_BYTES} bytes"):
        parse_measurements(big, "upload")


def test_json_rows_are_validated_like_csv():
    rows = parse_measurements('{"rows": [{"speed_rpm": 813, "quantity": "x1_amplitude", "condition": "empty", '
                              '"value": 2.1, "unit": "mm"}]}', "j", "json").rows
    assert rows[0].sigma == pytest.approx(0.042)  # default: 2 % of |value|
    with pytest.raises(MeasurementError) as err:
        parse_measurements('[{"speed_rpm": "813", "quantity": "x1_amplitude", "condition": "empty", "unit": "mm"}]',
                           "j", "json")
    assert (err.value.row, err.value.column, err.value.reason) == (1, "value", "missing")
    with pytest.raises(MeasurementError, match="not JSON"):
        parse_measurements("[{", "j", "json")


def test_units_convert_into_si_at_the_row_speed():
    text = HEADER + "\n".join([
        "600,x1_amplitude,empty,2.0,mm/s,", "600,y1_amplitude,empty,3.0,g,", "600,x2_amplitude_rms,empty,1.0,um,",
        "600,phi_stroke,empty,4.0,mrad,", "600,natural_frequency_phi,empty,900,rpm,", "600,x1_change,empty,12,%,",
        "600,y2_amplitude,empty,0,mm,"])
    rows = parse_measurements(text, "units").rows
    w = rpm_to_rad_s(600)
    si = [r.value * r.factor for r in rows]
    assert si[:6] == pytest.approx([2e-3 / w, 3 * 9.81 / w**2, math.sqrt(2) * 1e-6, 4e-3, 30 * math.pi, 0.12])
    assert rows[6].sigma == 1e-6  # at least 1e-6 of the unit
    preview = parse_measurements(text, "units").preview()
    assert preview["rows"][0]["first_harmonic"] and "first-harmonic approximation" in preview["notes"][0]


def test_builtin_dataset_is_the_consistent_section4_figures():
    rows = builtin_dataset("paper-section4").rows
    assert len(rows) == 18 and {r.speed_rpm for r in rows} == {813.0}
    assert all(r.sigma == pytest.approx(0.02 * abs(r.value)) for r in rows)


def periodic_signal(scenario, speed_rpm: float, periods: float, per_period: int, noise: float, seed: int):
    """t and q (5, n) of the model's steady state with impact over `periods` periods, with noise of
    `noise` × each DOF's amplitude."""
    st = FlipFlowModel(scenario).run_steady_state(rpm_to_rad_s(speed_rpm))
    t = np.arange(int(periods * per_period)) * (2 * math.pi / st.omega / per_period) + 0.0123
    q = st.with_impact.at(t)
    rng = np.random.default_rng(seed)
    amplitude = (q.max(axis=1, keepdims=True) - q.min(axis=1, keepdims=True)) / 2
    return st, t, q + noise * amplitude * rng.standard_normal(q.shape)


def test_time_series_reduces_to_the_statistics_of_the_averaged_period():
    s = resolve("paper-calibrated")
    st, t, q = periodic_signal(s, 813.0, 6.6, 400, 0.005, 3)
    acc = st.with_impact.derivative().derivative().at(t)[1]
    lines = ["t_s,x1_m,phi_rad,y1_m_s2"] + [",".join(f"{v:.17g}" for v in vals) for vals in zip(t, q[0], q[4], acc)]
    rows = reduce_time_series("\n".join(lines), 813.0, "with_impact", "run.csv").rows
    got = {r.quantity: r.value * r.factor for r in rows}
    stats = st.with_impact.stats()
    for dof in ("x1", "phi"):
        scale = stats[dof].amplitude  # 1 % noise averaged over 6 periods, linear interpolation of 400 samples
        for kind in ("amplitude", "offset", "max", "min"):
            assert got[f"{dof}_{kind}"] == pytest.approx(getattr(stats[dof], kind), abs=0.01 * scale)
    assert got["y1_amplitude"] == pytest.approx(stats["y1"].amplitude, rel=1e-3)  # integrated twice
    assert "y1_offset" not in got and "6 periods of x1_m averaged" in rows[0].note


@pytest.mark.parametrize("text, row, column, reason", [
    ("t_s,x1_mm\n0,1\n0.01,2\n", None, "x1_mm", "unknown column"),
    ("t_s,x1_m,x1_m_s\n0,1,1\n0.01,2,2\n", None, "x1_m_s", "a second signal of x1"),
    ("x1_m\n0\n1\n", None, "t_s", "missing from the header"),
    ("t_s,x1_m\n0,1\n0.01,x\n", 2, "x1_m", "'x' is not a number"),
    ("t_s,x1_m\n0,1\n0.01,1\n0.01,1\n", 3, "t_s", "time does not increase"),
    ("t_s,x1_m\n" + "".join(f"{i * 1e-3},0\n" for i in range(20)), None, "t_s", "less than one period"),
    ("t_s,x1_m\n" + "".join(f"{i * 1e-2},0\n" for i in range(30)), None, "t_s", "samples per period"),
])
def test_bad_time_series_is_refused(text, row, column, reason):
    with pytest.raises(MeasurementError) as err:
        reduce_time_series(text, 813.0, "empty", "run.csv")
    assert (err.value.row, err.value.column) == (row, column) and reason in err.value.reason


def test_every_dof_has_its_quantities():
    text = HEADER + "".join(f"813,{d}_{k},empty,1,{'rad' if d == 'phi' else 'mm'},\n"
                            for d in DOFS for k in ("amplitude", "offset", "max", "min"))
    assert len(parse_measurements(text, "all").rows) == 20


def test_time_series_speed_and_condition_are_checked():
    text = "t_s,x1_m\n0,1\n0.01,2\n"
    for speed, condition, column, reason in [(5000.0, "empty", "speed_rpm", "outside the valid range [30, 3000]"),
                                             ("fast", "empty", "speed_rpm", "'fast' is not a number"),
                                             (813.0, "loaded", "condition", "unknown condition 'loaded'")]:
        with pytest.raises(MeasurementError) as err:
            reduce_time_series(text, speed, condition, "run.csv")
        assert (err.value.row, err.value.column) == (None, column) and reason in err.value.reason


def test_schema_names_the_limit_and_the_vocabulary():
    s = schema()
    assert s["max_upload_bytes"] == MAX_UPLOAD_BYTES == 8 * 1024 * 1024
    assert s["conditions"] == ["with_impact", "without_impact", "empty"] and "g" in s["units"]["acceleration"]
    assert s["builtin_datasets"] == ["paper-section4"]
