"""Reliability, round three: memory that is freed, per-client shares, light reads, read-only that writes
nothing, bounded errors; each against the real server (or the runner on a real SQLite store)."""

from __future__ import annotations

import json
import socket
from pathlib import Path

import httpx
import pytest

from flipflow.app.studies.designspace_jobs import StudyRunner
from flipflow.app.studies.study_specs import StudySpec
from flipflow.app.api.store import ScenarioStore

from tests.support.servers import RunningServer, running_server
from tests.support.waiting import wait_until

SLOW_FIT = {"preset": "paper-printed", "dataset": "paper-section4", "starts": 64, "time_budget_s": 300,
            "fit": [{"field": f} for f in ("m0e_kg_m", "k2y_N_per_m", "J1_kg_m2", "panel_accel_g")]}
BIG_MC = {"kind": "monte_carlo", "monte_carlo": {"n": 20000, "seed": 7,
                                                 "fields": [{"field": "k2x_N_per_m", "low": 2e6, "high": 5e6}]}}
SMALL_GRID = {"kind": "grid", "grid": [{"field": "material_mass_kg", "min": 4000, "max": 6000, "n": 3}]}


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    srv = RunningServer(tmp_path_factory.mktemp("reliability3")).start()
    yield srv
    srv.stop()


@pytest.fixture()
def client(server):
    with httpx.Client(base_url=server.base, timeout=120, headers={"X-Flipflow": "1"}) as c:
        yield c


def ended(c: httpx.Client, url: str) -> dict | None:
    st = c.get(url).json()
    return st if st["status"] != "running" else None


# --- 1. finished runs are forgotten from memory ---------------------------------------------------------------

def test_a_cancelled_calibration_is_remembered_only_as_id_status_and_reason(client):
    cid = client.post("/api/calibrations", json=SLOW_FIT).json()["id"]
    assert client.post(f"/api/calibrations/{cid}/cancel").json()["status"] in ("cancelling", "cancelled")
    st = wait_until(lambda: ended(client, f"/api/calibrations/{cid}"), timeout=120, what="the fit to stop")
    assert st["status"] == "cancelled" and "request" not in st and set(st) <= {"id", "status", "error", "evaluations"}
    with client.stream("GET", f"/api/calibrations/{cid}/stream") as r:
        assert json.loads([x for x in r.iter_lines() if x][-1])["kind"] == "cancelled"


def test_a_fit_field_given_twice_is_refused_up_front(client):
    body = {**SLOW_FIT, "fit": [{"field": "m0e_kg_m"}, {"field": "m0e_kg_m"}]}
    r = client.post("/api/calibrations", json=body)
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "fit" and "twice" in r.text


def test_a_cancelled_study_keeps_only_its_status_and_counts(client):
    sid = client.post("/api/studies", json=BIG_MC).json()["id"]
    wait_until(lambda: client.get(f"/api/studies/{sid}/status").json()["done"] > 0, timeout=60, what="first results")
    client.post(f"/api/studies/{sid}/cancel")
    st = wait_until(lambda: ended(client, f"/api/studies/{sid}"), timeout=60, what="the study to stop")
    assert st["status"] == "cancelled" and 0 < st["done"] < st["total"] == 20000
    assert "samples" not in st and "metrics" not in st


def test_the_runners_hold_only_running_runs(tmp_path: Path):
    runner = StudyRunner(ScenarioStore(tmp_path / "s.sqlite3"))
    sid = runner.start(StudySpec(**SMALL_GRID))["id"]
    wait_until(lambda: runner.status(sid)["status"] == "done", timeout=120, what="the grid study")
    assert runner.runs == {} and len(runner.ended) == 0
    body = runner.body(sid)
    assert runner.body(sid) is body  # a finished study's body is encoded once
    got = json.loads(body)
    assert got["status"] == "done" and got["done"] == got["total"] == 3 and len(got["samples"]) == 3
    assert got["spec"]["kind"] == "grid" and "executor_address" not in got["spec"]


