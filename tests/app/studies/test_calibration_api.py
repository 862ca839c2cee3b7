"""Calibration over HTTP against the real server: preview, fit with progress, result, refusals, limits."""

from __future__ import annotations

import json

import httpx
import pytest

from flipflow.core.measurements import MAX_UPLOAD_BYTES, parse_measurements
from flipflow.core.row_model import simulate
from flipflow.core.scenario import resolve

from flipflow.app.web.routes.scenarios import check_calibrations
from flipflow.app.api.store import ScenarioStore

from tests.support.servers import RunningServer
from tests.support.waiting import wait_until

ROWS = "speed_rpm,quantity,condition,value,unit\n" + "".join(
    f"{n},x1_amplitude,without_impact,1.0,mm\n{n},y1_amplitude,without_impact,1.0,mm\n" for n in (700, 813, 900))


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    srv = RunningServer(tmp_path_factory.mktemp("calibration-data")).start()
    with httpx.Client(base_url=srv.base, timeout=120) as c:
        yield c
    srv.stop()


def synthetic_csv(m0e: float) -> str:
    """The rows as the default preset with m0e changed gives them (no noise, σ 1 %)."""
    truth = resolve(None, {"m0e_kg_m": m0e})
    data = simulate(truth, parse_measurements(ROWS, "synthetic"), relative_noise=0.0)
    lines = ["speed_rpm,quantity,condition,value,unit,sigma"]
    lines += [f"{r.speed_rpm},{r.quantity},{r.condition},{r.value!r},{r.unit},{abs(r.value) * 0.01!r}" for r in data.rows]
    return "\n".join(lines) + "\n"


def test_preview_shows_the_rows_in_si_before_fitting(client):
    r = client.post("/api/calibrations/preview", json={"measurements": {"text": ROWS}})
    assert r.status_code == 200, r.text
    rows = r.json()["rows"]
    assert len(rows) == 6 and rows[0]["value_si"] == pytest.approx(1e-3) and rows[0]["unit_si"] == "m"
    builtin = client.post("/api/calibrations/preview", json={"dataset": "paper-section4"}).json()
    assert len(builtin["rows"]) >= 10


def test_a_refused_preview_names_every_bad_row_up_to_20_then_counts_the_rest(client):
    good = [f"{700 + i},x1_amplitude,without_impact,1.0,mm" for i in range(30)]
    bad = {3, 7, 8} | set(range(10, 31))  # 24 bad rows (1-based): a value that is not a number
    rows = [line.replace(",1.0,", ",abc,") if i in bad else line for i, line in enumerate(good, start=1)]
    r = client.post("/api/calibrations/preview", json={"measurements": {"text": "speed_rpm,quantity,condition,value,unit\n"
                                                                                 + "\n".join(rows) + "\n"}})
    assert r.status_code == 422
    detail = r.json()["detail"]
    assert [(d["row"], d["column"]) for d in detail[:20]] == [(i, "value") for i in sorted(bad)[:20]]
    assert len(detail) == 20 and r.json()["more"] == 4  # the error body's bound: 20 problems, then their count
    assert r.json()["message"].startswith("measurements: 24 bad rows (the first: row 3, column value")
    # a missing column is named, with the columns the header has
    missing = client.post("/api/calibrations/preview", json={"measurements": {"text": "speed_rpm,quantity,condition,value\n"
                                                                                       "813,x1_amplitude,without_impact,1.0\n"}})
    assert missing.status_code == 422 and missing.json()["detail"][0]["column"] == "unit"
    assert missing.json()["message"] == "measurements: column unit: missing from the header (speed_rpm, quantity, condition, value)"


def test_a_fit_streams_progress_and_recovers_the_truth(client):
    body = {"measurements": {"name": "synthetic", "text": synthetic_csv(110.0)},
            "fit": [{"field": "m0e_kg_m"}], "starts": 2, "seed": 1}
    started = client.post("/api/calibrations", json=body)
    assert started.status_code == 200, started.text
    cid = started.json()["id"]
    assert client.post("/api/calibrations", json=body).json()["id"] == cid  # the same request, the same id
    with client.stream("GET", f"/api/calibrations/{cid}/stream") as r:
        lines = [json.loads(x) for x in r.iter_lines() if x]
    assert lines[-1]["kind"] == "done" and any(x["kind"] == "progress" and "chi_square" in x for x in lines)
    result = client.get(f"/api/calibrations/{cid}").json()["result"]
    fitted = result["fitted"]["m0e_kg_m"]
    assert fitted["value"] == pytest.approx(110.0, rel=1e-4) and result["chi_square"] < 1e-6
    assert result["params"]["m0e_kg_m"] == fitted["value"]


