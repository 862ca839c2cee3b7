"""Security, round two, against the real server: Host and Origin, simple cross-site requests,
optional token and read-only mode, security headers on refusals, bounded errors, the store's quota,
private ids and the view-state checks."""

from __future__ import annotations

import json
import re
import sqlite3

import httpx
import pytest

from flipflow.app.api.settings import Settings

from tests.support.servers import RunningServer

TOKEN = "s3cret-token-for-tests-only"
SIMPLE = {"content-type": "text/plain"}  # what a cross-site form or no-cors fetch can send


@pytest.fixture(scope="module")
def servers(tmp_path_factory):
    started: dict[tuple, RunningServer] = {}

    def get(**env: str) -> RunningServer:
        key = tuple(sorted(env.items()))
        if key not in started:
            started[key] = RunningServer(tmp_path_factory.mktemp("sec"),
                                         env={f"FLIPFLOW_{k.upper()}": v for k, v in env.items()}).start()
        return started[key]

    yield get
    for s in started.values():
        s.stop()


def test_a_foreign_host_header_is_refused_with_the_security_headers(servers):
    """Finding 5: `Host: evil.example` answered 200 (DNS rebinding reached the API)."""
    base = servers().base
    r = httpx.get(base + "/api/presets", headers={"host": "evil.example"})
    assert r.status_code == 400 and r.json()["detail"][0]["field"] == "Host"
    assert "frame-ancestors" in r.headers["content-security-policy"]
    assert httpx.get(base + "/api/presets", headers={"host": "localhost"}).status_code == 200


def test_the_csp_is_built_from_settings_not_from_the_request(servers):
    """Finding 5: the Host header was copied into the CSP."""
    server = servers(allowed_hosts="127.0.0.1,flipflow.example")
    a = httpx.get(server.base + "/", headers={"host": "flipflow.example"}).headers["content-security-policy"]
    b = httpx.get(server.base + "/").headers["content-security-policy"]
    assert a == b


def test_a_post_from_another_origin_is_refused(servers):
    base = servers().base
    r = httpx.post(base + "/api/solve", json={}, headers={"origin": "http://evil.example"})
    assert r.status_code == 403 and r.json()["detail"][0]["field"] == "Origin"
    assert httpx.post(base + "/api/solve", json={}, headers={"origin": base}).status_code == 200


def test_cancel_by_a_simple_cross_site_request_is_refused(servers):
    """Finding 5: POST .../cancel took no body, so a no-cors fetch from any page cancelled a study."""
    base = servers().base
    spec = {"kind": "grid", "grid": [{"field": "speed_rpm", "min": 600, "max": 1000, "n": 61},
                                     {"field": "binding_coefficient", "min": 0.1, "max": 0.4, "n": 61}]}
    sid = httpx.post(base + "/api/studies", json=spec, timeout=30).json()["id"]
    try:
        refused = httpx.post(f"{base}/api/studies/{sid}/cancel", content=b"", headers=SIMPLE)
        assert refused.status_code == 415 and "X-Flipflow" in refused.json()["message"]
        assert httpx.get(f"{base}/api/studies/{sid}").json()["status"] == "running"
    finally:
        r = httpx.post(f"{base}/api/studies/{sid}/cancel", headers={"x-flipflow": "1"})
    assert r.status_code == 200 and r.json()["status"] == "cancelling"


def test_with_a_token_every_post_needs_it_and_gets_stay_open(servers):
    base = servers(api_token=TOKEN).base
    r = httpx.post(base + "/api/solve", json={})
    assert r.status_code == 401 and r.headers["www-authenticate"] == "Bearer"
    assert httpx.post(base + "/api/solve", json={}, headers={"authorization": "Bearer wrong-token"}).status_code == 401
    assert httpx.post(base + "/api/solve", json={}, headers={"authorization": f"Bearer {TOKEN}"}).status_code == 200
    assert httpx.get(base + "/api/presets").status_code == 200


def test_read_only_refuses_stores_and_studies(servers):
    base = servers(read_only="true").base
    assert httpx.post(base + "/api/scenarios", json={"title": "x"}).status_code == 403
    assert httpx.post(base + "/api/studies", json={"kind": "grid"}).status_code == 403
    assert httpx.post(base + "/api/solve", json={}).status_code == 200


def test_413_carries_the_security_headers(servers):
    """Finding 8: 413 replies lacked the security headers."""
    r = httpx.post(servers().base + "/api/solve", content=b"x" * 300_000, headers={"content-type": "application/json"})
    assert r.status_code == 413 and "content-security-policy" in r.headers
    assert r.headers["x-content-type-options"] == "nosniff"


@pytest.mark.parametrize("where", ["body", "params"])
def test_error_bodies_are_bounded(servers, where):
    """Finding 8: a 235 KB body of unknown fields yielded a 1.25 MB error reply."""
    fields = {f"unknown_field_{i}_{'x' * 200}": 1 for i in range(1000)}
    body = {**fields} if where == "body" else {"params": fields}
    r = httpx.post(servers().base + "/api/solve", json=body)
    assert r.status_code == 422 and "content-security-policy" in r.headers
    data = r.json()
    assert len(data["detail"]) == 20 and data["more"] == 980
    assert len(r.content) < 30_000


