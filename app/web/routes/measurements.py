"""Recordings from the machine over HTTP: upload and process, fetch by id, the shipped example."""

from __future__ import annotations

from typing import Annotated, Any

from fastapi import APIRouter, Path

from ...measurements.service import MEASUREMENT_ID_PATTERN, MeasurementRequest, MeasurementService, example_upload

MeasurementId = Annotated[str, Path(pattern=MEASUREMENT_ID_PATTERN, description="an id from POST /api/measurements")]


def router(service: MeasurementService) -> APIRouter:
    r = APIRouter()

    @r.post("/api/measurements")
    def create(req: MeasurementRequest) -> dict[str, Any]:
        """Process a recording with its sensor map: per steady segment the orbits per sensor and the model's
        at the same point; the id is the hash of the recording, the map and the scenario (stored once)."""
        return service.create(req)

    @r.get("/api/measurements/example")
    def example() -> dict[str, Any]:
        """The shipped example (the default machine through a run-up, four accelerometers in g) as an upload."""
        return example_upload()

    @r.get("/api/measurements/{mid}")
    def get(mid: MeasurementId) -> dict[str, Any]:
        return service.get(mid)

    return r
