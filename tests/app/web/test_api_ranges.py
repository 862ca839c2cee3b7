"""GET /api/schema serves each field's design and plausible range; POST /api/solve names what is implausible."""

from __future__ import annotations

import httpx
import pytest

from flipflow.core.ranges import design_ranges
from flipflow.core.scenario import presets

from tests.support.servers import RunningServer


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    srv = RunningServer(tmp_path_factory.mktemp("ranges-data")).start()
    with httpx.Client(base_url=srv.base, timeout=60, headers={"x-flipflow": "1"}) as c:
        yield c
    srv.stop()


def test_the_schema_serves_design_and_plausible_ranges(client):
    doc = client.get("/api/schema").json()
    for name, p in doc["presets"].items():
        want = {k: list(v) for k, v in design_ranges(presets()[name].scenario).items()}
        assert p["design_ranges"] == want
    m1 = next(f for f in doc["fields"] if f["name"] == "m1_kg")
    assert m1["plausible"]["min"] == 1000 and "1–100 t" in m1["plausible"]["reason"]
    k = next(k for k in doc["kpis"] if k["name"] == "floating_accel")
    assert k["unit"] == "g" and k["plausible"]["max"] == 100.0


def test_a_solve_names_implausible_inputs_and_key_figures_in_api_units(client):
    body = client.post("/api/solve", json={"params": {"m1_kg": 1}}).json()
    found = {x["name"]: x for x in body["plausibility"]}
    assert found["m1_kg"] == {"name": "m1_kg", "kind": "field", "value": 1.0, "min": 1000.0, "max": 100000.0,
                              "reason": found["m1_kg"]["reason"]}
    assert found["machine_index"]["kind"] == "key_figure"
    assert found["machine_index"]["value"] == pytest.approx(body["design_checks"]["kpis"]["machine_index"]["value"], rel=1e-12)
    assert found["main_stroke"]["max"] == 40.0  # mm, as the key figure is served
    plain = client.post("/api/solve", json={}).json()
    assert plain["plausibility"] == []
    lo, hi = plain["same_machine_speed_rpm"]
    assert client.post("/api/same-machine", json={"speed_rpm": hi}).status_code == 200
    assert client.post("/api/same-machine", json={"speed_rpm": hi * 1.01}).status_code == 422


def test_a_solve_can_move_the_machine_to_another_speed_in_one_request(client):
    moved = client.post("/api/same-machine", json={"speed_rpm": 900}).json()["params"]
    body = client.post("/api/solve", json={"same_machine_speed_rpm": 900}).json()
    assert body["params"] == moved and body["params"]["panel_accel_g"] == pytest.approx(50 * (900 / 813) ** 2, rel=1e-12)
    plain = client.post("/api/solve", json={"params": moved}).json()
    assert body["with_impact"] == plain["with_impact"]  # the same operating point as the written-out scenario
    r = client.post("/api/solve", json={"same_machine_speed_rpm": 2000})
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "panel_accel_g"
