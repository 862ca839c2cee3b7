"""Frame pacing of the 3D viewer's page: `static/js/viewer-pacing.js`, inlined into viser's client page
ahead of viser's own script, so that the viewer (same-origin, sharing the dashboard's thread) renders
at most half of the time and never freezes the dashboard that frames it. Its CSP hash is one of the
viewer page's script sources (`app.viewer.guard.viewer_csp`)."""

from __future__ import annotations

import base64
import hashlib
from functools import cache
from pathlib import Path

PACING_JS = Path(__file__).resolve().parents[2] / "static" / "js" / "viewer-pacing.js"


@cache
def pacing_script() -> str:
    return PACING_JS.read_text(encoding="utf-8")


def pacing_source() -> str:
    """The CSP source of the inline pacing script."""
    return "'sha256-" + base64.b64encode(hashlib.sha256(pacing_script().encode()).digest()).decode() + "'"


def with_pacing(index_html: bytes) -> bytes:
    """viser's client page with the pacing script first in its head."""
    head = b"<head>"
    at = index_html.find(head)
    if at < 0:
        raise ValueError("viser's index.html has no <head>")
    at += len(head)
    return index_html[:at] + b"<script>" + pacing_script().encode() + b"</script>" + index_html[at:]
