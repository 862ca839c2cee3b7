"""Every citation of the model specification a user can meet ("MODEL.md s.6", "MODEL.md s.6/s.7",
"MODEL.md section 5": the validation report, the schema and presets the dashboard shows, the page's own
files) names a numbered section of the model page (/model, anchors s0, s1, ...), and the report's
reproduction summary is served for the dashboard's first screen."""

from __future__ import annotations

import re
from pathlib import Path

import httpx
import pytest

from flipflow.app.report.build import reproduction_summary
from tests.support.servers import RunningServer

STATIC = Path(__file__).resolve().parents[3] / "static"
CITED = re.compile(r"MODEL\.md (?:s\.|section )(\d+)((?:\s*/\s*s\.\d+)*)")


def sections_cited(text: str) -> set[str]:
    return {n for m in CITED.finditer(text) for n in re.findall(r"\d+", m.group(0).replace("MODEL.md", ""))}


@pytest.fixture(scope="module")
def client(tmp_path_factory):
    srv = RunningServer(tmp_path_factory.mktemp("citations-data")).start()
    with httpx.Client(base_url=srv.base, timeout=300) as c:
        yield c
    srv.stop()


def test_every_cited_section_is_a_numbered_section_of_the_model_page(client):
    page = client.get("/model").text
    anchors = set(re.findall(r'<h2 id="s(\d+)">\1\. ', page))
    assert {str(n) for n in range(10)} <= anchors  # the specification's sections 0-9
    texts = {"report": client.get("/api/report").text, "schema": client.get("/api/schema").text,
             "presets": client.get("/api/presets").text}
    texts.update({str(p.relative_to(STATIC)): p.read_text(encoding="utf-8")
                  for p in STATIC.rglob("*") if p.suffix in (".html", ".js", ".md") and p.is_file()})
    cited = {name: sections_cited(text) for name, text in texts.items()}
    assert cited["report"] >= {"0", "6", "7", "8", "9"} and cited["presets"] >= {"7", "8"}
    missing = {name: sorted(s - anchors) for name, s in cited.items() if s - anchors}
    assert missing == {}


def test_the_reproduction_summary_is_the_reports(client):
    report = client.get("/api/report").json()
    summary = client.get("/api/report/summary").json()
    counts = report["summary"][report["default_preset"]]
    assert summary == {"preset": report["default_preset"], "figures": len(report["table"]), "counts": counts,
                       "section": "summary-section"}
    assert counts["reproduced"] == 9 and counts["contradicts the model"] == 22 and len(report["table"]) == 71
    assert reproduction_summary(None) == summary  # asked before the report is built: the same counts
