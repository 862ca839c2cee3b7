"""The design report: its HTML against POST /api/solve, its PDF, a link's optional sections, bad input.

Against the real server (uvicorn, SQLite, Debian's chromium for the figures and the PDF); the numbers
are read back from the HTML, in the display units asked for, and compared with the API's JSON.
"""

from __future__ import annotations

import io
import json
import re
from html.parser import HTMLParser
from pathlib import Path

import httpx
import pytest

from flipflow.app.cli.commands import main
from flipflow.app.design_report.format import fmt_num

from tests.support.servers import RunningServer
from tests.support.waiting import wait_until

CHROMIUM = Path("/usr/bin/chromium")
needs_chromium = pytest.mark.skipif(not CHROMIUM.is_file(), reason="Debian's chromium is not installed")
SECTIONS = ("title", "verdicts", "checks", "resonance", "steady", "fig9", "sweep", "window", "assumptions")
KPI_LABELS = ("machine index K", "main-frame stroke", "floating-frame stroke", "floating-frame acceleration",
              "dynamic force on the foundation", "nearest resonance margin")


class Cells(HTMLParser):
    """Every element with a data-* attribute: [(tag, attrs, text)], and the page's plain text."""

    def __init__(self, html: str):
        super().__init__()
        self.found: list[tuple[str, dict[str, str], list[str]]] = []
        self.open: list[tuple[str, dict[str, str], list[str]]] = []
        self.text: list[str] = []
        self.feed(html)

    def handle_starttag(self, tag, attrs):
        a = {k: v or "" for k, v in attrs}
        if tag in ("svg", "style"):
            self.open.append((tag, a, []))
            return
        if any(k.startswith("data-") for k in a):
            self.open.append((tag, a, []))

    def handle_endtag(self, tag):
        if self.open and self.open[-1][0] == tag:
            t, a, parts = self.open.pop()
            if t not in ("svg", "style"):
                self.found.append((t, a, parts))
            for _, _, outer in self.open:
                outer.extend(parts)

    def handle_data(self, data):
        if any(t in ("svg", "style") for t, _, _ in self.open):
            return
        self.text.append(data)
        if self.open:
            self.open[-1][2].append(data)

    def where(self, **attrs: str) -> list[str]:
        """The texts of the elements with these data-* attributes (name_with_underscores = value)."""
        want = {f"data-{k.replace('_', '-')}": v for k, v in attrs.items()}
        return ["".join(p).strip() for _, a, p in self.found if all(a.get(k) == v for k, v in want.items())]

    def attr_values(self, name: str) -> list[str]:
        return [a[name] for _, a, _ in self.found if name in a]


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    srv = RunningServer(tmp_path_factory.mktemp("design-report-data")).start()
    yield srv
    srv.stop()


@pytest.fixture(scope="module")
def client(server):
    with httpx.Client(base_url=server.base, timeout=300) as c:
        yield c


def saved(client: httpx.Client, body: dict) -> str:
    r = client.post("/api/scenarios", json=body)
    assert r.status_code == 200, r.text
    return r.json()["id"]


def report(client: httpx.Client, sid: str, **query: str) -> httpx.Response:
    r = client.get(f"/api/scenarios/{sid}/report", params=query)
    assert r.status_code == 200, r.text
    return r