def test_long_notes_are_truncated_with_a_warning(client):
    from flipflow.core.measurements import MAX_NOTE_CHARS
    text = "speed_rpm,quantity,condition,value,unit,note\n813,x1_amplitude,without_impact,1.0,mm," + "n" * 50_000 + "\n"
    r = client.post("/api/calibrations/preview", json={"measurements": {"text": text}})
    assert r.status_code == 200, r.text
    assert len(r.json()["rows"][0]["note"]) == MAX_NOTE_CHARS
    assert any("truncated" in n for n in r.json()["notes"])


# --- 3. large GETs: a light status, a cached body ---------------------------------------------------------------

def test_a_light_status_endpoint_answers_every_state(client):
    sid = client.post("/api/studies", json=SMALL_GRID).json()["id"]
    st = wait_until(lambda: ended(client, f"/api/studies/{sid}/status"), timeout=120, what="the grid study")
    assert st == {"id": sid, "status": "done", "done": 3, "total": 3}
    full = client.get(f"/api/studies/{sid}")
    assert full.headers["content-type"] == "application/json" and len(full.json()["samples"]) == 3
    assert client.get("/api/studies/st000000000000000000/status").status_code == 404


# --- 2. one address does not own the connection cap ----------------------------------------------------------

def idle_socket(server: RunningServer, source: str) -> socket.socket:
    s = socket.socket()
    s.bind((source, 0))
    s.connect(("127.0.0.1", server.port))
    return s


def get_from(server: RunningServer, source: str, path: str) -> int:
    """The status of GET `path` sent from the address `source` on a fresh connection."""
    s = idle_socket(server, source)
    s.settimeout(30)
    s.sendall(f"GET {path} HTTP/1.1\r\nHost: 127.0.0.1\r\nConnection: close\r\n\r\n".encode())
    data = b""
    while chunk := s.recv(65536):
        data += chunk
    s.close()
    return int(data.split(b" ", 2)[1]) if data else 0


def test_a_client_at_its_connection_limit_gets_only_healthz_and_others_are_served(tmp_path):
    env = {"FLIPFLOW_MAX_CONNECTIONS_PER_CLIENT": "8", "FLIPFLOW_HEADER_TIMEOUT_S": "120"}
    with running_server(tmp_path, env) as server:
        held = [idle_socket(server, "127.0.0.2") for _ in range(8)]
        try:
            wait_until(lambda: get_from(server, "127.0.0.2", "/api/schema") == 503, timeout=30,
                       what="the ninth connection of one client to be refused")
            assert get_from(server, "127.0.0.2", "/healthz") == 200
            assert get_from(server, "127.0.0.1", "/api/schema") == 200  # another client is served
        finally:
            for s in held:
                s.close()
        wait_until(lambda: get_from(server, "127.0.0.2", "/api/schema") == 200, timeout=30,
                   what="the client's connections to be counted free again")


def test_x_forwarded_for_is_believed_only_from_forwarded_allow_ips(tmp_path):
    from flipflow.app.web.server import uvicorn_config
    from flipflow.app.api.settings import Settings
    assert uvicorn_config(None, Settings()).proxy_headers is False
    trusted = uvicorn_config(None, Settings(forwarded_allow_ips="127.0.0.1"))
    assert trusted.proxy_headers is True and trusted.forwarded_allow_ips == "127.0.0.1"


# --- 4. read-only stores and starts nothing -------------------------------------------------------------------

def test_read_only_refuses_every_route_that_starts_or_stores_a_job_and_allows_previews(tmp_path):
    with running_server(tmp_path, {"FLIPFLOW_READ_ONLY": "1"}) as server:
        with httpx.Client(base_url=server.base, timeout=60) as c:
            r = c.post("/api/calibrations", json={"dataset": "paper-section4", "fit": [{"field": "m0e_kg_m"}]})
            assert r.status_code == 403 and "read-only" in r.json()["message"]
            assert c.post("/api/measurements", json={}).status_code == 403  # the recording upload too
            assert c.post("/api/calibrations/preview", json={"dataset": "paper-section4"}).status_code == 200
            assert c.post("/api/solve", json={}).status_code == 200
        store = ScenarioStore(tmp_path / "scenarios.sqlite3")
        assert store.rows == 0


