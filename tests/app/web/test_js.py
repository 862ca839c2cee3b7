"""The dashboard's JavaScript unit tests (tests/js/*.test.mjs: unit conversions and formats, the view and
its share-link encoding, the figure builder, the headline) under node's own test runner, so a wrong factor
in static/js fails without a browser. The schema and a solve body they read are written once here
(tests/js/served.mjs computes them itself when node runs alone)."""

from __future__ import annotations

import json
import os
import subprocess

import pytest

import flipflow

from tests.support.servers import REPO

pytestmark = pytest.mark.node


def test_the_javascript_unit_tests_pass(tmp_path):
    files = sorted(str(p.relative_to(REPO)) for p in (REPO / "tests" / "js").glob("*.test.mjs"))
    assert files, "no JavaScript test files"
    served = tmp_path / "served.json"
    solve = flipflow.Model(flipflow.load_preset("paper-calibrated")).solve().api_body
    served.write_text(json.dumps({"schema": flipflow.schema(), "solve": solve}))
    env = {**os.environ, "FLIPFLOW_SERVED_JSON": str(served)}
    out = subprocess.run(["node", "--test", *files], cwd=REPO, capture_output=True, text=True, timeout=300, env=env)
    assert out.returncode == 0, out.stdout[-4000:] + out.stderr[-2000:]
    assert "# fail 0" in out.stdout and "# pass 0" not in out.stdout
