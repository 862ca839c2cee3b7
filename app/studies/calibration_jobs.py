"""Calibration runs of the service: a fit of scenario fields to a user's measurements, in a thread,
with progress, cancel and a time budget; finished results live in the store (id: hash of the request).

The routes (app/web/routes/calibration.py) translate HTTP into calls of `CalibrationRunner`.
"""

from __future__ import annotations

import math
from typing import Any, Iterator, Literal, Optional

from pydantic import BaseModel, ConfigDict, Field

from flipflow.core.calibration import (DEFAULT_SEED, DEFAULT_STARTS, MAX_STARTS, CalibrationCancelled, calibrate,
                              fit_field)
from flipflow.core.measurements import (BUILTIN_DATASETS, MAX_UPLOAD_BYTES, MeasurementError, MeasurementProblems,
                                        Measurements, builtin_dataset, builtin_dataset_info, parse_measurements)
from flipflow.core.row_model import CalibrationError
from flipflow.core.scenario import Scenario

from ..api.errors import ApiError, unprocessable
from .jobs import Job, JobRunner, RunState
from .runs import EndedRuns
from ..api.schemas import EXAMPLE_PRESET, ScenarioRequest, with_example
from ..api.service import Gate, resolve_request
from ..api.store import SCHEMA_VERSION, ScenarioStore, scenario_id

STRICT = ConfigDict(extra="forbid", allow_inf_nan=False)
MAX_FIT_FIELDS = 12
MAX_TIME_BUDGET_S = 300.0
CALIBRATION_ID_PATTERN = r"^ca[0-9a-f]{18}$"
# distinct speeds x (fitted fields + 1) x starts: the steady states of one Jacobian round of every start
MAX_CALIBRATION_COST = 200_000
LIMITS = {"calibration_cost": MAX_CALIBRATION_COST, "upload_bytes": MAX_UPLOAD_BYTES, "calibration_fields": MAX_FIT_FIELDS, "calibration_starts": MAX_STARTS,
          "calibration_time_budget_s": MAX_TIME_BUDGET_S}
# request examples: the first shipped data set, fitting the first field it suggests within its suggested range
EXAMPLE_DATASET = next(iter(BUILTIN_DATASETS))
EXAMPLE_FIT_FIELD, (EXAMPLE_FIT_MIN, EXAMPLE_FIT_MAX) = next(iter(builtin_dataset_info(EXAMPLE_DATASET)["fit"].items()))


class MeasurementFile(BaseModel):
    """A measurement file's text as uploaded: CSV, or JSON rows."""

    model_config = STRICT
    name: str = Field("measurements", min_length=1, max_length=200)
    format: Literal["csv", "json"] = "csv"
    # at most limits.api.upload_bytes as UTF-8, checked by `check_upload_size` (413 naming the limit)
    text: str = Field(..., description=f"the file's text, at most {MAX_UPLOAD_BYTES} bytes as UTF-8")


class FitSpec(BaseModel):
    model_config = STRICT
    field: str = Field(..., max_length=64)
    min: Optional[float] = None  # default: the valid range narrowed to ÷3 … ×3 around the start
    max: Optional[float] = None


class CalibrationRequest(ScenarioRequest):
    """Measurements (a file, or a built-in data set), the start scenario and the fields to fit."""

    model_config = with_example({"preset": EXAMPLE_PRESET, "dataset": EXAMPLE_DATASET, "starts": 1,
                                 "fit": [{"field": EXAMPLE_FIT_FIELD, "min": EXAMPLE_FIT_MIN, "max": EXAMPLE_FIT_MAX}]})
    measurements: Optional[MeasurementFile] = None
    dataset: Optional[Literal[tuple(BUILTIN_DATASETS)]] = None
    fit: list[FitSpec] = Field(..., min_length=1, max_length=MAX_FIT_FIELDS)
    starts: int = Field(DEFAULT_STARTS, ge=1, le=MAX_STARTS)
    seed: int = Field(DEFAULT_SEED, ge=0, le=2**32 - 1)
    time_budget_s: float = Field(120.0, gt=0, le=MAX_TIME_BUDGET_S)


class PreviewRequest(BaseModel):
    """Measurements to check before a fit: a file's text, or a built-in data set (one of the two)."""

    model_config = with_example({"dataset": EXAMPLE_DATASET}, STRICT)
    measurements: Optional[MeasurementFile] = None
    dataset: Optional[Literal[tuple(BUILTIN_DATASETS)]] = None


def check_upload_size(text: str) -> None:
    """413 naming limits.api.upload_bytes when the file's text is larger than it (as UTF-8)."""
    size = len(text.encode("utf-8"))
    if size > MAX_UPLOAD_BYTES:
        raise ApiError(413, f"the file has {size} bytes, more than {MAX_UPLOAD_BYTES}, the limit of measurement "
                            "uploads (limits.api.upload_bytes)", [{"field": "measurements.text", "reason": "too large"}])


def measurements_of(req: PreviewRequest | CalibrationRequest) -> Measurements:
    """The request's data set, validated; a bad file answers 422 naming its row and column."""
    if (req.measurements is None) == (req.dataset is None):
        raise unprocessable("measurements", "give measurements (a file's text) or a built-in dataset, not both")
    try:
        if req.dataset is not None:
            return builtin_dataset(req.dataset)
        m = req.measurements
        check_upload_size(m.text)
        return parse_measurements(m.text, m.name, m.format)
    except MeasurementError as exc:  # every bad row (the body lists 20, then counts the rest: "more")
        problems = exc.to_dicts() if isinstance(exc, MeasurementProblems) else [exc.to_dict()]
        raise ApiError(422, f"measurements: {exc}", [{"field": "measurements", **p} for p in problems]) from None