# --- 8. no 500s: deep JSON, huge CSV cells, tiny sigmas, non-finite progress ----------------------------------

HEAD = "speed_rpm,quantity,condition,value,unit,sigma,note\n"


@pytest.mark.parametrize("fmt, text, column", [
    ("json", "[" * 100_000 + "]" * 100_000, None),
    ("csv", HEAD + "813,x1_amplitude,without_impact,1.0,mm,0.01," + "x" * 140_000 + "\n", None),
    ("csv", HEAD + '813,x1_amplitude,without_impact,1.0,mm,0.01,"' + "x" * 140_000 + '"\n', None),
    ("csv", HEAD + "813,x1_amplitude,without_impact,1.0,mm,1e-320,\n", "sigma"),
    ("csv", HEAD + "813,x1_amplitude,without_impact,4_5,mm,,\n", "value"),
    ("csv", HEAD + "813,x1_amplitude,without_impact,\u0664\u0665,mm,,\n", "value"),
])
def test_hostile_measurement_files_answer_422_naming_where(client, fmt, text, column):
    for path in ("/api/calibrations/preview", "/api/calibrations"):
        body = {"measurements": {"format": fmt, "text": text}, "fit": [{"field": "m0e_kg_m"}]}
        if path.endswith("preview"):
            del body["fit"]
        r = client.post(path, json=body)
        assert r.status_code == 422, r.text[:300]
        detail = r.json()["detail"][0]
        assert detail["field"] == "measurements" and (column is None or detail["column"] == column), detail
        if fmt == "csv":
            assert detail["row"] == 1


def test_notes_lose_control_and_bidi_override_characters(client):
    text = HEAD + "813,x1_amplitude,without_impact,1.0,mm,,ok\u202eevil\x00\n"
    r = client.post("/api/calibrations/preview", json={"measurements": {"text": text}})
    assert r.status_code == 200 and r.json()["rows"][0]["note"] == "okevil"


def test_a_stream_line_with_a_non_finite_number_carries_null():
    from flipflow.app.web.streaming import line
    assert json.loads(line({"kind": "progress", "chi_square": float("inf"), "x": [float("nan"), 1.0]})) == \
        {"kind": "progress", "chi_square": None, "x": [None, 1.0]}


def test_unexpected_errors_answer_500_and_log_one_line_per_interval(caplog):
    import asyncio
    from flipflow.app.api.security import UnexpectedErrors, events

    async def broken(scope, receive, send):
        raise RecursionError("deep")

    sent: list[dict] = []

    async def send(message):
        sent.append(message)

    guard = UnexpectedErrors(broken)
    events.interval_s = 3600.0
    with caplog.at_level("WARNING", logger="flipflow.limits"):
        for _ in range(3):
            asyncio.run(guard({"type": "http", "method": "POST", "path": "/api/x"}, None, send))
    assert [m["status"] for m in sent if m["type"] == "http.response.start"] == [500] * 3
    lines = [r for r in caplog.records if "RecursionError" in r.getMessage()]
    assert len(lines) == 1 and lines[0].exc_info is None


# --- 5. per-client shares of the heavy slots and the streams ----------------------------------------------

def from_address(server: RunningServer, source: str) -> httpx.Client:
    return httpx.Client(base_url=server.base, timeout=60, headers={"X-Flipflow": "1"},
                        transport=httpx.HTTPTransport(local_address=source))


