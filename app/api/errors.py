"""Errors in the API's one shape: {"message", "detail": [{"field", "reason"}]}, naming the valid range."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from pydantic import ValidationError

if TYPE_CHECKING:  # the library raises ApiError without the web stack: responses are made in the server
    from fastapi.responses import JSONResponse

from flipflow.core.scenario import NUMERIC_FIELDS, field_range

MAX_DETAIL_ITEMS = 20  # an error body lists this many problems, then {"more": N}
MAX_TEXT = 500  # characters of one field name or reason


class ApiError(Exception):
    """An HTTP error with the API's body; raised by the service layer and the routes."""

    def __init__(self, status: int, message: str, detail: list[dict[str, str]] | None = None,
                 headers: dict[str, str] | None = None):
        super().__init__(message)
        self.status, self.message, self.detail, self.headers = status, message, detail or [], headers


def unprocessable(field: str, reason: str) -> ApiError:
    return ApiError(422, f"{field}: {reason}", [{"field": field, "reason": reason}])


def busy(what: str, retry_after_s: int = 2) -> ApiError:
    return ApiError(503, f"the server is busy with {what}; retry shortly", headers={"Retry-After": str(retry_after_s)})


def _reason(err: dict[str, Any], field: str) -> str:
    if field in NUMERIC_FIELDS and err["type"] in ("greater_than_equal", "less_than_equal", "finite_number"):
        lo, hi = field_range(field)
        value = err.get("input")
        shown = repr(value) if not isinstance(value, float) else f"{value:g}"
        return f"{shown} is outside the valid range [{lo:g}, {hi:g}]"
    if err["type"] == "extra_forbidden":
        return "unknown field"
    return str(err["msg"])


def request_field(loc: tuple) -> str:
    """The request field an error is about: its last name, with the list positions after it
    (`values[0]`); "body" for the body as a whole (e.g. malformed JSON)."""
    if "[key]" in loc and len(loc) >= 3:  # a dict key that is not allowed: name the dict and the key
        return f"{loc[-3]}.{loc[-2]}"
    if "targets" in loc:  # a design target: its name and the band and end (targets.main_stroke_m.pass.1)
        return ".".join(str(p) for p in loc[loc.index("targets"):])
    name, index = None, ""
    for part in loc:
        if part == "body":
            continue
        if isinstance(part, int):
            index += f"[{part}]"
        else:
            name, index = str(part), ""
    return name + index if name else "body"


def field_errors(exc: ValidationError) -> list[dict[str, str]]:
    """[{field, reason}] for every error of a scenario validation; a cross-field rule is reported on its field."""
    out = []
    for err in exc.errors():
        loc = [str(p) for p in err["loc"] if p not in ("body", "params")]
        field = loc[-1] if loc else "scenario"
        reason = _reason(err, field)
        if not loc and "centroid_angle_deg" in reason:
            field = "centroid_angle_deg"
        out.append({"field": field, "reason": reason.removeprefix("Value error, ")})
    return out


def validation_error(exc: ValidationError) -> ApiError:
    items = field_errors(exc)
    return ApiError(422, "; ".join(f"{i['field']}: {i['reason']}" for i in items), items)


def error_body(message: str, detail: list[dict[str, str]]) -> dict[str, Any]:
    """The error body, bounded: the first MAX_DETAIL_ITEMS problems, then how many more there were."""
    shown = [{k: v if isinstance(v, (int, type(None))) else str(v)[:MAX_TEXT] for k, v in item.items()}
             for item in detail[:MAX_DETAIL_ITEMS]]
    body: dict[str, Any] = {"message": message[:2000], "detail": shown}
    if len(detail) > MAX_DETAIL_ITEMS:
        body["more"] = len(detail) - MAX_DETAIL_ITEMS
    return body


def error_response(exc: ApiError) -> JSONResponse:
    from fastapi.responses import JSONResponse

    return JSONResponse(error_body(exc.message, exc.detail), status_code=exc.status, headers=exc.headers)


def request_validation_response(errors: list[dict[str, Any]]) -> JSONResponse:
    """422 for a request FastAPI could not parse or validate, each problem named by its field."""
    items = [{"field": request_field(tuple(e.get("loc", ()))), "reason": str(e.get("msg", "invalid"))[:300]}
             for e in errors]
    message = "; ".join(f"{i['field']}: {i['reason']}" for i in items[:MAX_DETAIL_ITEMS])
    from fastapi.responses import JSONResponse

    return JSONResponse(error_body(message, items), status_code=422)
