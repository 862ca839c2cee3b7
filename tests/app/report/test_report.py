"""The validation report (app/report/): the pinned reproduction table, the figure map, the live
checks, the /report page and /api/report, and `flipflow paper --figures DIR`.

GOLDEN pins flipflow's value of every paper figure for both presets, with a tolerance taken from
MODEL.md s.6 (what "agrees" means in flipflow), and the verdict: a model change that moves a figure
fails here and names it. Regenerate deliberately, never to make a failure go away.
"""

from __future__ import annotations

import argparse
import json
import re
import time
from pathlib import Path

import pytest

from flipflow.app.report import (build as report_build, paper_figures as report_figures, output as report_output,
                                 reproduction as report_reproduction)
from flipflow.app.cli import paper as report_cli
from flipflow.app.web.routes import report as report_route
from flipflow.core.scenario import paper_figures

from tests.support.core_support import reference

PRESETS = ("paper-calibrated", "paper-printed")
OK, OFF, CONTRA, NC = "reproduced", "not reproduced", "contradicts the model", "not computable"
STATIC = Path(__file__).resolve().parents[3] / "static"

# quantity: ((value, tolerance, verdict) for paper-calibrated, (...) for paper-printed), in the
# paper's unit. Tolerances (MODEL.md s.6): spring formulas 1e-6 relative; max|F|/P 1e-3; amplitudes
# without impact 1e-4 relative; with impact 1e-3 x max(amplitude, |offset|) of the DOF; amplitude
# changes 1e-3 absolute (0.1 percentage point).
GOLDEN = {
    'rubber tensile modulus E (eq 1, 50 HS)':
        ((1.82295, 1.8e-06, OK), (1.82295, 1.8e-06, OK)),
    'rubber shear modulus G (eq 2, 50 HS)':
        ((0.60765, 6.1e-07, OK), (0.60765, 6.1e-07, OK)),
    'shear stiffness of one shear spring K_x (eqs 3-4)':
        ((285.3578, 0.00029, CONTRA), (285.3578, 0.00029, CONTRA)),
    'compression stiffness of one shear spring K_y (eqs 5-9)':
        ((2331.504, 0.0023, CONTRA), (2331.504, 0.0023, CONTRA)),
    'compression/shear stiffness ratio K_y/K_x':
        ((8.170458, 8.2e-06, CONTRA), (8.170458, 8.2e-06, CONTRA)),
    'max|F_x| / P (impact force, screen axes)':
        ((0.369158, 0.001, OFF), (0.6091515, 0.001, OFF)),
    'max|F_y| / P (impact force, screen axes)':
        ((0.4828248, 0.001, OFF), (0.7157822, 0.001, OFF)),
    'x1 amplitude without impact':
        ((2.300058, 0.00023, OK), (2.300058, 0.00023, OK)),
    'x1 offset with impact':
        ((12.24849, 0.012, OFF), (20.33034, 0.02, OFF)),
    'x1 maximum with impact':
        ((14.45805, 0.012, OFF), (22.66421, 0.02, OFF)),
    'x1 minimum with impact':
        ((10.03471, 0.012, OFF), (17.99322, 0.02, OFF)),
    'x1 amplitude with impact':
        ((2.211667, 0.012, OFF), (2.335493, 0.02, OFF)),
    'x1 amplitude change with impact':
        ((-3.843003, 0.1, OFF), (1.540619, 0.1, OFF)),
    'y1 offset with impact':
        ((-8.064571, 0.0081, OFF), (-11.97029, 0.012, OFF)),
    'y1 maximum with impact':
        ((-4.284507, 0.0081, CONTRA), (-3.904035, 0.012, CONTRA)),
    'y1 minimum with impact':
        ((-12.00379, 0.0081, CONTRA), (-20.08444, 0.012, CONTRA)),
    'y1 amplitude with impact':
        ((3.85964, 0.0081, CONTRA), (8.090201, 0.012, CONTRA)),
    'y1 amplitude without impact (implied: 5.58 mm / 1.0295)':
        ((3.826094, 0.00038, CONTRA), (8.670504, 0.00087, CONTRA)),
    'y1 amplitude change with impact':
        ((0.8767519, 0.1, OFF), (-6.692844, 0.1, OFF)),
    'x2 amplitude change with impact':
        ((47.60676, 0.1, OK), (167.0456, 0.1, OFF)),
    'x2 offset with impact':
        ((11.1799, 0.011, CONTRA), (18.55667, 0.019, CONTRA)),
    'y2 offset with impact':
        ((-0.2272678, 0.0007, CONTRA), (-3.439394, 0.022, CONTRA)),
    'y2 amplitude with impact':
        ((0.6951091, 0.0007, OFF), (21.57852, 0.022, OFF)),
    'y2 amplitude change with impact':
        ((39.02012, 0.1, OFF), (-58.22434, 0.1, OFF)),
    'y2 amplitude without impact (implied: 0.92 mm / 1.84)':
        ((0.5000061, 5e-05, OK), (51.65332, 0.0052, OFF)),
    'y2 secondary (cyclical) peak with impact, fraction of amplitude':
        ((None, None, NC), (None, None, NC)),
    'phi overall shift with impact':
        ((-0.002858642, 3.7e-05, CONTRA), (-0.001214848, 1.2e-06, CONTRA)),
    'phi maximum with impact':
        ((0.03385992, 3.7e-05, OK), (-0.001022821, 1.2e-06, OFF)),
    'phi minimum with impact':
        ((-0.03914979, 3.7e-05, OK), (-0.001377299, 1.2e-06, OFF)),
    'phi amplitude change with impact':
        ((346.2534, 0.1, OK), (0.6047292, 0.1, OFF)),
    'phi amplitude without impact (implied: 3.6505e-2 / 4.467)':
        ((0.008180296, 8.2e-07, OK), (0.0001761737, 1.8e-08, OFF)),
    'x1 amplitude change with impact, material mass = 5000 kg':
        ((-3.378719, 0.1, OFF), (-0.8692553, 0.1, OFF)),
    'x1 amplitude change with impact, material mass = 6000 kg':
        ((-3.843003, 0.1, CONTRA), (1.540619, 0.1, CONTRA)),
    'x1 amplitude change with impact, material mass = 7000 kg':
        ((-4.259966, 0.1, OFF), (4.834806, 0.1, OFF)),
    'y1 amplitude change with impact, material mass = 5000 kg':
        ((0.6258355, 0.1, OFF), (29.83686, 0.1, OFF)),
    'y1 amplitude change with impact, material mass = 6000 kg':
        ((0.8767519, 0.1, CONTRA), (-6.692844, 0.1, CONTRA)),
    'y1 amplitude change with impact, material mass = 7000 kg':
        ((1.165576, 0.1, OFF), (-50.92673, 0.1, OFF)),
    'x2 amplitude change with impact, material mass = 5000 kg':
        ((38.05554, 0.1, OFF), (121.7009, 0.1, OFF)),
    'x2 amplitude change with impact, material mass = 6000 kg':
        ((47.60676, 0.1, CONTRA), (167.0456, 0.1, CONTRA)),
    'x2 amplitude change with impact, material mass = 7000 kg':
        ((56.85126, 0.1, OFF), (196.1241, 0.1, OFF)),
    'y2 amplitude change with impact, material mass = 5000 kg':
        ((27.48239, 0.1, OFF), (-31.58962, 0.1, OFF)),
    'y2 amplitude change with impact, material mass = 6000 kg':
        ((39.02012, 0.1, CONTRA), (-58.22434, 0.1, CONTRA)),
    'y2 amplitude change with impact, material mass = 7000 kg':
        ((50.60407, 0.1, OFF), (-88.24492, 0.1, OFF)),
    'x1 amplitude change with impact, binding coefficient = 0.2':
        ((-3.843003, 0.1, OFF), (1.540619, 0.1, OFF)),
    'x1 amplitude change with impact, binding coefficient = 0.3':
        ((-4.976766, 0.1, CONTRA), (7.970496, 0.1, CONTRA)),
    'x1 amplitude change with impact, binding coefficient = 0.4':
        ((-5.827173, 0.1, OFF), (7.832703, 0.1, OFF)),
    'y1 amplitude change with impact, binding coefficient = 0.2':
        ((0.8767519, 0.1, OFF), (-6.692844, 0.1, OFF)),
    'y1 amplitude change with impact, binding coefficient = 0.3':
        ((1.958114, 0.1, CONTRA), (-71.86205, 0.1, CONTRA)),
    'y1 amplitude change with impact, binding coefficient = 0.4':
        ((6.586077, 0.1, OFF), (-36.91775, 0.1, OFF)),
    'x2 amplitude change with impact, binding coefficient = 0.2':
        ((47.60676, 0.1, OFF), (167.0456, 0.1, OFF)),
    'x2 amplitude change with impact, binding coefficient = 0.3':
        ((74.11633, 0.1, CONTRA), (186.3674, 0.1, CONTRA)),
    'x2 amplitude change with impact, binding coefficient = 0.4':
        ((96.75246, 0.1, OFF), (153.8761, 0.1, OFF)),
    'y2 amplitude change with impact, binding coefficient = 0.2':
        ((39.02012, 0.1, OFF), (-58.22434, 0.1, OFF)),
    'y2 amplitude change with impact, binding coefficient = 0.3':
        ((78.35351, 0.1, CONTRA), (-43.94176, 0.1, CONTRA)),
    'y2 amplitude change with impact, binding coefficient = 0.4':
        ((123.8315, 0.1, OFF), (-13.5386, 0.1, OFF)),
    'x1 amplitude change with impact, low material acceleration (values not given by the paper)':
        ((-3.389352, 0.1, OFF), (1.486474, 0.1, OFF)),
    'x1 amplitude change with impact, middle material acceleration (values not given by the paper)':
        ((-3.843003, 0.1, CONTRA), (1.540619, 0.1, CONTRA)),
    'x1 amplitude change with impact, high material acceleration (values not given by the paper)':
        ((-4.297122, 0.1, OFF), (1.597762, 0.1, OFF)),
    'y1 amplitude change with impact, low material acceleration (values not given by the paper)':
        ((0.2969159, 0.1, OFF), (-10.85459, 0.1, OFF)),
    'y1 amplitude change with impact, middle material acceleration (values not given by the paper)':
        ((0.8767519, 0.1, CONTRA), (-6.692844, 0.1, CONTRA)),
    'y1 amplitude change with impact, high material acceleration (values not given by the paper)':
        ((1.384223, 0.1, OFF), (-2.155809, 0.1, OFF)),
    'x2 amplitude change with impact, low material acceleration (values not given by the paper)':
        ((38.99396, 0.1, OFF), (155.5642, 0.1, OFF)),
    'x2 amplitude change with impact, middle material acceleration (values not given by the paper)':
        ((47.60676, 0.1, CONTRA), (167.0456, 0.1, CONTRA)),
    'x2 amplitude change with impact, high material acceleration (values not given by the paper)':
        ((56.74254, 0.1, OFF), (178.5886, 0.1, OFF)),
    'y2 amplitude change with impact, low material acceleration (values not given by the paper)':
        ((34.00616, 0.1, OFF), (-59.41179, 0.1, OFF)),
    'y2 amplitude change with impact, middle material acceleration (values not given by the paper)':
        ((39.02012, 0.1, CONTRA), (-58.22434, 0.1, CONTRA)),
    'y2 amplitude change with impact, high material acceleration (values not given by the paper)':
        ((45.85064, 0.1, OFF), (-55.83877, 0.1, OFF)),
    'floating-frame impact peak band 1, lower edge':
        ((None, None, NC), (None, None, NC)),
    'floating-frame impact peak band 1, upper edge':
        ((None, None, NC), (None, None, NC)),
    'floating-frame impact peak band 2, lower edge':
        ((None, None, NC), (None, None, NC)),
    'floating-frame impact peak band 2, upper edge':
        ((None, None, NC), (None, None, NC)),
}