def test_one_client_holds_at_most_its_share_of_the_heavy_slots(tmp_path):
    with running_server(tmp_path, {"FLIPFLOW_HEAVY_CONCURRENCY": "4"}) as server:
        with from_address(server, "127.0.0.2") as greedy, from_address(server, "127.0.0.1") as other:
            ids = []
            for seed in (1, 2):
                r = greedy.post("/api/calibrations", json={**SLOW_FIT, "seed": seed})
                assert r.status_code == 200, r.text
                ids.append(r.json()["id"])
            try:
                third = greedy.post("/api/calibrations", json={**SLOW_FIT, "seed": 3})
                assert third.status_code == 503 and "share" in third.json()["message"]
                served = other.post("/api/calibrations", json={**SLOW_FIT, "seed": 4})
                assert served.status_code == 200
                ids.append(served.json()["id"])
            finally:
                for cid in ids:
                    greedy.post(f"/api/calibrations/{cid}/cancel")


def test_the_calibration_cost_is_refused_up_front(client):
    rows = "".join(f"{600 + k * 0.25},x1_amplitude,without_impact,1.0,mm,0.01,\n" for k in range(1200))
    body = {"measurements": {"text": HEAD + rows}, "starts": 64,
            "fit": [{"field": f} for f in ("m0e_kg_m", "k2y_N_per_m", "J1_kg_m2", "panel_accel_g")]}
    r = client.post("/api/calibrations", json=body)
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "starts" and "speeds" in r.text


# --- 6. cancel and deadline honoured inside a calibration ----------------------------------------------------

def test_a_cancel_stops_a_calibration_between_speeds_of_one_evaluation():
    from flipflow.core.calibration import CalibrationCancelled, calibrate, fit_field
    from flipflow.core.measurements import measurements_from_records
    from flipflow.core.scenario import resolve
    base = resolve("paper-calibrated")
    data = measurements_from_records("many speeds", [
        {"speed_rpm": 700.0 + 5 * k, "quantity": "x1_amplitude", "condition": "with_impact", "value": 4.0,
         "unit": "mm"} for k in range(30)])
    checks, progress = [], []

    def cancelled() -> bool:
        checks.append(1)
        return len(checks) > 10  # inside the start evaluation (30 speeds), before the fit iterates

    with pytest.raises(CalibrationCancelled):
        calibrate(base, data, [fit_field(base, "m0e_kg_m")], starts=1, progress=lambda *a: progress.append(a),
                  cancelled=cancelled)
    assert progress == []  # stopped before lmfit's first iteration callback (the only check until now)


# --- 9. the cap and the cost before the samples ------------------------------------------------------------

SOBOL = {"kind": "sobol", "sobol": {"n": 64, "fields": [
    {"field": "k2x_N_per_m", "a": 2e6, "b": 5e6}, {"field": "material_mass_kg", "a": 4000, "b": 7000}]}}


@pytest.mark.parametrize("spec", [SMALL_GRID, {**BIG_MC, "monte_carlo": {**BIG_MC["monte_carlo"], "n": 50}}, SOBOL])
def test_a_study_is_counted_without_drawing_its_samples(spec):
    from flipflow.app.studies.designspace_jobs import sample_plan
    count, draw = sample_plan(StudySpec(**spec))
    assert count == len(draw()) > 0


def test_a_third_study_is_refused_before_anything_is_drawn(tmp_path: Path):
    from flipflow.app.api.errors import ApiError
    runner = StudyRunner(ScenarioStore(tmp_path / "s.sqlite3"))
    ids = [runner.start(StudySpec(**{**BIG_MC, "monte_carlo": {**BIG_MC["monte_carlo"], "seed": k}}))["id"]
           for k in (1, 2)]
    try:
        huge = {"kind": "sobol", "sobol": {"n": 4096, "fields": [{"field": "k2x_N_per_m", "a": 2e6, "b": 5e6}] * 20}}
        with pytest.raises(ApiError) as refused:
            runner.start(StudySpec(**huge))
        assert refused.value.status == 503 and len(runner.runs) == 2
    finally:
        for sid in ids:
            runner.cancel(sid)
        wait_until(lambda: not runner.runs, timeout=60, what="the studies to stop")


