"""The service layer against the real server: one schema for every client, metrics, the result cache."""

from __future__ import annotations

import re

import httpx
import pytest

from flipflow.app.api import schemas as S
from flipflow.app.studies.designspace_jobs import LIMITS as STUDY_LIMITS
from flipflow.core.calibration import DEFAULT_SEED, DEFAULT_STARTS, DEFAULT_WIDENING, MAX_STARTS
from flipflow.core.metrics import METRIC_UNITS, METRICS
from flipflow.core.fields import FIELDS
from flipflow.core.model import HARMONICS_CHECKED
from flipflow.core.scenario import NUMERIC_FIELDS, OPTION_FIELDS, field_range, presets
from flipflow.core.study import PAPER_STUDIES

from tests.support.servers import RunningServer
from tests.support.waiting import wait_until

VIEWER_ENV = {"FLIPFLOW_VIEWER_ENABLED": "true", "FLIPFLOW_VIEWER_PORT": "0"}


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    srv = RunningServer(tmp_path_factory.mktemp("service-data"), VIEWER_ENV).start()
    yield srv
    srv.stop()


@pytest.fixture()
def client(server):
    with httpx.Client(base_url=server.base, timeout=60) as c:
        yield c


def metric(client: httpx.Client, name: str) -> float:
    """The value of an unlabelled counter (or the sum over its labels) in GET /metrics."""
    text = client.get("/metrics").text
    values = [float(m.group(1)) for m in re.finditer(rf"^{name}(?:{{[^}}]*}})? (\S+)$", text, re.M)]
    assert values, f"{name} missing from /metrics"
    return sum(values)


def test_schema_serves_every_field_with_its_range_unit_and_help(client):
    doc = client.get("/api/schema").json()
    by_name = {f["name"]: f for f in doc["fields"]}
    assert set(by_name) == set(NUMERIC_FIELDS)
    for name, f in by_name.items():
        assert (f["min"], f["max"]) == field_range(name)
        assert f["unit"] == FIELDS[name].unit and len(f["help"]) > 20 and f["group"] in {g["id"] for g in doc["groups"]}
    assert by_name["k2y_N_per_m"]["log"] and by_name["c1x_N_s_per_m"]["log"] and not by_name["speed_rpm"]["log"]
    assert set(doc["options"]) == set(OPTION_FIELDS)
    assert doc["options"]["excitation"]["values"] == ["unbalance", "constant_force"]
    assert doc["presets"]["paper-printed"]["values"] == presets()["paper-printed"].scenario.model_dump()
    assert doc["presets"]["paper-calibrated"]["provenance"]["speed_rpm"] == "paper"


def test_schema_limits_defaults_and_metrics_come_from_the_models(client):
    doc = client.get("/api/schema").json()
    api, cli = doc["limits"]["api"], doc["limits"]["cli"]
    assert api["sweep_points"] == S.MAX_SWEEP_POINTS == S.SweepRequest.model_json_schema()["properties"]["n_points"]["maximum"]
    assert api["time_points"] == S.MAX_TIME_POINTS and api["body_bytes"] == 256 * 1024
    assert api["study_samples"] == STUDY_LIMITS["study_samples"]
    assert cli["sweep_points"] == 2000 and 4096 in cli["sweep_samples_per_period"]
    sweep = doc["requests"]["sweep"]
    assert sweep["n_points"] == {"default": 200, "min": 2, "max": S.MAX_SWEEP_POINTS}
    assert sweep["samples_per_period"]["values"] == [512, 1024, 2048]
    assert doc["requests"]["time"]["duration_s"]["exclusive_min"] is True
    assert doc["requests"]["checks"]["rubber_height_m"]["default"] == 0.04
    assert [m["name"] for m in doc["metrics"]] == list(METRICS)
    assert all(m["unit"] == METRIC_UNITS[m["name"]] for m in doc["metrics"])
    assert [d["unit"] for d in doc["dofs"]] == ["mm", "mm", "mm", "mm", "rad"]


def test_schema_has_the_paper_studies_harmonics_and_calibration_defaults(client):
    """what the dashboard would otherwise copy: section 5's studies, the checked harmonics, the fit's default bounds"""
    doc = client.get("/api/schema").json()
    studies = {p["name"]: p for p in doc["paper_studies"]}
    assert list(studies) == list(PAPER_STUDIES)
    base = presets()["paper-calibrated"].scenario
    for name, (field, values) in PAPER_STUDIES.items():
        p = studies[name]
        assert p["field"] == field and p["field"] in NUMERIC_FIELDS
        shown = p["values"] if "values" in p else [k * getattr(base, field) for k in p["factors"]]
        assert shown == values(base), name
    assert studies["material_mass"] == {"name": "material_mass", "field": "material_mass_kg", "values": [5000.0, 6000.0, 7000.0], "figure": 14}
    assert studies["material_acceleration"]["factors"] == [0.8, 1.0, 1.2] and studies["material_acceleration"]["figure"] == 16
    assert doc["harmonics_checked"] == list(HARMONICS_CHECKED) == [1, 2, 3]
    assert doc["calibration"]["default_widening"] == DEFAULT_WIDENING == 3.0
    cal = doc["requests"]["calibrations"]
    assert cal["starts"] == {"default": DEFAULT_STARTS, "min": 1, "max": MAX_STARTS}
    assert cal["seed"] == {"default": DEFAULT_SEED, "min": 0, "max": 2**32 - 1}
    grid, mc = doc["requests"]["studies_grid_axis"], doc["requests"]["studies_monte_carlo"]
    assert grid["n"]["min"] == 2 and grid["n"]["max"] == STUDY_LIMITS["grid_points_per_axis"]
    assert mc["n"]["max"] == STUDY_LIMITS["study_samples"] and mc["seed"]["max"] == 2**32 - 1