# Verdict counts per preset (reproduced, not reproduced, contradicts, not computable)
SUMMARY = {"paper-calibrated": (9, 35, 22, 5), "paper-printed": (3, 41, 22, 5)}
FIGURE_IDS = [f["quantity"] for f in paper_figures()]


@pytest.fixture(scope="module")
def report():
    t0 = time.perf_counter()
    body = report_build.build_report()
    body["_elapsed_s"] = time.perf_counter() - t0
    return body


@pytest.fixture(scope="module")
def rows(report):
    return {row["quantity"]: row for row in report["table"]}


# ------------------------------------------------------------------------- the figure map


@pytest.mark.parametrize("quantity", FIGURE_IDS, ids=FIGURE_IDS)
def test_every_figure_is_mapped_exactly_once(quantity):
    fm, m = report_reproduction.mapping_for(quantity)  # raises UnmappedFigure on zero or several matches
    assert re.fullmatch(fm.pattern, quantity)


def test_every_pattern_is_used():
    used = {report_reproduction.mapping_for(q)[0].pattern for q in FIGURE_IDS}
    unused = [fm.pattern for fm in report_reproduction.FIGURE_MAP if fm.pattern not in used]
    assert not unused, f"patterns of FIGURE_MAP that match no paper figure: {unused}"