# --- 7. the store quota is not one client's -------------------------------------------------------------------

def test_share_links_evict_finished_calibrations_before_they_are_refused(tmp_path: Path):
    from flipflow.app.api.store import SCHEMA_VERSION, StoreRefused
    store = ScenarioStore(tmp_path / "s.sqlite3", max_bytes=64 * 1024)
    for k in range(100):
        try:
            store.put_calibration(f"ca{k:018x}", {"dataset": {"rows": []}, "pad": "x" * 4000}, {"fitted": {}})
        except StoreRefused as exc:
            assert exc.status == 507
            break
    else:
        raise AssertionError("the quota never filled")
    link = {"schema_version": SCHEMA_VERSION, "preset": "paper-calibrated", "params": {}, "view": {}, "title": "t" * 5000}
    sid = store.put(link)  # larger than what is left
    assert store.get(sid) is not None and not store.has_calibration("ca" + "0" * 18)


def test_a_stored_calibration_keeps_its_notes_once(client, server):
    rows = "".join(f"{n},x1_amplitude,without_impact,{1.0 + n / 1e4},mm,,note at {n}\n" for n in (700, 813, 900))
    cid = client.post("/api/calibrations", json={"measurements": {"text": HEAD + rows}, "starts": 1,
                                                 "fit": [{"field": "m0e_kg_m"}]}).json()["id"]
    wait_until(lambda: ended(client, f"/api/calibrations/{cid}"), timeout=120, what="the fit")
    got = client.get(f"/api/calibrations/{cid}").json()
    assert [r["note"] for r in got["result"]["rows"]] == ["note at 700", "note at 813", "note at 900"]
    import sqlite3
    with sqlite3.connect(server.data_dir / "scenarios.sqlite3") as db:
        results = db.execute("SELECT results FROM calibrations WHERE id = ?", (cid,)).fetchone()[0]
    assert "note at 813" not in results


# --- 12, 13. the Origin's port; the solve's scene under the scene rate limit -------------------------------

def test_a_post_from_another_port_of_the_same_host_is_refused(server):
    own = f"http://127.0.0.1:{server.port}"
    assert httpx.post(server.base + "/api/solve", json={}, headers={"Origin": own}).status_code == 200
    r = httpx.post(server.base + "/api/solve", json={}, headers={"Origin": "http://127.0.0.1:9999"})
    assert r.status_code == 403 and r.json()["detail"][0]["field"] == "Origin"
    assert httpx.post(server.base + "/api/solve", json={}, headers={"Origin": "https://127.0.0.1"}).status_code == 403


def test_a_solve_with_a_viewer_token_counts_against_the_scene_rate_limit(tmp_path):
    env = {"FLIPFLOW_VIEWER_ENABLED": "true", "FLIPFLOW_VIEWER_SCENE_BURST": "2", "FLIPFLOW_VIEWER_SCENE_PER_S": "0.01"}
    with running_server(tmp_path, env) as server:
        with httpx.Client(base_url=server.base, timeout=120) as c:
            answers = [c.post("/api/solve", json={"viewer_token": "page-token-1"}) for _ in range(3)]
    assert [a.status_code for a in answers] == [200, 200, 200]  # the solve itself is answered
    assert "refused" not in answers[1].json()["viewer"] and "too many" in answers[2].json()["viewer"]["refused"]


# --- 17. an upload below the limit is never refused for its JSON escaping -------------------------------