def check_cost(data: Measurements, fields: int, starts: int) -> None:
    """Refuse (422 naming `starts`) a fit whose estimated cost exceeds MAX_CALIBRATION_COST, before it runs."""
    speeds = len({round(r.speed_rpm, 9) for r in data.rows})
    cost = speeds * (fields + 1) * starts
    if cost > MAX_CALIBRATION_COST:
        raise unprocessable("starts", f"{speeds} distinct speeds x {fields + 1} (fields + 1) x {starts} starts = "
                                      f"{cost} steady states per round, more than {MAX_CALIBRATION_COST}: "
                                      "use fewer starts, fields or speeds")


def without_notes(result: dict[str, Any]) -> dict[str, Any]:
    """A result to store: its rows without their notes (the request's data set holds them once)."""
    return {**result, "rows": [{k: v for k, v in r.items() if k != "note"} for r in result.get("rows", [])]}


def with_notes(result: dict[str, Any], request: dict[str, Any]) -> dict[str, Any]:
    """A stored result with its rows' notes back from the request's data set (by row number)."""
    notes = {r.get("row"): r.get("note", "") for r in (request.get("dataset") or {}).get("rows", [])}
    return {**result, "rows": [{**r, "note": notes.get(r.get("row"), r.get("note", ""))}
                               for r in result.get("rows", [])]}


def status_json(st: RunState) -> dict[str, Any]:
    """A calibration's status answer: id, status (running | done | cancelled | failed | interrupted), error
    and the evaluations so far (a done one: id and status; its result is in the store)."""
    if st.status == "done":
        return {"id": st.id, "status": "done"}
    return {"id": st.id, "status": st.status, "error": st.error, "evaluations": st.done}


class CalibrationRunner:
    """The calibration job kind: checks a fit request, computes it and stores the result; app/studies/jobs.py runs
    it (under the heavy gate: a place held until the fit ends)."""

    def __init__(self, store: ScenarioStore, gate: Gate):
        self.store = store
        self.jobs = JobRunner(store, gate, "calibration", self._stored, (CalibrationCancelled,))

    @property
    def runs(self) -> dict[str, Job]:
        return self.jobs.runs

    @property
    def ended(self) -> EndedRuns:
        return self.jobs.ended

    def _stored(self, cid: str) -> int | None:
        return 0 if self.store.has_calibration(cid) else None

    def start(self, req: CalibrationRequest) -> dict[str, Any]:
        scenario, name = resolve_request(req)
        data = measurements_of(req)
        check_cost(data, len(req.fit), req.starts)
        names = [f.field for f in req.fit]
        if len(set(names)) != len(names):
            twice = next(n for n in names if names.count(n) > 1)
            raise unprocessable("fit", f"{twice} is given twice")
        for f in req.fit:
            if (f.min is None) != (f.max is None):
                raise unprocessable("fit", f"{f.field}: give both min and max, or neither (÷3 … ×3 around the start)")
        try:
            fields = [fit_field(scenario, f.field, None if f.min is None else (f.min, f.max), rows=data.rows)
                      for f in req.fit]
        except CalibrationError as exc:
            raise unprocessable("fit", str(exc)) from None
        payload = {"schema_version": SCHEMA_VERSION, "preset": name, "params": scenario.model_dump(),
                   "dataset": data.to_dict(), "fit": [f.model_dump() for f in req.fit], "starts": req.starts,
                   "seed": req.seed, "time_budget_s": req.time_budget_s}
        cid = "ca" + scenario_id(payload)[:18]
        self.jobs.start(cid, payload, 0, lambda job: self._compute(job, scenario, data, fields, req))
        return {"id": cid, "url": f"/api/calibrations/{cid}", "rows": len(data.rows)}

    def _compute(self, job: Job, scenario: Scenario, data: Measurements, fields: list, req: CalibrationRequest) -> None:
        def progress(start: int, iteration: int, chi_square: float) -> None:
            job.progress.append({"kind": "progress", "start": start, "iteration": iteration,
                                 "chi_square": chi_square if math.isfinite(chi_square) else None})
            job.done += 1
        result = calibrate(scenario, data, fields, req.starts, req.seed, req.time_budget_s, progress, job.cancel.is_set)
        self.store.put_calibration(job.id, job.spec, without_notes(result.to_dict()))

    def status(self, cid: str) -> dict[str, Any]:
        """id, status (running | done | cancelled | failed | interrupted), error and the evaluations so far."""
        return status_json(self.jobs.state(cid))

    def get(self, cid: str) -> dict[str, Any]:
        """The stored request and result once done; while running, the status and request; once failed or
        cancelled, only id, status and reason (nothing else is kept)."""
        st = self.jobs.state(cid)
        stored = self.store.get_calibration(cid) if st.status == "done" else None
        if stored is not None:
            return {"id": cid, "status": "done", "request": stored["spec"],
                    "result": with_notes(stored["results"], stored["spec"])}
        return {**status_json(st), **({"request": st.job.spec} if st.job is not None else {})}

    def follow(self, cid: str) -> Iterator[dict[str, Any]]:
        """Progress lines ({kind: progress, start, iteration, chi_square}) until {kind: done|cancelled|failed}."""
        sent = 0

        def lines(st: RunState) -> Iterator[dict[str, Any]]:
            nonlocal sent
            new, sent = st.lines_since(sent)
            yield from new
            if st.status != "running":
                yield {"kind": st.status, **({"error": st.error} if st.error else {})}
        return self.jobs.follow(cid, lines)

    def cancel(self, cid: str) -> dict[str, Any]:
        st = self.jobs.cancel(cid)  # 404 for unknown ids
        return {"id": cid, "status": "cancelling" if st.job is not None else "done"}
