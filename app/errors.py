"""Validation errors as 'field: reason' pairs that name the valid range."""

from __future__ import annotations

from typing import Any

from pydantic import ValidationError

from core.scenario import NUMERIC_FIELDS, field_range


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
    """[{field, reason}] for every error; a cross-field rule is reported on its field."""
    out = []
    for err in exc.errors():
        loc = [str(p) for p in err["loc"] if p not in ("body", "params")]
        field = loc[-1] if loc else "scenario"
        reason = _reason(err, field)
        if not loc and "centroid_angle_deg" in reason:
            field = "centroid_angle_deg"
        out.append({"field": field, "reason": reason.removeprefix("Value error, ")})
    return out
