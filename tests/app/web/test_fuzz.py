"""Fuzzing from the API's own OpenAPI spec (schemathesis), plus hand-written hostile requests.

Zero 5xx, zero non-finite numbers in any response, every invalid request a 4xx
whose message names the problem. The example count is bounded here; the
benchmark `tests/bench/fuzz_long.py` runs many more.
"""

from __future__ import annotations

import json
import os

import httpx
import pytest
import schemathesis
from hypothesis import HealthCheck, given, settings
from schemathesis.specs.openapi.checks import (content_type_conformance, response_schema_conformance,
                                              status_code_conformance)

from tests.support.servers import RunningServer

MAX_EXAMPLES = int(os.environ.get("FLIPFLOW_FUZZ_EXAMPLES", "12"))
CONFORMANCE = [status_code_conformance, content_type_conformance, response_schema_conformance]


@pytest.fixture(scope="module")
def fuzz_server(tmp_path_factory):
    srv = RunningServer(tmp_path_factory.mktemp("fuzz-data"),
                        env={"FLIPFLOW_VIEWER_ENABLED": "true", "FLIPFLOW_VIEWER_PORT": "0"}).start()
    yield srv
    srv.stop()


def assert_finite_json(text: str, ndjson: bool = False) -> None:
    def refuse(name: str):
        raise AssertionError(f"non-finite literal {name} in a response")

    for line in text.split("\n") if ndjson else [text]:
        if line.strip():
            json.loads(line, parse_constant=refuse)


def content_type(response) -> str:
    value = response.headers.get("content-type", "")
    return (value[0] if isinstance(value, list) and value else value or "").lower()


def check_response(response) -> None:
    assert response.status_code < 500, f"{response.status_code}: {response.text[:500]}"
    ctype = content_type(response)
    if ctype.startswith(("application/json", "application/x-ndjson")):
        assert_finite_json(response.text, ndjson=ctype.startswith("application/x-ndjson"))
    if 400 <= response.status_code < 500 and ctype.startswith("application/json"):
        body = response.json()
        assert body.get("message") or body.get("detail"), "a 4xx must say what is wrong"


def operations(base: str):
    schema = schemathesis.openapi.from_url(base + "/openapi.json")
    return [result.ok() for result in schema.get_all_operations()]


OPERATIONS = ["GET /healthz", "GET /api/presets", "GET /api/schema", "GET /api/figures", "POST /api/solve",
              "POST /api/same-machine", "POST /api/window", "POST /api/runup", "POST /api/sweep", "POST /api/time",
              "POST /api/study", "POST /api/springs", "POST /api/scenarios", "GET /api/scenarios/{sid}", "GET /api/scenarios/{sid}/report",
              "GET /api/viewer", "GET /api/report", "GET /api/report/summary", "POST /api/studies", "GET /api/studies/{sid}",
              "GET /api/studies/{sid}/status", "GET /api/studies/{sid}/stream", "POST /api/studies/{sid}/cancel", "POST /api/calibrations/preview",
              "POST /api/calibrations", "GET /api/calibrations/{cid}", "GET /api/calibrations/{cid}/stream",
              "POST /api/calibrations/{cid}/cancel", "POST /api/viewer/scene", "POST /api/viewer/shown",
              "GET /api/viewer/scene/{token}",
              "POST /api/measurements", "GET /api/measurements/example", "GET /api/measurements/{mid}"]


@pytest.mark.parametrize("label", OPERATIONS)
def test_openapi_fuzz(fuzz_server, label):
    """Every operation of the spec, schemathesis-generated requests (valid and invalid)."""
    ops = {f"{op.method.upper()} {op.path}": op for op in operations(fuzz_server.base)}
    assert label in ops, f"{label} missing from the OpenAPI spec"
    op = ops[label]

    @given(case=op.as_strategy())
    @settings(max_examples=MAX_EXAMPLES, deadline=None, suppress_health_check=list(HealthCheck), database=None)
    def run(case):
        response = case.call(base_url=fuzz_server.base, timeout=120)
        check_response(response)
        case.validate_response(response, checks=CONFORMANCE)  # the status and the body are the documented ones

    run()


def test_spec_has_no_unfuzzed_operation(fuzz_server):
    labels = {f"{op.method.upper()} {op.path}" for op in operations(fuzz_server.base)}
    assert labels <= set(OPERATIONS), labels - set(OPERATIONS)


@pytest.fixture()
def client(fuzz_server):
    with httpx.Client(base_url=fuzz_server.base, timeout=60) as c:
        yield c


HOSTILE_BODIES = [
    '{"params": {"speed_rpm": 1e308}}',
    '{"params": {"m1_kg": -1}}',
    '{"params": {"material_mass_kg": NaN}}',
    '{"params": {"J1_kg_m2": Infinity}}',
    '{"params": {"k1x_N_per_m": "1e5"}}',
    '{"params": {"speed_rpm": true}}',
    '{"params": {"speed_rpm": null}}',
    '{"params": []}',
    '{"params": {"a": ' * 200 + "1" + "}" * 200 + "}",
    '[1, 2, 3]',
    '"just a string"',
    "{not json",
    "",
]


@pytest.mark.parametrize("body", HOSTILE_BODIES, ids=range(len(HOSTILE_BODIES)))
@pytest.mark.parametrize("path", ["/api/solve", "/api/sweep", "/api/scenarios", "/api/study", "/api/time"])
def test_hostile_bodies_answer_4xx(client, path, body):
    r = client.post(path, content=body, headers={"content-type": "application/json"})
    assert 400 <= r.status_code < 500
    check_response(r)


def test_ten_megabyte_body_is_refused(client):
    r = client.post("/api/solve", content=b'{"params": {"x": "' + b"a" * 10_000_000 + b'"}}',
                    headers={"content-type": "application/json"})
    assert r.status_code == 413


@pytest.mark.parametrize("ctype", ["text/plain", "application/x-www-form-urlencoded", "multipart/form-data"])
def test_wrong_content_type(client, ctype):
    r = client.post("/api/solve", content=b'{"params": {}}', headers={"content-type": ctype})
    assert 400 <= r.status_code < 500
    check_response(r)


def test_unicode_title_round_trips(client):
    title = "Siebmaschine — 篩 — 🪨 ✓ \u202e"
    saved = client.post("/api/scenarios", json={"title": title}).json()
    assert client.get(f"/api/scenarios/{saved['id']}").json()["title"] == title


@pytest.mark.parametrize("sid", ["../../etc/passwd", "..%2F..%2Fetc%2Fpasswd", "%00", "a" * 5000, "😀" * 20])
def test_ids_with_path_characters(client, sid):
    assert client.get(f"/api/scenarios/{sid}").status_code == 404


@pytest.mark.parametrize("path", ["/static/../app/web/main.py", "/static/%2e%2e/app/web/main.py", "/static/..%2fpyproject.toml",
                                  "/static/%2e%2e%2f%2e%2e%2fetc%2fpasswd", "/static//etc/passwd"])
def test_static_files_cannot_escape(client, path):
    r = client.get(path)
    assert r.status_code == 404 or "import" not in r.text
    assert "[project]" not in r.text and "root:" not in r.text


def test_errors_carry_no_stack_traces(client):
    for body in HOSTILE_BODIES:
        text = client.post("/api/solve", content=body, headers={"content-type": "application/json"}).text
        assert "Traceback" not in text and 'File "' not in text
