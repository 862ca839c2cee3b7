"""The web service against the real uvicorn server on a free loopback port."""

from __future__ import annotations

import json

import httpx
import numpy as np
import pytest

from flipflow.app.api.serialize import solve_json
from flipflow.core.impact import MAX_PANELS_PER_LAUNCH
from flipflow.core.model import FlipFlowModel
from flipflow.core.scenario import resolve

from tests.support.core_support import REFUSED_BY_QUADRATURE
from tests.support.servers import RunningServer
from tests.support.waiting import wait_until


def strict_json(text: str):
    """Parse JSON refusing NaN and infinity literals."""
    def refuse(name: str):
        raise AssertionError(f"non-finite literal {name} in response")
    return json.loads(text, parse_constant=refuse)


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    srv = RunningServer(tmp_path_factory.mktemp("api-data")).start()
    yield srv
    srv.stop()


@pytest.fixture()
def client(server):
    with httpx.Client(base_url=server.base, timeout=60) as c:
        yield c


def ndjson_lines(client: httpx.Client, path: str, body: dict) -> list[dict]:
    """Every NDJSON line of a streamed POST."""
    with client.stream("POST", path, json=body) as r:
        assert r.status_code == 200, r.read()
        assert r.headers["content-type"].startswith("application/x-ndjson")
        return [strict_json(line) for line in r.iter_lines() if line]


def test_healthz(client):
    assert client.get("/healthz").json() == {"status": "ok"}


def test_presets_carry_values_and_provenance(client):
    body = client.get("/api/presets").json()
    assert body["default"] == "paper-calibrated"
    names = {p["name"] for p in body["presets"]}
    assert names == {"paper-calibrated", "paper-printed"}
    for p in body["presets"]:
        assert set(p["params"]) == set(p["provenance"])
        assert all(v.split(":")[0] in {"paper", "assumed", "calibrated"} for v in p["provenance"].values())
    assert body["fields"]["gamma_deg"]["min"] == 0 and body["fields"]["gamma_deg"]["max"] == 45
    assert body["fields"]["mass_placement"]["choices"] == ["floating", "split", "main", "none"]


def test_solve_equals_core(client):
    r = client.post("/api/solve", json={"params": {"binding_coefficient": 0.3}})
    assert r.status_code == 200
    api = strict_json(r.text)
    core = solve_json(FlipFlowModel(resolve(None, {"binding_coefficient": 0.3})).run_solve(), "paper-calibrated")
    assert api["with_impact"] == core["with_impact"]
    assert api["impact_force"] == core["impact_force"]
    assert api["natural_frequencies_hz"] == core["natural_frequencies_hz"]
    assert api["provenance"]["binding_coefficient"] == "user"
    assert api["provenance"]["speed_rpm"] == "paper"


def test_solve_default_matches_reference_figures(client):
    body = client.post("/api/solve", json={}).json()
    assert body["excitation_force_N"] == pytest.approx(896909.1174535672, rel=1e-9)
    assert body["without_impact"]["x1"]["amplitude_mm"] == pytest.approx(2.3000583263941965, rel=1e-6)
    assert body["with_impact"]["x1"]["offset_mm"] == pytest.approx(12.248488938512308, rel=1e-4)
    assert body["impact_feedback"] == {"method": "none", "iterations": 0}
    assert len(body["period"]["t_s"]) == 256
    assert any("phi" in w for w in body["warnings"])


@pytest.mark.parametrize("body, field", [
    ({"params": {"gamma_deg": 50}}, "gamma_deg"),
    ({"params": {"m1_kg": -5}}, "m1_kg"),
    ({"params": {"speed_rpm": "fast"}}, "speed_rpm"),
    ({"params": {"no_such_field": 1}}, "no_such_field"),
    ({"params": {"mass_placement": "roof"}}, "mass_placement"),
    ({"params": {"centroid_angle_deg": 80}}, "centroid_angle_deg"),
    ({"preset": "nope"}, "preset"),
    ({"unexpected": 1}, "unexpected"),
])
def test_solve_rejects_bad_input_naming_the_field(client, body, field):
    r = client.post("/api/solve", json=body)
    assert r.status_code == 422
    err = strict_json(r.text)
    assert field in err["message"]
    assert any(d["field"] == field for d in err["detail"])


@pytest.mark.parametrize("literal", ["NaN", "Infinity", "-Infinity", "1e999"])
def test_non_finite_literals_are_refused(client, literal):
    r = client.post("/api/solve", content='{"params": {"speed_rpm": %s}}' % literal,
                    headers={"content-type": "application/json"})
    assert r.status_code == 422
    assert "speed_rpm" in r.json()["message"]