def test_metrics_are_prometheus_text_with_the_request_counters(client):
    client.get("/healthz")
    r = client.get("/metrics")
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/plain")
    assert re.search(r'^flipflow_requests_total\{method="GET",route="/healthz",status="200"\} [1-9]', r.text, re.M)
    assert "flipflow_request_seconds_bucket{" in r.text
    for name in ("flipflow_cache_hits_total", "flipflow_cache_misses_total", "flipflow_operating_point_solves_total"):
        assert re.search(rf"^{name} ", r.text, re.M), name


def test_an_operating_point_is_computed_once_for_solve_time_and_repeats(client):
    body = {"params": {"material_mass_kg": 6543.0}}
    before = metric(client, "flipflow_operating_point_solves_total")
    hits = metric(client, "flipflow_cache_hits_total")
    first = client.post("/api/solve", json=body)
    assert first.status_code == 200
    assert metric(client, "flipflow_operating_point_solves_total") == before + 1
    again = client.post("/api/solve", json={**body, "checks": {"resonance_margin": 0.05}})
    assert again.status_code == 200 and again.json()["with_impact"] == first.json()["with_impact"]
    with client.stream("POST", "/api/time", json={**body, "duration_s": 0.5}) as r:
        assert r.status_code == 200 and sum(1 for _ in r.iter_lines()) >= 3
    assert metric(client, "flipflow_operating_point_solves_total") == before + 1
    assert metric(client, "flipflow_cache_hits_total") >= hits + 2
    # the margin changes the warnings, not the steady state
    assert len(again.json()["warnings"]) < len(first.json()["warnings"])


def test_a_solve_with_a_viewer_token_updates_that_page_scene_from_the_same_result(client):
    token = client.get("/api/viewer").json()["token"]
    before = metric(client, "flipflow_operating_point_solves_total")
    r = client.post("/api/solve", json={"params": {"speed_rpm": 777.0}, "viewer_token": token})
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["viewer"]["token"] == token and body["viewer"]["revision"] >= 1
    assert metric(client, "flipflow_operating_point_solves_total") == before + 1
    # the scene is built on the viewer's thread after the answer: it arrives with the revision named
    scene = wait_until(lambda: (s := client.get(f"/api/viewer/scene/{token}")).status_code == 200
                       and s.json()["revision"] == body["viewer"]["revision"] and s.json(), timeout=120,
                       what="the solve's 3D scene")
    assert scene["summary"]["speed_rpm"] == 777.0
    # the 3D summary shows the API's numbers, to the last digit
    for case in ("with_impact", "without_impact"):
        for dof in ("x1", "y1", "x2", "y2"):
            assert scene["summary"]["amplitude"][case][f"{dof}_mm"] == body[case][dof]["amplitude_mm"]
        assert scene["summary"]["amplitude"][case]["phi_rad"] == body[case]["phi"]["amplitude_rad"]


def test_a_bad_viewer_token_is_refused_naming_the_field(client):
    r = client.post("/api/solve", json={"viewer_token": "no"})
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "viewer_token"


def test_an_unknown_share_link_answers_an_html_page_that_says_so(client):
    r = client.get("/s/0123456789abcdef0123")
    assert r.status_code == 404 and r.headers["content-type"].startswith("text/html")
    assert "does not exist" in r.text and 'href="/"' in r.text
    assert client.get("/api/scenarios/0123456789abcdef0123").json()["message"].startswith("no stored scenario")


def test_the_model_assumptions_are_a_page_of_the_dashboard(client):
    r = client.get("/model")
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/html")
    assert "<h1>The model and its assumptions</h1>" in r.text
    assert "same machine at another speed" in r.text and "Arc quadrature" in r.text
    assert "MODEL.md" not in r.text


