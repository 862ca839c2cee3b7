"""Recordings over HTTP against the real server: the example uploaded and processed, stored once (orbits
and the recording's hash, not the samples), fetched by id; bad recordings and limits refused by name."""

from __future__ import annotations

import json
import sqlite3

import httpx
import pytest

from flipflow.core.recording import API_BODY_BYTES

from tests.support.servers import RunningServer


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    srv = RunningServer(tmp_path_factory.mktemp("measurement-data")).start()
    yield srv
    srv.stop()


@pytest.fixture(scope="module")
def client(server):
    with httpx.Client(base_url=server.base, timeout=120) as c:
        yield c


@pytest.fixture(scope="module")
def example(client):
    r = client.get("/api/measurements/example")
    assert r.status_code == 200
    return r.json()


def test_the_example_is_processed_stored_once_and_fetched(client, example, server):
    first = client.post("/api/measurements", json=example)
    assert first.status_code == 200, first.text
    body = first.json()
    assert body["id"].startswith("me") and body["stored"] is False
    assert [round(s["speed_rpm"]) for s in body["segments"]] == [600, 650, 700, 750, 813]
    last = body["segments"][-1]
    for s in last["sensors"].values():
        assert s["stroke_mm"] == pytest.approx(s["model"]["stroke_mm"], rel=0.01)
    spectra = body["figures"]["segments"][-1]["spectra"]
    assert [m["value"] for m in spectra["members"]] == [f"ch{i}" for i in range(1, 9)]
    assert spectra["operating_frequency_hz"] == pytest.approx(813 / 60, rel=1e-4)
    assert len(body["figures"]["segments"]) == 5 and body["figures"]["trend"]["members"]
    again = client.post("/api/measurements", json=example).json()
    assert again["id"] == body["id"] and again["stored"] is True
    got = client.get(f"/api/measurements/{body['id']}").json()
    assert got["segments"] == body["segments"] and got["recording"]["sha256"] == body["recording"]["sha256"]
    with sqlite3.connect(server.data_dir / "scenarios.sqlite3") as db:
        (size,) = db.execute("SELECT length(spec) + length(results) FROM measurements").fetchone()
    assert size < len(example["recording"]["text"]) / 4  # the samples are not kept (~2 MB of text, ~0.3 MB kept)


def test_its_calibration_rows_are_a_calibration_upload(client, example):
    body = client.post("/api/measurements", json=example).json()
    text = json.dumps(body["calibration"])
    r = client.post("/api/calibrations/preview", json={"measurements": {"name": "example", "format": "json", "text": text}})
    assert r.status_code == 200, r.text
    rows = r.json()["rows"]
    assert len(rows) == 80 and rows[1]["quantity"] == "feed_left_angle" and rows[1]["unit_si"] == "rad"
    bad = {**body["calibration"], "points": [{**body["calibration"]["points"][0], "frame": "roof"}]}
    r = client.post("/api/calibrations/preview", json={"measurements": {"format": "json", "text": json.dumps(bad)}})
    assert r.status_code == 422 and r.json()["detail"][0]["column"] == "points[0].frame"


def test_another_scenario_is_another_measurement(client, example):
    a = client.post("/api/measurements", json=example).json()["id"]
    b = client.post("/api/measurements", json={**example, "params": {"material_mass_kg": 5000}}).json()
    assert b["id"] != a and b["params"]["material_mass_kg"] == 5000


def test_bad_recordings_name_the_row_and_column(client, example):
    lines = example["recording"]["text"].splitlines()
    lines[5] = lines[5].replace(lines[5].split(",")[3], "oops", 1)
    bad = {**example, "recording": {**example["recording"], "text": "\n".join(lines)}}
    r = client.post("/api/measurements", json=bad)
    assert r.status_code == 422
    detail = r.json()["detail"][0]
    assert (detail["field"], detail["row"], detail["column"]) == ("recording", 5, "ch3")
    sensors = {"sensors": [{**example["sensors"]["sensors"][0], "unit": "furlong"}]}
    r = client.post("/api/measurements", json={**example, "sensors": sensors})
    assert r.status_code == 422 and r.json()["detail"][0]["column"] == "sensors[0].unit"


def test_limits_are_named(client):
    r = client.post("/api/measurements", content=b"{" + b" " * (API_BODY_BYTES + 10) + b"}",
                    headers={"content-type": "application/json"})
    assert r.status_code == 413 and "limits.api.recording_body_bytes" in r.json()["message"]
    limits = client.get("/api/schema").json()["limits"]["api"]
    assert limits["recording_bytes"] * 2 < limits["recording_body_bytes"]
    assert client.get("/api/measurements/me000000000000000000").status_code == 404
    assert client.get("/api/measurements/nope").status_code == 422


def test_the_documented_example_is_a_steady_ellipse(client):
    doc = client.get("/openapi.json").json()
    example = doc["components"]["schemas"]["MeasurementRequest"]["examples"][0]
    r = client.post("/api/measurements", json=example)
    assert r.status_code == 200, r.text
    (seg,) = r.json()["segments"]
    s = seg["sensors"]["feed_left"]
    assert seg["speed_rpm"] == pytest.approx(813.0, rel=1e-3)
    w2 = (813.0 * 3.141592653589793 / 30) ** 2
    assert s["stroke_mm"] == pytest.approx(2 * 0.45 * 9.81 / w2 * 1e3, rel=1e-3)
    assert s["minor_mm"] == pytest.approx(2 * 0.15 * 9.81 / w2 * 1e3, rel=1e-3)
    assert s["angle_deg"] == pytest.approx(0.0, abs=0.05) or s["angle_deg"] == pytest.approx(180.0, abs=0.05)
