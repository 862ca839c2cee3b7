"""Ids of stored payloads and cached results: the SHA-256 of a payload's canonical JSON (no web, no
store: the library computes the same ids)."""

from __future__ import annotations

import hashlib
import json
from typing import Any

ID_LENGTH = 20


def canonical_json(payload: dict[str, Any]) -> str:
    """Sorted keys, compact separators, floats in shortest round-trip form (Python's repr)."""
    return json.dumps(payload, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)


def scenario_id(payload: dict[str, Any]) -> str:
    """The id of a stored payload: the first 20 hex digits of the SHA-256 of its canonical JSON."""
    return hashlib.sha256(canonical_json(payload).encode("utf-8")).hexdigest()[:ID_LENGTH]