def test_key_figures_carry_value_unit_band_and_status(client):
    body = client.post("/api/solve", json={}).json()
    kpis, checks = body["design_checks"]["kpis"], body["design_checks"]
    schema = {k["name"]: k for k in client.get("/api/schema").json()["kpis"]}
    assert list(kpis) == list(schema) == ["machine_index", "main_stroke", "floating_stroke", "floating_accel",
                                          "foundation_force", "resonance_margin"]
    assert kpis["machine_index"]["value"] == checks["machine_index"]["K"]
    assert kpis["main_stroke"]["value"] == pytest.approx(2 * checks["machine_index"]["amplitude_mm"], rel=1e-12)
    assert kpis["floating_stroke"]["value"] == checks["relative_stroke"]["x2_pp_mm"]
    assert kpis["floating_accel"]["unit"] == "g" and schema["floating_accel"]["bands"]["warn"] == [0.5, 10.0]
    sides = checks["transmitted_force"]["sides"]
    vertical = max(s["vertical_amplitude_N"] for s in sides)
    assert kpis["foundation_force"]["force_kN"] == pytest.approx(vertical / 1e3, rel=1e-12)
    assert kpis["foundation_force"]["value"] == pytest.approx(vertical / (body["excitation_force_N"] / 2), rel=1e-12)
    nearest = min(checks["resonance_margins"], key=lambda r: abs(r["relative_distance"]))
    assert kpis["resonance_margin"]["value"] == abs(nearest["relative_distance"])
    assert (kpis["resonance_margin"]["mode"], kpis["resonance_margin"]["dominant_dof"]) == (4, "phi")
    # the default design: K passes, the φ mode 4.3 % above the speed fails, rocking loads the foundation
    assert [kpis[k]["status"] for k in kpis] == ["pass", "pass", "pass", "pass", "fail", "fail"]
    printed = client.post("/api/solve", json={"preset": "paper-printed"}).json()["design_checks"]["kpis"]
    assert printed["resonance_margin"]["status"] == "fail" and printed["resonance_margin"]["dominant_dof"] == "y2"


def test_key_figure_bands_sent_with_the_solve_set_the_status(client):
    k = 3.277176026881471
    for band, status in (({"pass": [3, 3.1], "warn": [None, None]}, "warn"), ({"pass": [None, 3.2], "warn": [None, 3.5]}, "warn"),
                         ({"pass": [3.3, None], "warn": [3.28, None]}, "fail"), ({"pass": [3, 4], "warn": [2, 5]}, "pass")):
        got = client.post("/api/solve", json={"kpi_bands": {"machine_index": band}}).json()["design_checks"]["kpis"]
        assert got["machine_index"]["value"] == pytest.approx(k, rel=1e-9)
        assert got["machine_index"]["status"] == status and got["machine_index"]["pass"] == band["pass"]
    bad = client.post("/api/solve", json={"kpi_bands": {"nope": {"pass": [1, 2], "warn": [0, 3]}}})
    assert bad.status_code == 422 and bad.json()["detail"][0]["field"] == "kpi_bands.nope"


def test_the_same_machine_at_another_speed_solves_to_what_the_sweep_showed(client):
    moved = client.post("/api/same-machine", json={"speed_rpm": 1000.0})
    assert moved.status_code == 200, moved.text
    body = moved.json()
    p = body["params"]
    assert p["speed_rpm"] == 1000.0
    assert p["panel_accel_g"] == pytest.approx(50.0 * (1000 / 813) ** 2, rel=1e-12)
    assert p["panel_work_time_s"] == pytest.approx(0.001 * 813 / 1000, rel=1e-12)
    assert set(body["changed"]) == {"speed_rpm", "panel_accel_g", "panel_work_time_s"}
    solved = client.post("/api/solve", json={"params": p}).json()
    with client.stream("POST", "/api/sweep", json={"f_min_hz": 1000 / 60, "f_max_hz": 1000 / 60 + 1, "n_points": 2,
                                                   "block": 2}) as r:
        first = next(iter(r.iter_lines()))
    sweep = __import__("json").loads(first)
    for dof in ("x1", "y1", "x2", "y2"):
        amp = solved["with_impact"][dof]["amplitude_mm"]
        assert sweep["with_impact"][f"{dof}_mm"][0] == pytest.approx(amp, abs=1e-3 * amp)
    too_fast = client.post("/api/same-machine", json={"speed_rpm": 3000.0})
    assert too_fast.status_code == 422 and too_fast.json()["detail"][0]["field"] == "panel_accel_g"


def test_the_window_recommends_a_speed_written_out_as_the_same_machine(client):
    w = client.post("/api/window", json={}).json()
    assert w["recommended_rpm"] is not None and w["recommended_params"]["speed_rpm"] == w["recommended_rpm"]
    moved = client.post("/api/same-machine", json={"speed_rpm": w["recommended_rpm"]}).json()["params"]
    assert moved == w["recommended_params"]
    assert len(w["movable"]) == len(w["f_hz"])


def test_follow_streams_are_capped_and_give_their_place_back():
    from flipflow.app.api.errors import ApiError, busy
    from flipflow.app.web.streaming import FollowStreams

    streams = FollowStreams(1, "test")
    first = streams.open(iter([{"kind": "progress"}]), busy)
    with pytest.raises(ApiError) as refused:
        streams.open(iter([]), busy)
    assert refused.value.status == 503 and refused.value.headers["Retry-After"]
    first.slot.release()  # the response ended (or its client went away)
    assert streams.open(iter([]), busy) is not None


def test_an_inverted_key_figure_band_is_refused(client):
    r = client.post("/api/solve", json={"kpi_bands": {"machine_index": {"pass": [5, 3], "warn": [None, None]}}})
    assert r.status_code == 422 and "lower end 5 exceeds the upper end 3" in r.json()["message"]