def test_an_unknown_quantity_is_refused():
    with pytest.raises(report_reproduction.UnmappedFigure):
        report_reproduction.mapping_for("x3 amplitude of something new")


def test_every_unit_has_a_tolerance():
    units = {f["unit"] for f in paper_figures()}
    assert units <= set(report_reproduction.TOLERANCES), units - set(report_reproduction.TOLERANCES)


def test_golden_covers_every_figure():
    assert set(GOLDEN) == set(FIGURE_IDS)
    assert len(FIGURE_IDS) == len(set(FIGURE_IDS)), "duplicate quantity strings in paper_figures"


# ------------------------------------------------------------------------- the pinned table


@pytest.mark.parametrize("quantity", FIGURE_IDS, ids=FIGURE_IDS)
def test_figure_is_pinned(rows, quantity):
    row = rows[quantity]
    for preset, (value, tol, verdict) in zip(PRESETS, GOLDEN[quantity]):
        got = row["results"][preset]
        if value is None:
            assert got["value"] is None, f"{quantity} [{preset}]: now computes {got['value']}"
        else:
            assert got["value"] is not None, f"{quantity} [{preset}]: no longer computable"
            assert abs(got["value"] - value) <= tol, (
                f"{quantity} [{preset}]: flipflow gives {got['value']:.7g} {row['unit']}, "
                f"pinned {value:.7g} ± {tol:.2g}")
        assert got["verdict"] == verdict, f"{quantity} [{preset}]: verdict {got['verdict']!r}, pinned {verdict!r}"


