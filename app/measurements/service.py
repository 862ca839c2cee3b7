"""Recordings over HTTP: POST /api/measurements processes an uploaded recording (JSON text, like a
calibration upload) with its sensor map against a scenario and stores the processed orbits and the
recording's hash — never the raw samples; the id is the hash of (recording hash, sensor map,
scenario), so the same upload is processed and stored once. The routes are app/web/routes/measurements.py.
"""

from __future__ import annotations

import hashlib
import math
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field

from flipflow.core.orbits import ProcessedRecording, process_recording
from flipflow.core.recording import API_BODY_BYTES, API_LIMITS, RecordingError, SensorMap, parse_recording, parse_sensor_map
from flipflow.core.recording_example import generate_example
from flipflow.core.recording_rows import recording_rows
from flipflow.core.scenario import ValidationError

from ..api.errors import ApiError, field_errors
from .view import figure_sources, measure_body
from ..api.schemas import EXAMPLE_PRESET, ScenarioRequest, with_example
from ..api.service import Gate, resolve_request
from ..api.store import SCHEMA_VERSION, ScenarioStore, canonical_json

STRICT = ConfigDict(extra="forbid", allow_inf_nan=False)
MEASUREMENT_ID_PATTERN = r"^me[0-9a-f]{18}$"
LIMITS = {"recording_bytes": API_LIMITS.max_bytes, "recording_channels": API_LIMITS.max_channels,
          "recording_duration_s": API_LIMITS.max_duration_s, "recording_body_bytes": API_BODY_BYTES}


def small_example_text(speed_rpm: float = 813.0, rate_hz: float = 400.0, seconds: float = 1.5) -> str:
    """A short steady recording of one accelerometer in g on an ellipse (the request's example in /docs)."""
    w = speed_rpm * math.pi / 30
    rows = [f"{i / rate_hz:.6g},{-0.45 * math.cos(w * i / rate_hz):.6g},{-0.15 * math.sin(w * i / rate_hz):.6g}"
            for i in range(int(seconds * rate_hz))]
    return "time_s,ch1,ch2\n" + "\n".join(rows) + "\n"


class RecordingFile(BaseModel):
    """A recording's text as uploaded: CSV or NDJSON with time_s and one column per channel."""

    model_config = STRICT
    name: str = Field("recording", min_length=1, max_length=200)
    format: Literal["csv", "ndjson"] = "csv"
    text: str = Field(..., max_length=API_LIMITS.max_bytes)


class MeasurementRequest(ScenarioRequest):
    """A recording, its sensor map and the scenario the model runs (preset, params)."""

    model_config = with_example({"preset": EXAMPLE_PRESET, "recording": {"name": "rec.csv", "format": "csv",
                                 "text": small_example_text()},
                                 "sensors": {"sensors": [{"name": "feed_left", "frame": "main", "x_m": -2.3,
                                                          "y_m": 0.4, "channels": {"x": "ch1", "y": "ch2"},
                                                          "axes": "screen", "unit": "g"}]}})
    recording: RecordingFile
    sensors: dict[str, Any] = Field(..., description="the sensor map (GET /api/schema measurements.recordings)")


def refused(exc: RecordingError, where: str) -> ApiError:
    """422 naming the row and column (or the map's field)."""
    status = 413 if "max_bytes" in exc.reason else 422
    return ApiError(status, f"{where}: {exc}", [{"field": where, **exc.to_dict()}])


def measurement_id(digest: str, sensors: SensorMap, params: dict[str, Any]) -> str:
    key = canonical_json({"schema_version": SCHEMA_VERSION, "recording_sha256": digest,
                          "sensors": sensors.model_dump(), "params": params})
    return "me" + hashlib.sha256(key.encode()).hexdigest()[:18]


class MeasurementService:
    """Processes recordings under the heavy gate and keeps the results in the store."""

    def __init__(self, store: ScenarioStore, gate: Gate):
        self.store, self.gate = store, gate

    def create(self, req: MeasurementRequest) -> dict[str, Any]:
        scenario, preset = resolve_request(req)
        try:
            sensors = parse_sensor_map(req.sensors)
        except RecordingError as exc:
            raise refused(exc, "sensors") from None
        text = req.recording.text.encode("utf-8")
        mid = measurement_id(hashlib.sha256(text).hexdigest(), sensors, scenario.model_dump())
        if (stored := self.store.get_measurement(mid)) is not None:
            return {"id": mid, "stored": True, **stored["results"]}
        with self.gate.held():
            try:
                rec = parse_recording(text, req.recording.name, sensors, req.recording.format, API_LIMITS)
                result = process_recording(rec, sensors, scenario)
            except RecordingError as exc:
                raise refused(exc, "recording") from None
            except ValidationError as exc:
                raise ApiError(422, "the same machine at a segment's speed leaves the valid ranges",
                               field_errors(exc)) from None
            except ValueError as exc:  # the model refuses the machine at a segment's speed (not finite, ...)
                raise ApiError(422, f"scenario: {exc}", [{"field": "scenario", "reason": str(exc)}]) from None
        results = {**measure_body(result), "figures": figure_sources(result), "preset": preset,
                   "params": scenario.model_dump(), "calibration": calibration_upload(result)}
        self.store.put_measurement(mid, {"recording": rec.summary(), "sensors": sensors.model_dump(),
                                         "preset": preset, "params": scenario.model_dump()}, results)
        return {"id": mid, "stored": False, **results}

    def get(self, mid: str) -> dict[str, Any]:
        stored = self.store.get_measurement(mid)
        if stored is None:
            raise ApiError(404, f"no measurement with id {mid!r}")
        return {"id": mid, **stored["results"]}


def calibration_upload(result: ProcessedRecording) -> dict[str, Any]:
    """The recording's calibration rows as a JSON upload of POST /api/calibrations ({"rows", "points"})."""
    data = recording_rows(result).to_dict()
    return {"rows": [{k: v for k, v in r.items() if k != "row"} for r in data["rows"]], "points": data["points"]}


def example_upload() -> dict[str, Any]:
    """The shipped example as an upload: its recording's text and its sensor map."""
    text, sensors, _ = generate_example()
    return {"recording": {"name": "example-recording.csv", "format": "csv", "text": text}, "sensors": sensors}