def test_bad_files_are_refused_naming_row_and_column(client):
    missing = client.post("/api/calibrations/preview", json={"measurements": {"text": "speed_rpm,quantity\n813,x1_amplitude\n"}})
    assert missing.status_code == 422 and missing.json()["detail"][0]["field"] == "measurements"
    assert missing.json()["detail"][0]["column"] == "condition" and "missing" in missing.json()["message"]
    bad_unit = ROWS.replace("1.0,mm", "1.0,Hz", 1)
    r = client.post("/api/calibrations/preview", json={"measurements": {"text": bad_unit}})
    assert r.status_code == 422 and r.json()["detail"][0]["row"] == 1 and r.json()["detail"][0]["column"] == "unit"
    r = client.post("/api/calibrations", json={"measurements": {"text": ROWS}, "fit": [{"field": "speed_rpm"}]})
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "fit"
    assert client.get("/api/calibrations/ca000000000000000000").status_code == 404


def test_an_upload_beyond_its_limit_answers_413_naming_it(client):
    text = ROWS + "#" * (MAX_UPLOAD_BYTES + 2 * 1024 * 1024)
    r = client.post("/api/calibrations/preview", content=json.dumps({"measurements": {"text": text}}),
                    headers={"content-type": "application/json"})
    assert r.status_code == 413 and "upload_bytes" in r.json()["message"]
    # other requests keep their own, smaller limit
    r = client.post("/api/solve", content=json.dumps({"params": {}, "pad": "x" * 300_000}),
                    headers={"content-type": "application/json"})
    assert r.status_code == 413 and "body_bytes" in r.json()["message"]


def test_a_share_link_carries_the_calibration_and_with_it_the_data_set(client):
    body = {"measurements": {"name": "synthetic", "text": synthetic_csv(115.0)},
            "fit": [{"field": "m0e_kg_m"}], "starts": 1, "seed": 2}
    cid = client.post("/api/calibrations", json=body).json()["id"]
    wait_until(lambda: client.get(f"/api/calibrations/{cid}").json()["status"] != "running", timeout=120,
               what="the fit to finish")
    fitted = client.get(f"/api/calibrations/{cid}").json()["result"]["fitted"]["m0e_kg_m"]["value"]
    view = {"provenance": {"m0e_kg_m": {"value": fitted, "text": "calibrated: to synthetic", "calibration": cid}}}
    saved = client.post("/api/scenarios", json={"params": {"m0e_kg_m": fitted}, "view": view})
    assert saved.status_code == 200, saved.text
    stored = client.get(f"/api/scenarios/{saved.json()['id']}").json()
    link = stored["view"]["provenance"]["m0e_kg_m"]["calibration"]
    dataset = client.get(f"/api/calibrations/{link}").json()["request"]["dataset"]
    assert dataset["name"] == "synthetic" and len(dataset["rows"]) == 6
    bad = client.post("/api/scenarios", json={"params": {}, "view": {"provenance": {"m0e_kg_m": {
        "value": 1.0, "text": "x", "calibration": "ca000000000000000000"}}}})
    assert bad.status_code == 422 and bad.json()["detail"][0]["field"] == "view.provenance.m0e_kg_m.calibration"


def test_a_link_naming_one_calibration_many_times_looks_it_up_once(tmp_path):
    """Each distinct calibration id is looked up once (a view naming one id in thousands of fields cost a
    full record read per field), and only its existence is read."""
    store = ScenarioStore(tmp_path / "scenarios.sqlite3")
    cid = "ca" + "1" * 18
    store.put_calibration(cid, {"fit": []}, {"fitted": {}})
    looked_up: list[str] = []
    has = store.has_calibration
    store.has_calibration = lambda c: looked_up.append(c) or has(c)
    check_calibrations(store, {"provenance": {f"field_{i}": {"calibration": cid} for i in range(500)}})
    assert looked_up == [cid]


def test_an_oversized_view_is_refused_before_its_calibrations_are_looked_up(client):
    view = {"provenance": {f"field_{i}": {"text": "x" * 40, "calibration": "ca000000000000000000"} for i in range(600)}}
    r = client.post("/api/scenarios", json={"params": {}, "view": view})
    assert r.status_code == 413 and r.json()["detail"][0]["field"] == "view", r.text


def test_a_bound_given_alone_is_refused_in_words(client):
    r = client.post("/api/calibrations", json={"measurements": {"text": ROWS}, "fit": [{"field": "m0e_kg_m", "min": 10}]})
    assert r.status_code == 422 and "give both min and max" in r.json()["detail"][0]["reason"]
