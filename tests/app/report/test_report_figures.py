"""Figs 9-16 of the report: drawn from the figure definitions with the report's data, on the page
(static/report.js through static/js/figures.js) and in `flipflow paper --figures` (PNG by kaleido, or
self-contained HTML where no Chromium runs)."""

from __future__ import annotations

import argparse
import json
import urllib.request
from pathlib import Path

import pytest

from flipflow.app.report import build as report_build
from flipflow.app.cli import paper as report_cli
from flipflow.app.figures.export import HTML_NAME
from flipflow.app.figures.specs import figure_specs
from flipflow.app.figures.build import figure_dict
from flipflow.app.report.paper_figures import FIGURE_FILES, report_sources

PAPER_SPECS = [s for s in figure_specs() if s["paper_figure"]]


@pytest.fixture(scope="module")
def report():
    return report_build.build_report()


def approx_list(values):
    return pytest.approx(values, rel=1e-12, abs=1e-12)


def traces_of(fig: dict, axis: str = "y") -> list[dict]:
    return [t for t in fig["data"] if t["yaxis"] == axis]


# ------------------------------------------------------------------------- the report's data in the figures


def test_fig9_traces_are_the_reports_force_in_kN(report):
    f = report["figures"]
    fig = figure_dict("fig9", report_sources(f, PAPER_SPECS[0]))
    for axis, key in (("y", "Fx_kN"), ("y2", "Fy_kN"), ("y3", "M1_kN_m")):
        (tr,) = traces_of(fig, axis)
        assert tr["y"] == approx_list(f["fig9"][key]) and tr["x"] == f["fig9"]["t_s"]


@pytest.mark.parametrize("fig_id, dof", [("fig10", "x1"), ("fig11", "x2"), ("fig13", "phi")])
def test_time_figures_carry_the_reports_transients_and_steady_state(report, fig_id, dof):
    f = report["figures"]
    spec = next(s for s in PAPER_SPECS if s["id"] == fig_id)
    fig = figure_dict(spec, report_sources(f, spec))
    (without,) = traces_of(fig, "y")
    assert without["y"] == f["transient"]["without"][dof]["value"]
    assert without["x"] == f["transient"]["without"][dof]["t_s"]
    (with_,) = traces_of(fig, "y2")
    assert with_["y"] == f["transient"]["with"][dof]["value"]
    steady = {t["name"]: t["y"] for t in traces_of(fig, "y3")}
    assert steady["with impact, steady"] == f["steady"]["with"][dof]
    assert steady["without impact, steady"] == f["steady"]["without"][dof]


def test_fig12_floating_trajectory_matches_the_reports_own_sum(report):
    f = report["figures"]
    spec = next(s for s in PAPER_SPECS if s["id"] == "fig12")
    fig = figure_dict(spec, report_sources(f, spec))
    floating = next(t for t in traces_of(fig, "y") if t["name"] == "with impact")
    # the report's fig12 block sums before rounding to 5 significant digits (1e-3 mm at ~25 mm), the figure
    # sums the two rounded series: within three half-units of that last digit
    assert floating["x"] == pytest.approx(f["fig12"]["floating_with"]["x_mm"], abs=1.5e-3)
    assert floating["y"] == pytest.approx(f["fig12"]["floating_with"]["y_mm"], abs=1.5e-3)


@pytest.mark.parametrize("fig_id, study", [("fig14", "material_mass"), ("fig15", "binding_coefficient"),
                                           ("fig16", "material_acceleration")])
def test_study_figures_carry_the_reports_curves(report, fig_id, study):
    f = report["figures"]
    spec = next(s for s in PAPER_SPECS if s["id"] == fig_id)
    fig = figure_dict(spec, report_sources(f, spec))
    s = f["studies"][study]
    got = traces_of(fig, "y4")  # panel (D): y2
    assert len(got) == 4
    for tr, curves in zip(got, s["with_impact"]):
        assert tr["y"] == curves["y2"] and tr["x"] == s["f_hz"]
    assert got[-1]["y"] == s["baseline_without_impact"]["y2"]
    assert [sh["x0"] for sh in fig["layout"]["shapes"]] == pytest.approx([f["operating_frequency_hz"]] * 4)


# ------------------------------------------------------------------------- flipflow paper --figures


def paper_args(argv):
    parser = argparse.ArgumentParser(prog="flipflow")
    report_cli.add_paper_command(parser.add_subparsers(dest="command", required=True))
    return parser.parse_args(["paper", *argv])


def test_without_chromium_the_figures_are_one_self_contained_html_page(tmp_path, capsys, monkeypatch, report):
    monkeypatch.setattr(report_build, "build_report", lambda: report)
    missing = tmp_path / "no-such-chromium"
    args = paper_args(["--figures", str(tmp_path / "figs"), "--chromium", str(missing)])
    assert args.func(args) == 0
    err = capsys.readouterr().err
    assert f"no Chromium at {missing}" in err and "self-contained HTML" in err
    assert sorted(p.name for p in (tmp_path / "figs").iterdir()) == [HTML_NAME]
    html = (tmp_path / "figs" / HTML_NAME).read_text()
    assert "<script src=" not in html and 'src="http' not in html
    assert html.count("Plotly.newPlot(") == len(FIGURE_FILES)
    assert len(html) > 1_000_000  # plotly.js inlined
    for stem in (Path(name).stem for name in FIGURE_FILES.values()):
        assert f'id="{stem}"' in html


def test_the_chromium_setting_is_read_from_the_environment(tmp_path, capsys, monkeypatch, report):
    monkeypatch.setattr(report_build, "build_report", lambda: report)
    monkeypatch.setenv("FLIPFLOW_CHROMIUM_PATH", str(tmp_path / "elsewhere"))
    args = paper_args(["--figures", str(tmp_path / "figs")])
    assert args.func(args) == 0
    assert f"no Chromium at {tmp_path / 'elsewhere'}" in capsys.readouterr().err


# ------------------------------------------------------------------------- the page


def test_report_page_draws_the_python_figures(browser, live_server):
    with urllib.request.urlopen(f"{live_server}/api/report", timeout=300) as r:
        figures = json.load(r)["figures"]
    with urllib.request.urlopen(f"{live_server}/api/figures", timeout=30) as r:
        assert json.load(r) == json.loads(json.dumps(figure_specs()))
    page = browser.new_page()
    try:
        page.goto(f"{live_server}/report")
        page.wait_for_selector("body[data-figures-ready='true']", timeout=300_000)
        drawn = page.evaluate("""(ids) => ids.map((id) => {
            const gd = document.getElementById(id);
            return { title: gd.previousElementSibling.textContent,
                     data: gd.data.map((t) => ({ name: t.name, x: Array.from(t.x), y: Array.from(t.y),
                                                 yaxis: t.yaxis, line: t.line })),
                     height: gd.layout.height };
        })""", [s["id"] for s in PAPER_SPECS])
    finally:
        page.close()
    for spec, got in zip(PAPER_SPECS, drawn):
        want = figure_dict(spec, report_sources(figures, spec), title=False)
        assert got["title"] == f"Fig. {spec['paper_figure']} — {spec['title']}"
        assert got["height"] == spec["size"]["height"]
        assert len(got["data"]) == len(want["data"]) > 0, spec["id"]
        for g, w in zip(got["data"], want["data"]):
            assert (g["name"], g["yaxis"], g["line"]) == (w["name"], w["yaxis"], w["line"]), spec["id"]
            assert g["x"] == approx_list(w["x"]) and g["y"] == approx_list(w["y"]), (spec["id"], w["name"])