def test_an_upload_below_the_limit_passes_although_escaping_doubles_it(client):
    from flipflow.core.measurements import MAX_UPLOAD_BYTES
    rows = [{"speed_rpm": 700 + 5 * k, "quantity": q, "condition": "with_impact", "value": 1.0, "unit": "mm",
             "note": '"' * 22_000} for k in range(40)
            for q in ("x1_amplitude", "y1_amplitude", "x2_amplitude", "y2_amplitude")]
    text = json.dumps(rows)
    body = json.dumps({"measurements": {"format": "json", "text": text}})
    assert len(text.encode()) < MAX_UPLOAD_BYTES < len(body) - 64 * 1024
    r = client.post("/api/calibrations/preview", content=body, headers={"content-type": "application/json"})
    assert r.status_code == 200, r.text[:300]
    big = client.post("/api/calibrations/preview", json={"measurements": {"text": "é" * (MAX_UPLOAD_BYTES // 2 + 1)}})
    assert big.status_code == 413 and "upload_bytes" in big.json()["message"]


# --- 14. runs a crash interrupted read "interrupted" and can be restarted ------------------------------------

def test_runs_interrupted_by_a_crash_read_interrupted_and_restart(tmp_path):
    server = RunningServer(tmp_path).start()
    try:
        with httpx.Client(base_url=server.base, timeout=60, headers={"X-Flipflow": "1"}) as c:
            sid = c.post("/api/studies", json=BIG_MC).json()["id"]
            cid = c.post("/api/calibrations", json=SLOW_FIT).json()["id"]
    finally:
        server.stop(kill=True)
    again = RunningServer(tmp_path, port=None).start()
    try:
        with httpx.Client(base_url=again.base, timeout=60, headers={"X-Flipflow": "1"}) as c:
            study, fit = c.get(f"/api/studies/{sid}/status").json(), c.get(f"/api/calibrations/{cid}").json()
            assert study["status"] == fit["status"] == "interrupted" and "again" in study["error"]
            assert c.post("/api/studies", json=BIG_MC).json()["id"] == sid
            assert c.get(f"/api/studies/{sid}/status").json()["status"] in ("running", "done")
            c.post(f"/api/studies/{sid}/cancel")
    finally:
        again.stop()


# --- 15. a local Dask cluster serves no HTTP on a fixed port -----------------------------------------------

def test_a_local_dask_cluster_binds_its_http_services_to_free_loopback_ports():
    pytest.importorskip("distributed")
    from flipflow.core.designspace import dask_client
    with dask_client("local") as client:
        port = client.scheduler_info()["services"]["dashboard"]
        workers = client.run(lambda dask_worker: dask_worker.http_server.port)
        hosts = client.run(lambda dask_worker: [s.getsockname()[0] for s in dask_worker.http_server._sockets.values()])
    assert port != 8787 and all(p != 8787 for p in workers.values())
    assert all(h == "127.0.0.1" for hs in hosts.values() for h in hs)


# --- 16. the OpenAPI document declares the errors the API answers ---------------------------------------------

def test_openapi_declares_the_real_error_model_and_trace_is_405(server):
    doc = httpx.get(server.base + "/openapi.json").json()
    assert "HTTPValidationError" not in doc["components"]["schemas"]
    post = doc["paths"]["/api/calibrations"]["post"]["responses"]
    assert {"403", "413", "415", "422", "429", "503"} <= set(post)
    assert post["422"]["content"]["application/json"]["schema"]["$ref"] == "#/components/schemas/Error"
    assert {"404", "503"} <= set(doc["paths"]["/api/studies/{sid}"]["get"]["responses"])
    assert httpx.request("TRACE", server.base + "/api/solve").status_code == 405


def test_websockets_give_their_connection_count_back(tmp_path):
    """A connection that became a websocket left the HTTP protocol without its count given back (behind
    a proxy, the 3D view's reconnections filled the per-client limit)."""
    handshake = (b"GET /no-socket-here HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
                 b"Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n")
    with running_server(tmp_path, {"FLIPFLOW_MAX_CONNECTIONS_PER_CLIENT": "3"}) as server:
        for _ in range(6):
            s = idle_socket(server, "127.0.0.2")
            s.settimeout(30)
            s.sendall(handshake)
            while s.recv(65536):
                pass
            s.close()
        wait_until(lambda: get_from(server, "127.0.0.2", "/api/schema") == 200, timeout=30,
                   what="the websockets' connection counts to be given back")