@needs_chromium
def test_the_default_preset_report_has_every_section_with_the_numbers_of_api_solve(client):
    sid = saved(client, {"view": {}})
    r = report(client, sid, format="html", units="um", freq="rpm", amplitude="p-p")
    assert r.headers["content-type"].startswith("text/html") and "<script" not in r.text
    page = Cells(r.text)
    assert [s for s in page.attr_values("data-section")] == list(SECTIONS)
    solved = client.post("/api/solve", json={}).json()
    kpis = solved["design_checks"]["kpis"]
    # the verdict row as the dashboard prints it: 4 significant digits, µm, ratios in %
    factors = {"machine_index": 1, "main_stroke": 1000, "floating_stroke": 1000, "floating_accel": 1,
               "foundation_force": 100, "resonance_margin": 100}
    for name, factor in factors.items():
        shown = page.where(kpi=name)
        assert shown == [fmt_num(float(f"{kpis[name]['value'] * factor:.4g}"), 4)], name
        assert float(shown[0]) == pytest.approx(kpis[name]["value"] * factor, rel=5e-4)
    statuses = [t for _, a, p in page.found if "data-status" in a for t in ["".join(p)]]
    assert statuses == [kpis[n]["status"] for n in factors]
    # the headline table: peak-to-peak in µm (1 decimal), offsets in µm, φ in rad
    for dof in ("x1", "y1", "x2", "y2"):
        amp = float(page.where(dof=dof, case="with_impact", stat="amplitude")[0])
        assert amp == pytest.approx(2000 * solved["with_impact"][dof]["amplitude_mm"], abs=0.051)
        off = float(page.where(dof=dof, case="with_impact", stat="offset")[0])
        assert off == pytest.approx(1000 * solved["with_impact"][dof]["offset_mm"], abs=0.051)
        wo = float(page.where(dof=dof, case="without_impact", stat="amplitude")[0])
        assert wo == pytest.approx(2000 * solved["without_impact"][dof]["amplitude_mm"], abs=0.051)
    phi = float(page.where(dof="phi", case="with_impact", stat="amplitude")[0])
    assert phi == pytest.approx(2 * solved["with_impact"]["phi"]["amplitude_rad"], rel=1e-3)
    text = " ".join(page.text)
    for f in solved["natural_frequencies_hz"]:  # in rpm, one decimal
        assert f"{60 * f:.1f}" in text
    flagged = [m for m in solved["design_checks"]["resonance_margins"] if m["flagged"]]
    assert len(page.where(flagged="true")) == len(flagged) > 0
    for w in solved["design_checks"]["warnings"]:
        assert w in text
    assert "speed n [rpm]" in r.text and "amplitude p-p [µm]" in r.text  # axis titles in the chosen units
    assert "Figures drawn by Plotly (kaleido)." in text
    assert len(re.findall(r"<svg", r.text)) >= 7 and "data-figure=\"campbell\"" in r.text
    assert "this design: excitation = unbalance" in text and "/report" in text  # assumptions and the paper
    assert f'href="{client.base_url}/s/{sid}"' in r.text  # the share link, absolute


@needs_chromium
def test_the_pdf_is_a_valid_pdf_of_a_few_pages_holding_the_verdicts(client):
    pypdf = pytest.importorskip("pypdf")
    sid = saved(client, {"params": {"material_mass_kg": 7000}, "view": {}})
    r = report(client, sid, format="pdf", paper="Letter")
    assert r.headers["content-type"] == "application/pdf" and r.content.startswith(b"%PDF-")
    pdf = pypdf.PdfReader(io.BytesIO(r.content))
    assert 8 <= len(pdf.pages) <= 30
    width, height = float(pdf.pages[0].mediabox.width), float(pdf.pages[0].mediabox.height)
    assert (width, height) == pytest.approx((612, 792), abs=2)  # Letter, in points
    text = " ".join(p.extract_text() for p in pdf.pages)
    solved = client.post("/api/solve", json={"params": {"material_mass_kg": 7000}}).json()
    for label in KPI_LABELS:
        assert label in text
    for name, v in solved["design_checks"]["kpis"].items():
        factor = {"foundation_force": 100, "resonance_margin": 100, "main_stroke": 1, "floating_stroke": 1}.get(name, 1)
        assert fmt_num(float(f"{v['value'] * factor:.4g}"), 4) in text, name
    assert "Design checks" in text and "Assumptions and the paper" in text


def finished(client: httpx.Client, url: str, body: dict, status_of) -> str:
    started = client.post(url, json=body)
    assert started.status_code == 200, started.text
    rid = started.json()["id"]
    wait_until(lambda: status_of(client.get(f"{url}/{rid}").json()) != "running", timeout=600, interval=0.2,
               what=f"{url} to finish")
    assert status_of(client.get(f"{url}/{rid}").json()) == "done"
    return rid


