"""The error responses of openapi.json as the API answers them: `{message, detail: [{field, reason, ...}],
more?}` (app.api.errors.error_body), for every status an operation can get from the routes or the guards in
front of them (app.api.security, app.web.server), instead of FastAPI's HTTPValidationError for 422 only."""

from __future__ import annotations

from typing import Any

ERROR_SCHEMA = {
    "title": "Error", "type": "object", "required": ["message", "detail"],
    "properties": {
        "message": {"type": "string", "description": "what is wrong, in words"},
        "detail": {"type": "array", "items": {"$ref": "#/components/schemas/ErrorItem"},
                   "description": "each problem: the field (or header, row, column) and the reason"},
        "more": {"type": "integer", "description": "problems beyond the ones listed"},
    },
}
ERROR_ITEM_SCHEMA = {
    "title": "ErrorItem", "type": "object", "additionalProperties": True,
    "properties": {"field": {"type": "string"}, "reason": {"type": "string"}},
}
ERRORS = {
    "400": "the Host header names no allowed host (FLIPFLOW_ALLOWED_HOSTS)",
    "401": "FLIPFLOW_API_TOKEN is set and Authorization: Bearer is missing or wrong",
    "403": "another origin, a cross-site request, or FLIPFLOW_READ_ONLY",
    "404": "no such id",
    "408": "the request body did not arrive in time",
    "413": "the body (or an upload) exceeds its limit, named in the message",
    "415": "neither a JSON content type nor X-Flipflow: 1",
    "422": "a field's value is refused: the field and the reason",
    "429": "too many requests of this client (Retry-After)",
    "503": "busy: no free slot, or this client's share taken (Retry-After)",
    "507": "the store's quota is full",
}
GET_ERRORS = ("400", "404", "422", "503")


def error_responses(method: str) -> dict[str, Any]:
    codes = GET_ERRORS if method in ("get", "head") else tuple(ERRORS)
    ref = {"application/json": {"schema": {"$ref": "#/components/schemas/Error"}}}
    return {code: {"description": ERRORS[code], "content": ref} for code in codes}


def install(app: Any) -> None:
    """Patch `app.openapi` so that its document declares the real error model and responses."""
    build = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema and app.openapi_schema.get("x-flipflow-errors"):
            return app.openapi_schema
        doc = build()
        schemas = doc.setdefault("components", {}).setdefault("schemas", {})
        schemas.pop("HTTPValidationError", None)
        schemas.pop("ValidationError", None)
        schemas.update({"Error": ERROR_SCHEMA, "ErrorItem": ERROR_ITEM_SCHEMA})
        for operations in doc.get("paths", {}).values():
            for method, op in operations.items():
                op.setdefault("responses", {}).update(error_responses(method))
        doc["x-flipflow-errors"] = True
        app.openapi_schema = doc
        return doc

    app.openapi = openapi
