"""The dashboard's JavaScript unit tests (tests/js/*.test.mjs: unit conversions and formats) under
node's own test runner, so a wrong factor in static/js fails without a browser."""

from __future__ import annotations

import subprocess

import pytest

from .servers import REPO

pytestmark = pytest.mark.node


def test_the_javascript_unit_tests_pass():
    files = sorted(str(p.relative_to(REPO)) for p in (REPO / "tests" / "js").glob("*.test.mjs"))
    assert files, "no JavaScript test files"
    out = subprocess.run(["node", "--test", *files], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stdout[-4000:] + out.stderr[-2000:]
    assert "# fail 0" in out.stdout and "# pass 0" not in out.stdout