@needs_chromium
def test_a_link_with_case_a_a_calibration_and_an_optimisation_reports_those_sections(client):
    cid = finished(client, "/api/calibrations", {"preset": "paper-printed", "dataset": "paper-section4",
                                                  "fit": [{"field": "J1_kg_m2"}], "starts": 1, "seed": 1},
                   lambda b: b["status"])
    fitted = client.get(f"/api/calibrations/{cid}").json()["result"]["fitted"]["J1_kg_m2"]
    oid = finished(client, "/api/studies", {"kind": "optimize", "optimize": {
        "vary": [{"field": "speed_rpm", "min": 700, "max": 900}],
        "objectives": [{"metric": "floating_stroke_m", "sense": "maximize"}],
        "constraints": [{"metric": "resonance_margin_min", "sense": ">=", "limit": 0.10}],
        "seed": 2, "popsize": 3, "maxiter": 2}}, lambda b: b["status"])
    sob = finished(client, "/api/studies", {"kind": "sobol", "sobol": {"n": 8, "seed": 1, "fields": [
        {"field": "k2x_N_per_m", "dist": "uniform", "a": 3e6, "b": 4e6}]}}, lambda b: b["status"])
    view = {"units": {"len": "mm", "freq": "Hz", "amp": "0pk"},
            "caseA": {"preset": "paper-calibrated", "params": {"material_mass_kg": 5000}},
            "provenance": {"J1_kg_m2": {"value": fitted["value"], "calibration": cid,
                                        "text": f"calibrated: to paper-section4 ({fitted['value']:.6g})"}},
            "studies": {"optimize": oid, "sobol": sob}}
    sid = saved(client, {"params": {"J1_kg_m2": fitted["value"]}, "view": view})
    page = Cells(report(client, sid).text)
    assert page.attr_values("data-section") == [*SECTIONS[:-1], "compare", "calibration", "sobol", "optimize",
                                                "assumptions"]
    a_body = client.post("/api/solve", json={"params": {"material_mass_kg": 5000}}).json()
    assert page.where(case="A")[0] == fmt_num(float(f"{a_body['design_checks']['kpis']['machine_index']['value']:.4g}"), 4)
    assert page.where(fitted="J1_kg_m2") == [fmt_num(fitted["value"], 6)]
    assert page.where(provenance="J1_kg_m2")[0].startswith("calibrated: to paper-section4")
    assert page.where(constraint="resonance_margin_min") == ["yes"]
    assert "k2x_N_per_m S1 / ST" in " ".join(page.text)


def test_bad_requests_are_refused_naming_the_reason(client):
    assert client.get("/api/scenarios/0123456789abcdef0123/report").status_code == 404
    assert client.get("/api/scenarios/not-an-id/report").status_code == 404
    sid = saved(client, {"view": {}})
    r = client.get(f"/api/scenarios/{sid}/report", params={"format": "docx"})
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "format"
    r = client.get(f"/api/scenarios/{sid}/report", params={"units": "cm"})
    assert r.status_code == 422 and r.json()["detail"][0]["field"] == "units"
    bad_view = saved(client, {"view": {"sweep": {"n_points": 1}}})
    r = client.get(f"/api/scenarios/{bad_view}/report")
    assert r.status_code == 422 and "view.sweep.n_points" in r.json()["detail"][0]["field"]


def test_without_a_chromium_the_cli_writes_html_and_refuses_a_pdf(tmp_path, capsys):
    out = tmp_path / "design.html"
    assert main(["design-report", "--preset", "paper-printed", "--set", "speed_rpm=800", "--freq", "rpm",
                 "--chromium", str(tmp_path / "no-chromium"), "--out", str(out)]) == 0
    page = Cells(out.read_text(encoding="utf-8"))
    assert page.attr_values("data-section") == list(SECTIONS)
    assert "flipflow's SVG line-plot writer" in " ".join(page.text) and "<polyline" in out.read_text()
    assert page.where(provenance="speed_rpm") == ["user"]
    assert main(["design-report", "--chromium", str(tmp_path / "no-chromium"), "--out", str(tmp_path / "d.pdf")]) == 2
    assert "a PDF needs a Chromium" in capsys.readouterr().err and not (tmp_path / "d.pdf").exists()
    assert main(["design-report", "--out", str(tmp_path / "d.docx")]) == 2
    assert main(["design-report", "--set", "material_mass_kg=-1", "--out", str(out)]) == 2
    assert "material_mass_kg" in capsys.readouterr().err


def test_the_cli_reports_a_stored_link_and_the_library_a_model(server, client, tmp_path, capsys):
    import flipflow

    sid = saved(client, {"params": {"speed_rpm": 790}, "title": "790 rpm trial", "view": {"units": {"len": "um"}}})
    out = tmp_path / "link.html"
    assert main(["design-report", "--link", sid, "--data-dir", str(server.data_dir), "--chromium",
                 str(tmp_path / "none"), "--out", str(out)]) == 0
    text = out.read_text(encoding="utf-8")
    assert "790 rpm trial" in text and f"/s/{sid}" in text and "amplitude 0-pk [µm]" in text  # the link's units
    assert main(["design-report", "--link", "0123456789abcdef0123", "--data-dir", str(server.data_dir),
                 "--out", str(out)]) == 2
    assert "no stored scenario" in capsys.readouterr().err
    model = flipflow.Model(flipflow.load_preset("paper-calibrated", material_mass_kg=5000))
    path = model.report(tmp_path / "lib.html", units={"freq": "rpm"}, chromium=tmp_path / "none")
    body = json.dumps(model.solve().api_body["design_checks"]["kpis"]["machine_index"]["value"])
    assert fmt_num(float(f"{float(body):.4g}"), 4) in path.read_text(encoding="utf-8")
    with pytest.raises(flipflow.InvalidInput, match="path"):
        model.report(tmp_path / "lib.docx")


