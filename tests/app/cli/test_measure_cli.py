"""`flipflow measure` prints the issue's JSON keys; `flipflow calibrate --recording` recovers two changed
fields of a machine from its (model-generated, noisy) recording within 3 standard errors; bad files
exit 2 naming the row and the column."""

from __future__ import annotations

import json

import pytest

from flipflow.app.cli.commands import main
from flipflow.core.recording_example import generate_example
from flipflow.core.scenario import example_scenario

ORBIT_KEYS = {"stroke_mm", "angle_deg", "angle_from_horizontal_deg", "minor_mm", "peak_accel_g", "x_amplitude_mm",
              "y_amplitude_mm"}
CHANGED = {"k2x_N_per_m": 1.12, "J1_kg_m2": 0.92}  # the truth: the default machine with these factors


def write(folder, scenario=None, seed=23):
    text, sensors, _ = generate_example(scenario, seed=seed)
    rec, smap = folder / "rec.csv", folder / "sensors.json"
    rec.write_text(text)
    smap.write_text(json.dumps(sensors))
    return str(rec), str(smap)


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def test_measure_json_has_the_issue_keys(tmp_path, capsys):
    rec, smap = write(tmp_path)
    code, out, _ = run(capsys, "measure", rec, "--sensors", smap, "--json")
    assert code == 0
    body = json.loads(out)
    assert set(body) >= {"segments", "warnings"}
    assert [round(s["speed_rpm"]) for s in body["segments"]] == [600, 650, 700, 750, 813]
    seg = body["segments"][-1]
    assert set(seg) >= {"speed_rpm", "start_s", "end_s", "sensors"}
    for sensor in seg["sensors"].values():
        assert set(sensor) >= ORBIT_KEYS | {"snr_db", "model", "model_without_impact"}
        assert set(sensor["model"]) == ORBIT_KEYS == set(sensor["model_without_impact"])
        assert 0 <= sensor["angle_deg"] < 180
        assert sensor["stroke_mm"] == pytest.approx(sensor["model"]["stroke_mm"], rel=0.01)


def test_measure_text_and_a_bad_file(tmp_path, capsys):
    rec, smap = write(tmp_path)
    code, out, _ = run(capsys, "measure", rec, "--sensors", smap, "--set", "gamma_deg=20")
    assert code == 0 and "segment 5" in out and "rocking (discharge_left − feed_left)" in out
    lines = (tmp_path / "rec.csv").read_text().splitlines()
    lines[3] = lines[3].replace(lines[3].split(",")[2], "nan", 1)
    (tmp_path / "bad.csv").write_text("\n".join(lines))
    code, _, err = run(capsys, "measure", str(tmp_path / "bad.csv"), "--sensors", smap)
    assert code == 2 and "bad.csv: row 3, column ch2" in err


def test_calibrate_from_a_recording_recovers_two_changed_fields(tmp_path, capsys):
    base = example_scenario()
    truth = base.with_changes(**{k: getattr(base, k) * f for k, f in CHANGED.items()})
    rec, smap = write(tmp_path, truth, seed=5)
    code, out, err = run(capsys, "calibrate", "--recording", rec, "--sensors", smap, "--fit", "k2x_N_per_m",
                         "--fit", "J1_kg_m2", "--starts", "1", "--json")
    assert code == 0, err
    result = json.loads(out)
    assert len(result["rows"]) == 5 * 4 * 4  # segments × sensors × (stroke, angle, x and y amplitude)
    assert result["reduced_chi_square"] < 3  # the fit's σ are honest
    for name in CHANGED:
        fitted = result["fitted"][name]
        assert abs(fitted["value"] - getattr(truth, name)) < 3 * fitted["stderr"], (name, fitted)
        assert abs(fitted["value"] - getattr(base, name)) > 10 * fitted["stderr"]  # it moved, and far