def test_the_store_quota_answers_507_and_logs_once(servers):
    """Finding 6: one client stored 7000 scenarios (505 MB) in 41 s."""
    server = servers(store_max_rows="5", log_interval_s="600")
    codes = [httpx.post(server.base + "/api/scenarios", json={"title": f"quota {i}"}).status_code for i in range(12)]
    assert codes[:5] == [200] * 5 and set(codes[5:]) == {507}
    r = httpx.post(server.base + "/api/scenarios", json={"title": "quota 99"})
    assert "FLIPFLOW_STORE_MAX_ROWS" in r.json()["message"]
    assert httpx.post(server.base + "/api/scenarios", json={"title": "quota 0"}).status_code == 200  # already there
    lines = [line for line in server.log_path.read_text().splitlines() if "refused saves" in line]
    assert len(lines) == 1


def test_the_byte_quota_answers_507(servers):
    server = servers(store_max_bytes="6000")
    codes = [httpx.post(server.base + "/api/scenarios", json={"title": f"bytes {i}", "view": {"note": "n" * 1500}})
             .status_code for i in range(6)]
    assert 200 in codes and codes[-1] == 507


def test_private_saves_get_random_ids(servers):
    """Finding 6: ids are computable offline, so 404/200 told whether a guessed design was stored."""
    base = servers().base
    body = {"title": "secret design", "params": {"speed_rpm": 777.0}}
    public = [httpx.post(base + "/api/scenarios", json=body).json()["id"] for _ in range(2)]
    private = [httpx.post(base + "/api/scenarios", json={**body, "private": True}).json()["id"] for _ in range(2)]
    assert public[0] == public[1] and len({*private, public[0]}) == 3
    for sid in private:
        assert re.fullmatch(r"[0-9a-f]{20}", sid)
        assert httpx.get(f"{base}/api/scenarios/{sid}").json()["title"] == "secret design"


@pytest.mark.parametrize("view, field", [({"units": None}, "view.units"), ({"study": {"values": "x"}}, "view.study.values"),
                                         ({"study": {"values": [1, "2"]}}, "view.study.values"),
                                         ({"space": {"axes": 3}}, "view.space.axes"), ({"tab": 7}, "view.tab")])
def test_mistyped_view_states_are_refused(servers, view, field):
    """Finding 7: such views made the shared page throw."""
    r = httpx.post(servers().base + "/api/scenarios", json={"view": view})
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == field


def test_a_view_above_the_cap_is_413_naming_the_setting(servers):
    r = httpx.post(servers().base + "/api/scenarios", json={"view": {"note": "v" * 40_000}})
    assert r.status_code == 413 and "FLIPFLOW_MAX_VIEW_BYTES" in r.json()["message"]
    assert httpx.post(servers().base + "/api/scenarios", json={"view": {"future_key": {"a": [1]}}}).status_code == 200


def test_a_costly_run_up_is_refused_before_integrating(servers):
    """Finding 8: this run-up burned 60 s before its 422, and four of them held every slot."""
    base = servers().base
    body = {"ramp_time_s": 30, "settle_time_s": 10, "with_impact": True, "points": 20000, "params": {"speed_rpm": 3000}}
    replies = [httpx.post(base + "/api/runup", json=body, timeout=60) for _ in range(4)]
    assert all(r.status_code == 422 and r.json()["detail"][0]["field"] == "ramp_time_s" for r in replies)
    assert httpx.post(base + "/api/sweep", json={"n_points": 4}, timeout=60).status_code == 200


def hostile_rows(db_path, views: list[dict]) -> list[str]:
    """Rows as a server without view checks stored them (the dashboard must open them anyway)."""
    ids = []
    with sqlite3.connect(db_path) as db:
        for i, view in enumerate(views):
            sid = f"{i:020x}"
            body = {"schema_version": 1, "preset": "paper-calibrated", "params": {}, "title": f"hostile {i}", "view": view}
            db.execute("INSERT INTO scenarios (id, schema_version, body) VALUES (?, 1, ?)", (sid, json.dumps(body)))
            ids.append(sid)
    return ids


HOSTILE_VIEWS = [{"units": None}, {"study": {"values": "x"}}, {"space": {"axes": 3, "mc": None}}, {"tab": 7},
                 {"sweep": None, "time": [], "checks": "x"}, {"collapsed": {"a": 1}}, {"caseA": {"params": 5}}]


@pytest.mark.browser
def test_hostile_stored_views_still_render_the_shared_page(tmp_path, browser):
    """Finding 7: `/s/<id>` threw ("reading 'len'", "st.values.map is not a function") and the headline never rendered."""
    server = RunningServer(tmp_path)
    server.start()
    try:
        ids = hostile_rows(Settings(data_dir=tmp_path).database_path, HOSTILE_VIEWS)
        page = browser.new_page()
        errors: list[str] = []
        page.on("pageerror", lambda e: errors.append(str(e)))
        for sid in ids:
            page.goto(f"{server.base}/s/{sid}")
            page.wait_for_function("() => { const h = document.querySelector('#headline');"
                                   " return !!h && h.textContent.trim().length > 0; }", timeout=30_000)
        page.close()
        assert errors == []
    finally:
        server.stop()