def test_a_link_naming_a_measurement_reports_its_orbits_against_the_model(client):
    upload = client.get("/api/measurements/example").json()
    measured = client.post("/api/measurements", json=upload)
    assert measured.status_code == 200, measured.text
    m = measured.json()
    sid = saved(client, {"view": {"units": {"len": "um"}, "measure": {"id": m["id"], "segment": 1}}})
    r = report(client, sid)
    page = Cells(r.text)
    assert page.attr_values("data-section") == [*SECTIONS[:-1], "measurements", "assumptions"]
    text = " ".join(page.text)
    seg = m["segments"][1]
    for name, orbit in seg["sensors"].items():
        assert name in text and f"{orbit['stroke_mm'] * 1000:.1f}" in text  # peak-to-peak, in µm
    assert 'data-figure="orbits"' in r.text and 'data-figure="orbit_trend"' in r.text
    plain = saved(client, {"view": {"measure": {"id": "me" + "0" * 18}}})  # a measurement not stored: no section
    assert "measurements" not in Cells(report(client, plain).text).attr_values("data-section")


def test_a_server_without_chromium_serves_the_html_report_and_refuses_a_pdf_saying_why(tmp_path):
    srv = RunningServer(tmp_path / "data", env={"FLIPFLOW_CHROMIUM_PATH": str(tmp_path / "no-chromium")}).start()
    try:
        with httpx.Client(base_url=srv.base, timeout=300) as c:
            sid = saved(c, {"view": {}})
            page = Cells(report(c, sid).text)
            assert page.attr_values("data-section") == list(SECTIONS)
            assert "flipflow's SVG line-plot writer" in " ".join(page.text)
            r = c.get(f"/api/scenarios/{sid}/report", params={"format": "pdf"})
            assert r.status_code == 501 and "a PDF needs a Chromium" in r.json()["message"]
            assert r.json()["detail"][0]["field"] == "format"
    finally:
        srv.stop()


def test_a_designers_words_are_printed_as_text_never_as_markup():
    from flipflow.app.design_report.content import Design, report_data
    from flipflow.app.design_report.html import report_html
    from flipflow.core.scenario import resolve

    hostile = '<img src=x onerror="alert(1)">'
    view = {"provenance": {"m1_kg": {"value": 9000.0, "text": f"calibrated: {hostile}"}}}
    html = report_html(report_data(Design(resolve(None, {"m1_kg": 9000.0}), "paper-calibrated", hostile, view=view)))
    assert hostile not in html and "&lt;img src=x onerror=&quot;alert(1)&quot;&gt;" in html
    assert "<script" not in html


def test_the_model_document_is_read_by_section_under_headings_and_lead_ins():
    from flipflow.app.design_report.docs import doc_sections, model_assumptions
    from flipflow.core.scenario import resolve

    text = ("# Model\n\nIntro. Highlights:\n\n- Option `excitation`: `unbalance`\n  continued.\n- Second:\n\n"
            "      u = x1\n\n  and more.\n\n## Damping\n\n- Rayleigh, `force_split: lagrange`.\n\nPresets:\n\n"
            "- `paper-printed`: Table 1.\n- `paper-calibrated`: fitted.\n\n## Recordings from the machine\n\n- STFT.\n")
    sections = doc_sections(text)
    assert [s["title"] for s in sections] == ["Model", "Damping", "Presets", "Recordings from the machine"]
    assert sections[0]["items"] == ["Option `excitation`: `unbalance` continued.", "Second: u = x1 and more."]
    mine = model_assumptions(resolve("paper-printed"), "paper-printed", text)
    assert mine[0]["items"][0]["options"] == {"excitation": "unbalance"}
    assert mine[1]["items"][0]["options"] == {"force_split": "paper"}
    assert [i["markdown"] for i in mine[2]["items"]] == ["`paper-printed`: Table 1."]  # not the other preset's
    assert len(mine) == 3 and len(model_assumptions(resolve(None), "paper-printed", text, measured=True)) == 4
