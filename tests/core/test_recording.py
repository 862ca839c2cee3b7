"""Every bad recording and sensor map gets its error, naming the row and the column (or the field)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from flipflow.core.orbits import process_recording
from flipflow.core.recording import (RecordingError, RecordingLimits, parse_recording, parse_sensor_map)
from flipflow.core.scenario import example_scenario
from tests.core.test_orbits import ellipse_recording

TEXT, MAP = ellipse_recording(seconds=4.0, snr_db=40)
SENSORS = parse_sensor_map(MAP)


def lines():
    return TEXT.splitlines()


def refused(text, sensors=SENSORS, fmt="csv", limits=None, process=False) -> RecordingError:
    with pytest.raises(RecordingError) as info:
        kw = {"limits": limits} if limits else {}
        rec = parse_recording(text, "rec.csv", sensors, fmt, **kw)
        if process:
            process_recording(rec, sensors, example_scenario(), model=False)
    return info.value


def edited(row: int, column: int, value: str) -> str:
    """TEXT with data row `row` (1-based), column index `column` replaced."""
    out = lines()
    cells = out[row].split(",")
    cells[column] = value
    out[row] = ",".join(cells)
    return "\n".join(out)


def test_a_good_recording_parses_with_its_rate_and_hash():
    rec = parse_recording(TEXT, "rec.csv", SENSORS)
    assert rec.sample_rate_hz == pytest.approx(1000.0)
    assert len(rec.sha256) == 64 and rec.warnings == ()


def test_a_duplicated_time_names_the_row():
    e = refused(edited(10, 0, lines()[9].split(",")[0]))
    assert (e.row, e.column) == (10, "time_s") and "duplicated" in e.reason


def test_a_time_going_backwards_names_the_row():
    e = refused(edited(10, 0, lines()[8].split(",")[0]))  # row 10 gets row 8's time
    assert (e.row, e.column) == (10, "time_s") and "goes back" in e.reason


def test_nan_and_text_name_the_row_and_column():
    e = refused(edited(7, 2, "nan"))
    assert (e.row, e.column) == (7, "ay") and "finite" in e.reason
    e = refused(edited(8, 1, "abc"))
    assert (e.row, e.column) == (8, "ax") and "not a number" in e.reason
    e = refused(edited(9, 1, ""))
    assert (e.row, e.column) == (9, "ax") and e.reason == "empty"


def test_a_channel_named_twice_in_the_header_or_the_map():
    out = lines()
    out[0] = out[0].replace("ay", "ax")
    e = refused("\n".join(out))
    assert e.column == "ax" and "twice" in e.reason
    doc = {"sensors": [MAP["sensors"][0], {**MAP["sensors"][0], "name": "s2"}]}
    with pytest.raises(RecordingError) as info:
        parse_sensor_map(doc)
    assert "named twice" in info.value.reason and info.value.column == "sensors"


def test_a_channel_the_map_names_but_the_recording_lacks():
    doc = {"sensors": [{**MAP["sensors"][0], "channels": {"x": "ax", "y": "az"}}]}
    e = refused(TEXT, parse_sensor_map(doc))
    assert e.column == "az" and "not in the recording" in e.reason


def test_a_sampling_rate_below_8_times_the_third_harmonic():
    text, sensors = ellipse_recording(fs=250.0, seconds=4.0, snr_db=40)
    e = refused(text, parse_sensor_map(sensors), process=True)
    assert e.column == "time_s" and "8 × the third harmonic" in e.reason


def test_fewer_than_10_periods_in_a_segment():
    text, sensors = ellipse_recording(seconds=0.6, snr_db=40)
    e = refused(text, parse_sensor_map(sensors), process=True)
    assert e.column == "time_s" and "at least 10 are needed" in e.reason


def test_clipping_is_a_warning():
    out = lines()
    y = np.array([float(r.split(",")[1]) for r in out[1:]])
    top = float(np.quantile(y, 0.9))
    body = [",".join([c[0], f"{min(float(c[1]), top):.9g}", c[2]]) for c in (r.split(",") for r in out[1:])]
    rec = parse_recording("\n".join([out[0], *body]), "rec.csv", SENSORS)
    assert len(rec.warnings) == 1 and "channel ax is flat at its maximum" in rec.warnings[0]


def test_the_limits_are_named():
    e = refused(TEXT, limits=RecordingLimits(1000, 16, 600))
    assert "max_bytes" in e.reason
    e = refused(TEXT, limits=RecordingLimits(10**9, 1, 600))
    assert "max_channels" in e.reason
    e = refused(TEXT, limits=RecordingLimits(10**9, 16, 1.0))
    assert "max_duration_s" in e.reason and e.column == "time_s"


def test_sensor_map_fields_are_named():
    for change, field in (({"frame": "middle"}, "sensors[0].frame"), ({"unit": "furlong"}, "sensors[0].unit"),
                          ({"x_m": 99}, "sensors[0].x_m"), ({"name": "x1"}, "sensors[0]")):
        with pytest.raises(RecordingError) as info:
            parse_sensor_map({"sensors": [{**MAP["sensors"][0], **change}]})
        assert info.value.column == field, change
    with pytest.raises(RecordingError) as info:
        parse_sensor_map("{not json")
    assert "not JSON" in info.value.reason


def test_ndjson_is_read_like_csv_and_its_errors_name_the_row():
    header = lines()[0].split(",")
    rows = [dict(zip(header, map(float, r.split(",")))) for r in lines()[1:]]
    text = "\n".join(json.dumps(r) for r in rows)
    a = parse_recording(text, "rec.ndjson", SENSORS, "ndjson")
    b = parse_recording(TEXT, "rec.csv", SENSORS)
    assert np.array_equal(a.channels["ax"], b.channels["ax"])
    rows[4]["ay"] = "x"
    e = refused("\n".join(json.dumps(r) for r in rows), fmt="ndjson")
    assert (e.row, e.column) == (5, "ay")
    del rows[4]["ay"]
    e = refused("\n".join(json.dumps(r) for r in rows), fmt="ndjson")
    assert (e.row, e.column, e.reason) == (5, "ay", "missing")


def test_a_recording_without_time_or_with_a_gap():
    e = refused(TEXT.replace("time_s", "t"))
    assert e.column == "time_s" and "missing" in e.reason
    e = refused(TEXT.replace(",", ";"))
    assert "separated by ';'" in e.reason
    out = lines()
    del out[100:110]
    e = refused("\n".join(out))
    assert e.column == "time_s" and e.row == 100 and "gap" in e.reason  # the first row after the gap



@pytest.mark.parametrize("cell", ["4_5", "٤٥"])
def test_a_number_cell_must_be_plain_ascii(cell):
    e = refused(edited(12, 1, cell))
    assert (e.row, e.column) == (12, lines()[0].split(",")[1]) and "is not a number" in e.reason


def test_a_deeply_nested_ndjson_row_is_refused_naming_it():
    header = lines()[0].split(",")
    first = json.dumps(dict(zip(header, map(float, lines()[1].split(",")))))
    e = refused(first + "\n" + "[" * 100_000 + "]" * 100_000 + "\n", fmt="ndjson")
    assert e.row == 2 and "nested too deeply" in e.reason
