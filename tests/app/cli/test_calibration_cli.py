"""`flipflow calibrate`: the JSON of the fit, time series as input, bad files exit 2 naming row and column."""

from __future__ import annotations

import json
import math

import numpy as np

from flipflow.core.model import FlipFlowModel
from flipflow.core.scenario import resolve
from flipflow.core.si import rpm_to_rad_s

from tests.app.cli.test_cli import flipflow


def test_calibrate_prints_the_fit_as_json():
    out = flipflow("calibrate", "paper-section4", "--preset", "paper-calibrated", "--fit", "J1_kg_m2=5000:8000",
                   "--fit", "m0e_kg_m", "--starts", "2", "--json")
    assert out.returncode == 0, out.stderr
    body = json.loads(out.stdout)
    assert {"fitted", "correlation", "chi_square", "reduced_chi_square", "rows", "warnings", "params"} <= set(body)
    j1 = body["fitted"]["J1_kg_m2"]
    assert (j1["min"], j1["max"]) == (5000.0, 8000.0) and body["params"]["J1_kg_m2"] == j1["value"]
    assert body["fitted"]["m0e_kg_m"]["min"] == 123.74 / 3
    assert len(body["rows"]) == 18 and {"model", "residual"} <= set(body["rows"][0])
    assert body["chi_square"] < body["start_chi_square"]


def test_calibrate_reads_a_time_series(tmp_path):
    """A loaded machine measured at 760 rpm (displacements): m0e recovered from its rows alone."""
    truth = resolve("paper-calibrated", {"m0e_kg_m": 140.0})
    st = FlipFlowModel(truth).run_steady_state(rpm_to_rad_s(760.0))
    t = np.arange(3000) * (2 * math.pi / st.omega / 500)
    q = st.with_impact.at(t)
    path = tmp_path / "run760.csv"
    path.write_text("t_s,x1_m,y1_m\n" + "".join(f"{a:.17g},{b:.17g},{c:.17g}\n" for a, b, c in zip(t, q[0], q[1])))
    out = flipflow("calibrate", "--series", f"{path}=760:with_impact", "--fit", "m0e_kg_m", "--starts", "1")
    assert out.returncode == 0, out.stderr
    line = next(x for x in out.stdout.splitlines() if x.startswith("m0e_kg_m"))
    assert abs(float(line.split()[1]) - 140.0) < 0.5, out.stdout
    assert "760 y1_amplitude" in " ".join(out.stdout.split())


def test_bad_files_exit_2_naming_row_and_column(tmp_path):
    bad = tmp_path / "bad.csv"
    bad.write_text("speed_rpm,quantity,condition,value,unit\n813,x1_amplitude,empty,2,mm\n813,x1_offset,empty,2,mm/s\n")
    out = flipflow("calibrate", str(bad), "--fit", "J1_kg_m2")
    assert out.returncode == 2
    assert "bad.csv: row 2, column unit: 'mm/s' does not fit x1_offset" in out.stderr
    (tmp_path / "good.csv").write_text("speed_rpm,quantity,condition,value,unit\n813,x1_amplitude,empty,2,mm\n")
    latin = tmp_path / "latin.csv"
    latin.write_bytes("speed_rpm,quantity,condition,value,unit\n813,x1_amplitude,empty,2,mm\n# Größe\n"
                      .encode("latin-1"))
    for args, message in [([str(latin), "--fit", "J1_kg_m2"], "latin.csv: not UTF-8 text"),
                          (["paper-section4", "--fit", "J1_kg_m2=1:x"], "--fit J1_kg_m2: expected FIELD=MIN:MAX"),
                          (["paper-section4", "--fit", "gamma_deg=0:50"], "gamma_deg: bounds 0:50 must satisfy"),
                          (["paper-section4", "--fit", "J1_kg_m2", "--preset", "nope"], "preset: unknown 'nope'"),
                          ([str(tmp_path / "missing.csv"), "--fit", "J1_kg_m2"], "No such file or directory"),
                          (["--series", "run.csv=760:loaded", "--fit", "J1_kg_m2"], "--series expects"),
                          (["paper-section4"], "fit: choose at least one field"),
                          ([str(tmp_path / "good.csv"), "--suggested-fit"], "--suggested-fit: only a built-in")]:
        out = flipflow("calibrate", *args)
        assert out.returncode == 2 and message in out.stderr, (args, out.stderr)