def test_input_the_quadrature_refuses_answers_422_naming_the_reason(live_server):
    """A schema-valid scenario whose flight phase ω·t2 needs more than 200 panels of 300 rad
    (core.impact.QuadratureTooLarge, see test_core_branches.py): /api/solve refuses it with the reason;
    a sweep refuses it before streaming when its first block is refused, and ends with an error line
    when only a later block is."""
    params = REFUSED_BY_QUADRATURE
    with httpx.Client(base_url=live_server, timeout=60) as c:
        r = c.post("/api/solve", json={"params": params})
        assert r.status_code == 422, r.text
        err = strict_json(r.text)
        reason = f"more than {MAX_PANELS_PER_LAUNCH} quadrature panels; the impact force cannot be resolved"
        assert err["detail"] == [{"field": "scenario", "reason": err["detail"][0]["reason"]}]
        assert reason in err["detail"][0]["reason"] and "314.159 rad/s" in err["detail"][0]["reason"]
        assert reason in err["message"]
        r = c.post("/api/sweep", json={"params": params, "f_min_hz": 45, "f_max_hz": 50, "n_points": 2})
        assert r.status_code == 422 and reason in r.json()["detail"][0]["reason"]
        lines = ndjson_lines(c, "/api/sweep", {"params": params, "f_min_hz": 10, "f_max_hz": 50, "n_points": 5,
                                               "block": 1})
        assert "f_hz" in lines[0] and lines[0]["f_hz"] == [10.0]
        assert reason in lines[-1]["error"]


def test_sweep_streams_blocks_one_by_one(live_server_factory):
    """The first block reaches the client while the sweep still computes: with one heavy slot, a second
    heavy request is refused (503) then; once the stream is read to its end the slot is free again."""
    base = live_server_factory({"FLIPFLOW_HEAVY_CONCURRENCY": "1"})
    with httpx.Client(base_url=base, timeout=60) as c:
        # a short sweep first: after a fresh install the first one also compiles the kernels
        ndjson_lines(c, "/api/sweep", {"f_min_hz": 5, "f_max_hz": 10, "n_points": 2, "block": 1})
        with c.stream("POST", "/api/sweep", json={"f_min_hz": 1, "f_max_hz": 60, "n_points": 600, "block": 10}) as r:
            assert r.status_code == 200 and r.headers["content-type"].startswith("application/x-ndjson")
            lines = r.iter_lines()
            first = strict_json(next(lines))
            busy = c.post("/api/sweep", json={"n_points": 2})
            assert busy.status_code == 503, "the first block must arrive before the sweep has finished"
            rest = [strict_json(line) for line in lines if line]
        blocks = [first] + [line for line in rest if "f_hz" in line]
        assert len(blocks) == 60
        assert sum(len(b["f_hz"]) for b in blocks) == 600
        assert set(blocks[0]["with_impact"]) == {"x1_mm", "y1_mm", "x2_mm", "y2_mm", "phi_rad"}
        done = rest[-1]
        assert done["done"] is True and len(done["natural_frequencies_hz"]) == 5
        wait_until(lambda: c.post("/api/sweep", json={"n_points": 2}).status_code == 200, timeout=30,
                   what="the heavy slot freed after the stream")


def test_sweep_numbers_equal_core(client):
    lines = ndjson_lines(client, "/api/sweep", {"f_min_hz": 5, "f_max_hz": 20, "n_points": 4, "block": 4})
    model = FlipFlowModel(resolve())
    ref = model.run_sweep(2 * np.pi * np.linspace(5, 20, 4))
    assert lines[0]["with_impact"]["x2_mm"] == pytest.approx((ref.amplitude_with[2] * 1e3).tolist(), rel=1e-12)


@pytest.mark.parametrize("samples", [512, 1024])
def test_sweep_samples_per_period_reaches_the_core(client, samples):
    lines = ndjson_lines(client, "/api/sweep", {"f_min_hz": 5, "f_max_hz": 20, "n_points": 4, "block": 4,
                                                "samples_per_period": samples})
    ref = FlipFlowModel(resolve(), samples).run_sweep(2 * np.pi * np.linspace(5, 20, 4))
    assert lines[0]["with_impact"]["y2_mm"] == pytest.approx((ref.amplitude_with[3] * 1e3).tolist(), rel=1e-12)
    fine = FlipFlowModel(resolve()).run_sweep(2 * np.pi * np.linspace(5, 20, 4))
    assert lines[0]["with_impact"]["y2_mm"] != pytest.approx((fine.amplitude_with[3] * 1e3).tolist(), rel=1e-12)


