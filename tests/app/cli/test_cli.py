"""The flipflow command: solve (table and JSON), sweep CSV, springs, bad input exits 2."""

from __future__ import annotations

import csv
import json

import httpx
import pytest

from tests.support.cli_support import flipflow


def test_solve_json_is_the_api_json(live_server):
    out = flipflow("solve", "--json", "--set", "binding_coefficient=0.3", "--set", "mass_placement=split")
    assert out.returncode == 0, out.stderr
    cli = json.loads(out.stdout)
    api = httpx.post(live_server + "/api/solve",
                     json={"params": {"binding_coefficient": 0.3, "mass_placement": "split"}}, timeout=60).json()
    assert cli == api


def test_solve_table_shows_the_headline():
    out = flipflow("solve", "--preset", "paper-printed")
    assert out.returncode == 0
    assert "13.709" in out.stdout and "warning: mode 5 (y2) lies 1.2 % above the operating speed" in out.stdout


@pytest.mark.parametrize("args, message", [
    (["solve", "--set", "gamma_deg=50"], "gamma_deg: 50 is outside the valid range [0, 45]"),
    (["solve", "--set", "speed_rpm=fast"], "speed_rpm: 'fast' is not a number"),
    (["solve", "--set", "nonsense=1"], "nonsense: unknown field"),
    (["solve", "--preset", "nope"], "preset: unknown 'nope'"),
    (["sweep", "--points", "1"], "--points"),
    (["springs", "--h-mm", "0"], "h_mm"),
    (["study", "--grid", "gamma_deg=0:90:3"], "gamma_deg"),
    (["sweep", "--f-min", "1e-9"], "--f-min"),
    (["serve", "--port", "0"], "port: Input should be greater than or equal to 1"),
    (["study", "--grid", "speed_rpm=100:200:x"], "--grid speed_rpm: 'x' is not an integer"),
    (["sweep", "--points", "5", "--csv", "/nonexistent-dir/f.csv"], "No such file or directory: /nonexistent-dir/f.csv"),
])
def test_bad_input_names_the_field_and_exits_2(args, message):
    out = flipflow(*args)
    assert out.returncode == 2
    assert message in out.stderr


def test_sweep_writes_csv(tmp_path):
    path = tmp_path / "curves.csv"
    out = flipflow("sweep", "--f-min", "5", "--f-max", "20", "--points", "7", "--csv", str(path))
    assert out.returncode == 0, out.stderr
    rows = list(csv.reader(path.open()))
    assert rows[0][0] == "f_hz" and "x2_mm_with" in rows[0] and len(rows) == 8
    assert float(rows[1][0]) == 5.0


def test_springs_prints_the_paper_case():
    out = flipflow("springs", "--json")
    body = json.loads(out.stdout)
    assert round(body["kx_one_kN_per_m"], 2) == 285.36 and round(body["ky_one_kN_per_m"], 1) == 2331.5


def test_study_runs_a_small_grid():
    out = flipflow("study", "--grid", "speed_rpm=700:900:3", "--grid", "binding_coefficient=0.1:0.3:2", "--json")
    assert out.returncode == 0, out.stderr
    body = json.loads(out.stdout)
    assert body["samples"] == 6 and body["executor"] == "local"