@pytest.mark.parametrize("quantity", FIGURE_IDS, ids=FIGURE_IDS)
def test_verdict_agrees_with_consistent_with_model(rows, quantity):
    row = rows[quantity]
    for preset in PRESETS:
        r = row["results"][preset]
        assert r["verdict"] in report_reproduction.VERDICTS
        if not row["consistent_with_model"]:
            assert r["verdict"] == CONTRA
        else:
            assert r["verdict"] != CONTRA
            if r["value"] is None:
                assert r["verdict"] == NC
            else:
                assert r["verdict"] == (OK if abs(r["difference"]) <= r["tolerance"] * (1 + 1e-12) else OFF)
        assert r["detail"], f"{quantity} [{preset}]: the verdict carries no reason"


def test_not_reproduced_says_how_far(rows):
    for q, row in rows.items():
        for preset in PRESETS:
            r = row["results"][preset]
            if r["verdict"] == OFF:
                assert "off by" in r["detail"] and "relative" in r["detail"], (q, r["detail"])
            if r["verdict"] == CONTRA:
                assert "model:" not in r["detail"], (q, r["detail"])  # live values, not the note's


def test_summary_counts(report):
    for preset, counts in SUMMARY.items():
        got = report["summary"][preset]
        assert tuple(got[v] for v in report_reproduction.VERDICTS) == counts, (preset, got)
        assert sum(got.values()) == len(FIGURE_IDS)