def test_the_default_sweep_reaches_past_the_3x_crossings_the_checks_flag(client):
    """f_max_hz left out: SWEEP_SPAN_OF_SPEED (3.3) × n/60, past the mode 7.3 % above 3n on the default preset."""
    body = client.post("/api/solve", json={}).json()
    n_hz = body["operating_frequency_hz"]
    flagged = [c for c in body["design_checks"]["campbell"]["crossings"] if c["harmonic"] == 3 and c["flagged"]]
    lines = ndjson_lines(client, "/api/sweep", {"n_points": 4, "block": 4, "with_impact": False})
    f = lines[0]["f_hz"]
    assert f[0] == 1.0 and f[-1] == pytest.approx(3.3 * n_hz, rel=1e-12)
    assert flagged and all(c["natural_frequency_hz"] < f[-1] for c in flagged)
    # the schema serves the multiple (the dashboard shows the default from it); a given f_max_hz is kept
    assert client.get("/api/schema").json()["requests"]["sweep"]["f_max_hz"] | {"help": ""} == \
        {"default": None, "min": 0.1, "max": 200, "of_speed": 3.3, "help": ""}
    given = ndjson_lines(client, "/api/sweep", {"f_max_hz": 30, "n_points": 4, "block": 4, "with_impact": False})
    assert given[0]["f_hz"][-1] == pytest.approx(30, rel=1e-12)
    assert client.post("/api/sweep", json={"f_min_hz": 50}).status_code == 422  # above the default 44.7 Hz


def test_sweep_rejects_unbounded_requests(client):
    assert client.post("/api/sweep", json={"n_points": 100000}).status_code == 422
    assert client.post("/api/sweep", json={"f_min_hz": 10, "f_max_hz": 5}).status_code == 422


def test_time_response_streams_transient_and_period(client):
    lines = ndjson_lines(client, "/api/time", {"duration_s": 2.0, "samples_per_period": 32, "chunk_points": 300})
    kinds = [l["kind"] for l in lines]
    assert kinds[0] == "meta" and kinds[-1] == "done" and "steady_period" in kinds
    transient = [l for l in lines if l["kind"] == "transient"]
    assert len(transient) > 1
    n = sum(len(l["t_s"]) for l in transient)
    assert n == lines[0]["n_points"]
    first = transient[0]
    assert first["t_s"][0] == 0.0
    for case in ("without_impact", "with_impact"):
        assert all(abs(first[case][k][0]) < 1e-9 for k in first[case]), "starts from rest"


def test_time_response_is_bounded(client):
    r = client.post("/api/time", json={"duration_s": 60, "samples_per_period": 512})
    assert r.status_code == 422 and "duration_s" in r.json()["message"]


def test_study_streams_one_line_per_value(client):
    lines = ndjson_lines(client, "/api/study", {"field": "material_mass_kg", "values": [5000, 7000], "n_points": 10})
    assert [l["value"] for l in lines[:-1]] == [5000, 7000]
    assert lines[-1]["done"] is True
    assert lines[1]["amplitude_change"]["x2"] > lines[0]["amplitude_change"]["x2"]


def test_list_items_and_cross_field_limits_are_named(client):
    r = client.post("/api/study", json={"field": "material_mass_kg", "values": [5000, "a"]})
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "values[1]"
    r = client.post("/api/window", json={"main_amplitude_min_mm": 6, "main_amplitude_max_mm": 2})
    assert r.status_code == 422 and r.json()["detail"] == [
        {"field": "main_amplitude_max_mm", "reason": "must not be below main_amplitude_min_mm (6)"}]
    r = client.post("/api/solve", content=b"{bad", headers={"content-type": "application/json"})
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "body"


def test_study_validates_field_and_values(client):
    assert client.post("/api/study", json={"field": "mass_placement", "values": [1]}).status_code == 422
    r = client.post("/api/study", json={"field": "gamma_deg", "values": [10, 99]})
    assert r.status_code == 422 and "gamma_deg" in r.json()["message"]


def test_springs_calculator(client):
    body = client.post("/api/springs", json={}).json()
    assert body["kx_one_kN_per_m"] == pytest.approx(285.36, abs=0.005)
    assert body["ky_one_kN_per_m"] == pytest.approx(2331.5, abs=0.05)
    shore = client.post("/api/springs", json={"shore_hs": 50, "count": 12}).json()
    assert shore["kx_one_kN_per_m"] == pytest.approx(289.0, abs=0.05)
    assert shore["k2x_N_per_m"] == pytest.approx(12 * shore["kx_one_kN_per_m"] * 1e3)
    assert client.post("/api/springs", json={"h_mm": 0}).status_code == 422


