"""Every POST body of the API has one example in the OpenAPI document, and that example works.

/docs (Swagger UI 5, OpenAPI 3.1) prefills "Try it out" with the media type's example, else the body
schema's first `examples` entry; without one it invents placeholders ("preset": "string") that answer 422.
Each example is posted to the real server (3D viewer on) exactly as /docs would send it.
"""

from __future__ import annotations

from typing import Any

import httpx
import pytest
from pydantic import BaseModel

from flipflow.app.studies import calibration_jobs as calibration, study_specs
from flipflow.app.api import schemas
from flipflow.app.web.routes import viewer

VIEWER_ENV = {"FLIPFLOW_VIEWER_ENABLED": "true", "FLIPFLOW_VIEWER_PORT": "0"}
STREAMED = {"/api/sweep", "/api/time", "/api/study"}  # NDJSON answers: read to the end
STARTED = {"/api/studies": "/api/studies/{}/cancel", "/api/calibrations": "/api/calibrations/{}/cancel"}
ACCEPTED = {path: (200, 202) for path in STARTED}  # a study or fit starting (or already stored)


@pytest.fixture(scope="module")
def client(live_server_factory):
    with httpx.Client(base_url=live_server_factory(VIEWER_ENV), timeout=120) as c:
        yield c


@pytest.fixture(scope="module")
def openapi(client) -> dict[str, Any]:
    return client.get("/openapi.json").json()


def json_posts(doc: dict[str, Any]) -> list[tuple[str, dict[str, Any]]]:
    """(path, JSON media type) of every POST operation with a JSON request body."""
    return [(path, op["requestBody"]["content"]["application/json"]) for path, ops in doc["paths"].items()
            for method, op in ops.items()
            if method == "post" and "application/json" in op.get("requestBody", {}).get("content", {})]


def prefilled_body(doc: dict[str, Any], media: dict[str, Any]) -> Any:
    """The body Swagger UI prefills: the media type's example, else the body schema's first example."""
    if "example" in media:
        return media["example"]
    if "examples" in media:
        return next(iter(media["examples"].values()))["value"]
    schema = media["schema"]
    if "$ref" in schema:
        schema = doc["components"]["schemas"][schema["$ref"].rsplit("/", 1)[-1]]
    examples = schema.get("examples") or []
    assert examples, "no example: Swagger UI would invent placeholder values"
    return examples[0]


def post(client: httpx.Client, path: str, body: Any) -> tuple[int, Any]:
    """Status and JSON answer (the NDJSON lines of a streamed one) of posting `body`."""
    with client.stream("POST", path, json=body) as r:
        text = r.read().decode()
    if r.headers["content-type"].startswith("application/x-ndjson"):
        return r.status_code, [line for line in text.splitlines() if line]
    return r.status_code, r.json() if text else None


def test_the_document_lists_every_post_body(openapi):
    paths = {path for path, _ in json_posts(openapi)}
    assert {"/api/solve", "/api/window", "/api/same-machine", "/api/runup", "/api/springs", "/api/sweep",
            "/api/time", "/api/study", "/api/scenarios", "/api/studies", "/api/calibrations/preview",
            "/api/calibrations", "/api/viewer/scene"} <= paths


def test_every_prefilled_body_is_answered(client, openapi):
    failures = []
    for path, media in json_posts(openapi):
        try:
            body = prefilled_body(openapi, media)
        except AssertionError as missing:
            failures.append(f"{path}: {missing}")
            continue
        status, answer = post(client, path, body)
        if status not in ACCEPTED.get(path, (200,)):
            failures.append(f"{path} {body} -> {status} {answer}")
        elif path in STARTED:
            client.post(STARTED[path].format(answer["id"]))  # no run outlives the test
        elif path in STREAMED:
            assert answer and '"error"' not in answer[-1], (path, answer[-1:])
    assert not failures, "\n".join(failures)


def test_springs_example_is_the_papers_spring_by_e_and_g(client, openapi):
    media = dict(json_posts(openapi))["/api/springs"]
    body = prefilled_body(openapi, media)
    assert "shore_hs" not in body
    answer = client.post("/api/springs", json=body).json()
    assert answer["E_MPa"] == pytest.approx(1.8) and answer["G_MPa"] == pytest.approx(0.6)
    assert answer["kx_one_kN_per_m"] == pytest.approx(285.36, abs=0.01)  # core/springs.py: K_x of the paper's spring
    assert answer["ky_one_kN_per_m"] == pytest.approx(2331.5, abs=0.1)


def request_models() -> list[type[BaseModel]]:
    """Every request model of the API's modules, subclasses included (an example is inherited)."""
    found = []
    for module in (schemas, study_specs, calibration, viewer):
        for value in vars(module).values():
            if isinstance(value, type) and issubclass(value, BaseModel) and value.__module__ == module.__name__:
                found.append(value)
    return found


@pytest.mark.parametrize("model", request_models(), ids=lambda m: m.__name__)
def test_an_example_fits_its_model(model):
    """An example (own or inherited) validates against the model: no subclass lacks a required field."""
    for example in model.model_json_schema().get("examples", []):
        model.model_validate(example)