def test_section4_figures_agree_with_the_separate_implementation(rows):
    """Solve-level figures against tests/data/reference-cases.json (MODEL.md s.6 tolerances)."""
    ref = reference()["presets"]
    pat = re.compile(r"(x1|y1|x2|y2|phi) (amplitude|offset|maximum|minimum) (with|without) impact.*")
    key = {"amplitude": "amplitude", "offset": "offset", "maximum": "max", "minimum": "min"}
    checked = 0
    for q, row in rows.items():
        for preset in PRESETS:
            solve = ref[preset]["solve"]
            got = row["results"][preset]["value"]
            if (m := pat.fullmatch(q)) and row["section"] == "4":
                dof, what, case = m.groups()
                stats = solve[f"{case}_impact"][dof]
                if case == "with":
                    tol = 1e-3 * max(stats["amplitude"], abs(stats["offset"]))
                else:
                    tol = 1e-4 * stats["amplitude"]
                assert abs(got - stats[key[what]]) <= tol, (q, preset, got, stats[key[what]])
                checked += 1
            elif (m := re.fullmatch(r"(x1|y1|x2|y2|phi) amplitude change with impact", q)):
                assert abs(got / 100 - solve["amplitude_change"][m.group(1)]) <= 1e-3, (q, preset)
                checked += 1
            elif q.startswith("max|F_x|"):
                assert abs(got - solve["Fx_max_over_P"]) <= 1e-3
                checked += 1
            elif q.startswith("max|F_y|"):
                assert abs(got - solve["Fy_max_over_P"]) <= 1e-3
                checked += 1
    assert checked >= 40


# ------------------------------------------------------------------------- live checks and JSON


def test_live_checks_all_pass(report):
    failed = [f"{c['name']}: {list(zip(c['labels'], c['flipflow'], c['reference'], c['tolerance']))}"
              for c in report["checks"] if not c["passed"]]
    assert not failed, "\n".join(failed)
    assert report["checks_passed"] is True


def test_live_checks_cover_the_brief(report):
    groups = {c["group"] for c in report["checks"]}
    assert {"steady state vs solve_ivp", "convergence", "arc quadrature", "natural frequencies",
            "rubber springs"} <= groups
    names = " ".join(c["name"] for c in report["checks"])
    for dof in ("x1", "y1", "x2", "y2", "phi"):
        assert f"with impact, {dof}" in names and f"without impact, {dof}" in names
    for c in report["checks"]:
        assert len(c["labels"]) == len(c["flipflow"]) == len(c["reference"]) == len(c["difference"]) \
            == len(c["tolerance"]) > 0
        assert all(t >= 0 for t in c["tolerance"])


def test_rubber_spring_check_uses_model_md_values(report):
    spring = [c for c in report["checks"] if c["group"] == "rubber springs"]
    refs = sorted(v for c in spring for v in c["reference"])
    for printed in (285.36, 2331.5, 289.0, 2361.2):
        assert printed in refs


def test_report_is_strict_json(report):
    body = {k: v for k, v in report.items() if not k.startswith("_")}
    text = json.dumps(body, allow_nan=False)
    assert json.loads(text)["default_preset"] == "paper-calibrated"


def test_report_figures_data(report):
    f = report["figures"]
    assert f["preset"] == "paper-calibrated"
    assert len(f["fig9"]["t_s"]) == len(f["fig9"]["Fx_kN"]) == len(f["fig9"]["M1_kN_m"]) > 100
    for case in ("with", "without"):
        for dof in ("x1", "y1", "x2", "y2", "phi"):
            tr = f["transient"][case][dof]
            assert len(tr["t_s"]) == len(tr["value"]) <= 2 * report_figures.WEB_TRANSIENT_BUCKETS
            assert tr["t_s"] == sorted(tr["t_s"])
            assert tr["value"][0] == 0.0  # from rest
    for study in ("material_mass", "binding_coefficient", "material_acceleration"):
        s = f["studies"][study]
        assert len(s["values"]) == len(s["with_impact"]) == 3
        assert min(s["f_hz"]) == pytest.approx(1.0) and max(s["f_hz"]) == pytest.approx(30.0)
        for curve in s["with_impact"] + [s["baseline_without_impact"]]:
            assert set(curve) == {"x1", "y1", "x2", "y2"}
            assert all(len(v) == len(s["f_hz"]) for v in curve.values())
    # the steady state in the figure data is the solve's: x1 offset with impact
    x1 = f["steady"]["with"]["x1"]
    assert sum(x1) / len(x1) == pytest.approx(GOLDEN["x1 offset with impact"][0][0], rel=1e-3)


def test_text_outputs_name_every_figure(report):
    table = report_output.report_table(report)
    md = report_output.report_markdown(report)
    for q in FIGURE_IDS:
        assert q.replace("|", "\\|") in md
        assert q[:51] in table
    assert "all checks passed: yes" in table
    assert "## Live checks" in md and "| check |" in md