def test_springs_matched_to_a_shear_stiffness(client):
    """match_k2x_N_per_m: the count of the given blocks nearest to it, then eq 4 solved for a (0.1 mm)."""
    k2x = client.post("/api/solve", json={}).json()["params"]["k2x_N_per_m"]
    body = client.post("/api/springs", json={"match_k2x_N_per_m": k2x}).json()
    assert (body["count"], body["a_mm"]) == (12, 246.0)  # round(3.511e6 / 285.36e3) = 12 blocks, a 240 → 246 mm
    assert body["k2x_N_per_m"] == pytest.approx(k2x, rel=2e-4)  # a rounded to 0.1 mm
    one = client.post("/api/springs", json={"a_mm": 246.0, "count": 12}).json()
    assert one["k2x_N_per_m"] == body["k2x_N_per_m"] and one["k2y_N_per_m"] == body["k2y_N_per_m"]
    assert client.post("/api/springs", json={"match_k2x_N_per_m": 0}).status_code == 422


def test_scenario_ids_are_content_hashes(client):
    a = client.post("/api/scenarios", json={"params": {"speed_rpm": 900}, "title": "A", "view": {"units": {"len": "mm"}}}).json()
    b = client.post("/api/scenarios", json={"params": {"speed_rpm": 900.0}, "title": "A", "view": {"units": {"len": "mm"}}}).json()
    c = client.post("/api/scenarios", json={"params": {"speed_rpm": 900}, "title": "B", "view": {"units": {"len": "mm"}}}).json()
    assert a == b and a["id"] != c["id"] and a["url"] == f"/s/{a['id']}"
    stored = client.get(f"/api/scenarios/{a['id']}").json()
    assert stored["params"]["speed_rpm"] == 900 and stored["view"] == {"units": {"len": "mm"}}
    assert stored["params"]["gamma_deg"] == 22.0, "stored params are resolved"
    page = client.get(a["url"])
    assert page.status_code == 200 and "text/html" in page.headers["content-type"]


@pytest.mark.parametrize("sid", ["0123456789abcdef0123", "xyz", "..%2f..%2fetc", "A" * 20])
def test_unknown_or_malformed_scenario_ids_are_404(client, sid):
    assert client.get(f"/api/scenarios/{sid}").status_code == 404
    assert client.get(f"/s/{sid}").status_code == 404


def test_share_survives_restart(tmp_path):
    first = RunningServer(tmp_path).start()
    try:
        saved = httpx.post(first.base + "/api/scenarios", json={"params": {"material_mass_kg": 5000}}).json()
    finally:
        first.stop()
    second = RunningServer(tmp_path).start()
    try:
        got = httpx.get(second.base + f"/api/scenarios/{saved['id']}")
        assert got.status_code == 200 and got.json()["params"]["material_mass_kg"] == 5000
    finally:
        second.stop()


def test_body_size_is_limited(client):
    big = {"params": {}, "title": "x", "view": {"blob": "a" * 400_000}}
    assert client.post("/api/scenarios", json=big).status_code == 413


def test_security_headers(client):
    r = client.get("/")
    assert r.headers["x-content-type-options"] == "nosniff"
    assert "frame-ancestors 'self'" in r.headers["content-security-policy"]


def test_plotly_is_served_locally(client):
    r = client.get("/vendor/plotly.min.js")
    assert r.status_code == 200 and len(r.content) > 1_000_000


def test_plotly_is_sent_gzipped_to_a_browser_that_accepts_it(client):
    zipped = client.get("/vendor/plotly.min.js", headers={"Accept-Encoding": "gzip"})
    plain = client.get("/vendor/plotly.min.js", headers={"Accept-Encoding": "identity"})
    assert zipped.headers["content-encoding"] == "gzip" and "content-encoding" not in plain.headers
    assert zipped.content == plain.content  # the same script once decoded
    assert zipped.num_bytes_downloaded < 0.4 * plain.num_bytes_downloaded  # 4.8 MB -> about 1.4 MB


def test_openapi_documents_every_endpoint(client):
    paths = client.get("/openapi.json").json()["paths"]
    for p in ["/api/presets", "/api/solve", "/api/sweep", "/api/time", "/api/study", "/api/springs",
              "/api/scenarios", "/api/scenarios/{sid}", "/healthz", "/api/viewer"]:
        assert p in paths
