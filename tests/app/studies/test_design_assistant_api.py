"""Sensitivity and optimisation as study kinds of the HTTP API, against the real server."""

from __future__ import annotations

import httpx
import pytest

from tests.support.servers import RunningServer
from tests.support.waiting import wait_until


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    srv = RunningServer(tmp_path_factory.mktemp("assistant-data")).start()
    with httpx.Client(base_url=srv.base, timeout=120) as c:
        yield c
    srv.stop()


def finished(client: httpx.Client, spec: dict) -> dict:
    started = client.post("/api/studies", json=spec)
    assert started.status_code == 200, started.text
    sid = started.json()["id"]
    wait_until(lambda: client.get(f"/api/studies/{sid}").json()["status"] != "running", timeout=600, interval=0.2, what="the study to finish")
    body = client.get(f"/api/studies/{sid}").json()
    assert body["status"] == "done", body
    return body


def test_a_sobol_study_gives_indices_with_intervals_and_a_tornado(client):
    spec = {"kind": "sobol", "params": {"material_mass_kg": 0.0},
            "sobol": {"n": 16, "seed": 3, "fields": [{"field": "k2x_N_per_m", "dist": "normal", "a": 3.511e6, "b": 3.5e5},
                                                      {"field": "c3x_N_s_per_m", "dist": "uniform", "a": 2e4, "b": 4e4}]}}
    body = finished(client, spec)
    s = body["sobol"]
    assert body["total"] == 16 * (2 + 2) and s["n_base"] == 16 and s["valid"] == 64
    x2 = s["metrics"]["amplitude_without_x2_m"]
    assert set(x2["S1"]) == {"k2x_N_per_m", "c3x_N_s_per_m"} and x2["ST"]["k2x_N_per_m"] > x2["ST"]["c3x_N_s_per_m"]
    # with no material nothing is impacted: the changes are exactly 0, their indices undefined (not NaN)
    assert s["metrics"]["change_x2"]["S1"]["k2x_N_per_m"] is None
    bars = body["tornado"]["metrics"]["amplitude_without_x2_m"]["bars"]["k2x_N_per_m"]
    assert bars["low"] != bars["high"]


def test_a_bad_sobol_spec_is_refused_naming_the_part(client):
    r = client.post("/api/studies", json={"kind": "sobol", "sobol": {"n": 12, "fields": [
        {"field": "k2x_N_per_m", "dist": "uniform", "a": 3e6, "b": 4e6}]}})
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "sobol.n"
    r = client.post("/api/studies", json={"kind": "sobol", "sobol": {"n": 8, "fields": [
        {"field": "k2x_N_per_m", "dist": "uniform", "a": 4e6, "b": 3e6}]}})
    assert r.status_code == 422 and "k2x_N_per_m" in r.json()["detail"][0]["reason"]


def test_an_optimisation_returns_a_design_that_re_solves_as_claimed_with_a_share_link(client):
    spec = {"kind": "optimize", "optimize": {
        "vary": [{"field": "speed_rpm", "min": 700, "max": 900}],
        "objectives": [{"metric": "floating_stroke_m", "sense": "maximize"}],
        "constraints": [{"metric": "resonance_margin_min", "sense": ">=", "limit": 0.10}],
        "seed": 2, "popsize": 4, "maxiter": 4}}
    res = finished(client, spec)["optimize"]
    assert res["feasible"] is True and res["objective"]["value"] > res["objective"]["start_value"]
    stored = client.get("/api/scenarios/" + res["url"].removeprefix("/s/")).json()
    assert stored["params"] == res["params"]
    solved = client.post("/api/solve", json={"preset": stored["preset"], "params": stored["params"]}).json()
    margin = min(abs(r["relative_distance"]) for r in solved["design_checks"]["resonance_margins"])
    assert margin >= 0.10 * (1 - 1e-4)
    assert res["params"]["speed_rpm"] == res["decisions"]["speed_rpm"]


def test_an_unreachable_band_is_reported_infeasible_in_words(client):
    spec = {"kind": "optimize", "optimize": {
        "vary": [{"field": "speed_rpm", "min": 700, "max": 900}],
        "objectives": [{"metric": "floating_stroke_m", "sense": "maximize"}],
        "constraints": [{"metric": "main_stroke_m", "sense": ">=", "limit": 0.5}],
        "seed": 1, "popsize": 3, "maxiter": 2}}
    res = finished(client, spec)["optimize"]
    assert res["feasible"] is False and "no design within the bounds meets every constraint" in res["message"]
    bad = client.post("/api/studies", json={"kind": "optimize", "optimize": {
        "vary": [{"field": "speed_rpm", "min": 700, "max": 900}],
        "objectives": [{"metric": "nope", "sense": "maximize"}]}})
    assert bad.status_code == 422 and "nope" in bad.json()["message"]