# ------------------------------------------------------------------------- web


@pytest.fixture(scope="module")
def web():
    from fastapi import FastAPI
    from fastapi.staticfiles import StaticFiles
    from fastapi.testclient import TestClient

    app = FastAPI()
    app.include_router(report_route.report_router())
    app.mount("/static", StaticFiles(directory=STATIC), name="static")
    with TestClient(app) as client:
        yield client


def test_api_report_answers_and_is_cached(web, report):
    def refuse(name):
        raise AssertionError(f"non-finite literal {name}")

    r = web.get("/api/report")
    assert r.status_code == 200 and r.headers["content-type"].startswith("application/json")
    body = json.loads(r.text, parse_constant=refuse)
    assert body["summary"] == report["summary"]
    assert [row["quantity"] for row in body["table"]] == FIGURE_IDS
    cached = report_route._REPORT_BYTES
    assert cached is not None and cached == r.content, "the first request filled the cache"
    again = web.get("/api/report")
    assert again.content == r.content
    assert report_route._REPORT_BYTES is cached, "the second request was not served from the cache"


def test_report_page_and_assets(web):
    r = web.get("/report")
    assert r.status_code == 200 and r.headers["content-type"].startswith("text/html")
    html = r.text
    scripts = re.findall(r"<script\b([^>]*)>(.*?)</script>", html, flags=re.S)
    srcs = [re.search(r'src="([^"]+)"', attrs).group(1) for attrs, _ in scripts]
    assert srcs == ["vendor/plotly.min.js", "static/report.js"]  # relative to <base href>: the root or a prefix
    assert '<base href="/">' in html
    assert 'type="module"' in scripts[1][0] and "module" not in scripts[0][0]
    assert all(body.strip() == "" for _, body in scripts), "inline script (CSP script-src 'self')"
    assert not re.search(r"\son[a-z]+\s*=", html), "inline event handler (CSP script-src 'self')"
    assert 'href="/"' in html
    for asset, kind in (("/static/report.js", "javascript"), ("/static/report.css", "css")):
        a = web.get(asset)
        assert a.status_code == 200 and kind in a.headers["content-type"], asset
    js = web.get("/static/report.js").text
    assert 'fetch("api/report")' in js  # relative to the page's base
    for fig in ("fig9", "fig10", "fig11", "fig12", "fig13", "fig14", "fig15", "fig16"):
        assert f'id="{fig}"' in html


# ------------------------------------------------------------------------- CLI


def _paper_args(argv):
    parser = argparse.ArgumentParser(prog="flipflow")
    sub = parser.add_subparsers(dest="command", required=True)
    report_cli.add_paper_command(sub)
    return parser.parse_args(["paper", *argv])


def test_paper_command_writes_the_figures(tmp_path, capsys, monkeypatch, report):
    monkeypatch.setattr(report_build, "build_report", lambda: report)
    args = _paper_args(["--figures", str(tmp_path / "figs")])
    assert args.func(args) == 0
    out = capsys.readouterr()
    files = sorted(p.name for p in (tmp_path / "figs").iterdir())
    assert files == sorted(report_figures.FIGURE_FILES.values())
    for name in files:
        data = (tmp_path / "figs" / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 20_000, name
    assert "wrote 8 figures" in out.err
    assert "rubber tensile modulus E" in out.out and "live checks:" in out.out


def test_paper_command_json_and_markdown(capsys, monkeypatch, report):
    monkeypatch.setattr(report_build, "build_report", lambda: {k: v for k, v in report.items() if not k.startswith("_")})
    args = _paper_args(["--json"])
    assert args.func(args) == 0
    body = json.loads(capsys.readouterr().out)
    assert body["summary"] == report["summary"]
    args = _paper_args(["--markdown"])
    assert args.func(args) == 0
    assert capsys.readouterr().out.startswith("# flipflow")
    with pytest.raises(SystemExit):
        _paper_args(["--json", "--markdown"])


def test_paper_command_fails_when_a_check_fails(capsys, monkeypatch, report):
    broken = dict(report, checks_passed=False)
    monkeypatch.setattr(report_build, "build_report", lambda: broken)
    args = _paper_args([])
    assert args.func(args) == 1
    capsys.readouterr()
