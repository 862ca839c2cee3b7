"""The public Python API (`import flipflow`): the README's examples run, and give the core's and the API's numbers.

README.md's Python code blocks run in order in one namespace (as a notebook would run them); the
results are checked against the core computed directly, against POST /api/solve and GET /api/schema
of the real server, and the figures against their definitions in app/figures/specs.py.
"""

from __future__ import annotations

import ast
import json
import math
import os
import re
import subprocess
import sys
from pathlib import Path

import httpx
import numpy as np
import plotly.graph_objects as go
import pytest

import flipflow
import flipflow.core
from flipflow.app.figures.specs import figure_spec
from flipflow.app.figures.build import build_figure
from flipflow.core.model import FlipFlowModel
from flipflow.core.scenario import Scenario, resolve

README = Path(__file__).resolve().parents[3] / "README.md"
PYTHON_BLOCK = re.compile(r"^```python\n(.*?)^```$", re.DOTALL | re.MULTILINE)
MASS_KG = 7000.0  # the README's override
EXACT = 1e-12  # the facade calls the same core functions: the numbers agree to round-off


def readme_python() -> str:
    """Every Python code block of README.md, in order, as one script."""
    blocks = PYTHON_BLOCK.findall(README.read_text(encoding="utf-8"))
    assert len(blocks) >= 3, "README.md lost its Python library examples"
    return "\n".join(blocks)


@pytest.fixture(scope="module")
def ns(tmp_path_factory) -> dict:
    """The README's namespace after running its examples (in a scratch directory: they may write files)."""
    namespace: dict = {"__name__": "readme"}
    cwd = Path.cwd()
    try:
        os.chdir(tmp_path_factory.mktemp("readme"))
        exec(compile(readme_python(), str(README), "exec"), namespace)
    finally:
        os.chdir(cwd)
    return namespace


def title_of(spec_id: str) -> str:
    """The figure title app/figures/build.py gives a spec: "Fig. 14 — ..." for the paper's figures."""
    spec = figure_spec(spec_id)
    return (f"Fig. {spec['paper_figure']} — " if spec["paper_figure"] else "") + spec["title"]


def traces_of(fig: go.Figure) -> dict[str, go.Scatter]:
    return {t.name: t for t in fig.data}


def test_readme_results_have_the_documented_types(ns):
    assert isinstance(ns["s"], Scenario) and ns["s"].material_mass_kg == MASS_KG
    assert isinstance(ns["m"], flipflow.Model) and ns["m"].preset == "paper-calibrated"
    assert isinstance(ns["r"], flipflow.SolveResult)
    assert isinstance(ns["sw"], flipflow.SweepResult)
    assert isinstance(ns["study"], flipflow.StudyResult)
    assert isinstance(ns["tr"], flipflow.TransientResult)
    assert isinstance(ns["modes"], flipflow.ModalAnalysis)
    for name in ("fig", "fig_sweep", "fig14", "fig_transient", "fig_campbell"):
        assert isinstance(ns[name], go.Figure), name
    assert ns["refusal"] == "material_mass_kg: 200000 is outside the valid range [0, 100000]"
    for name in ("r", "sw", "study", "tr", "modes"):  # every result: a JSON-ready dict
        json.dumps(ns[name].to_dict(), allow_nan=False)


def test_solve_is_the_core_solve(ns):
    """The same scenario solved by the core directly: identical to round-off."""
    core = FlipFlowModel(resolve("paper-calibrated", {"material_mass_kg": MASS_KG})).run_solve()
    assert ns["x2_amplitude_m"] == pytest.approx(core.with_impact["x2"].amplitude, rel=EXACT)
    assert ns["x2_change"] == pytest.approx(core.amplitude_change["x2"], rel=EXACT)
    assert 0.4 < ns["x2_change"] < 0.7  # the README's "+0.57"
    assert ns["r"].natural_frequencies_hz == pytest.approx(core.modal.natural_frequencies_rad_s / (2 * math.pi),
                                                           rel=EXACT)


def test_solve_is_the_api_solve(ns, live_server):
    """`api_body` is POST /api/solve's body for the same scenario; the SI dict is its numbers in SI."""
    api = httpx.post(live_server + "/api/solve", json={"preset": "paper-calibrated",
                                                       "params": {"material_mass_kg": MASS_KG}}, timeout=60).json()
    assert ns["body"] == api
    d = ns["d"]
    for dof in ("x1", "y1", "x2", "y2"):
        assert d["with_impact"][dof]["amplitude_m"] * 1e3 == pytest.approx(api["with_impact"][dof]["amplitude_mm"],
                                                                             rel=1e-12)
    phi = api["with_impact"]["phi"]["amplitude_rad"]
    assert d["with_impact"]["phi"]["amplitude_rad"] == pytest.approx(phi, rel=1e-12)
    assert d["design_checks"]["indicators"]["machine_index"] == pytest.approx(
        api["design_checks"]["kpis"]["machine_index"]["value"], rel=1e-12)
    assert d["design_checks"]["kpis"]["main_stroke"]["status"] == api["design_checks"]["kpis"]["main_stroke"]["status"]
    assert d["provenance"] == api["provenance"]
    json.dumps(d, allow_nan=False)


def test_schema_is_the_servers_schema(ns, live_server):
    assert flipflow.schema() == httpx.get(live_server + "/api/schema", timeout=30).json()
    assert ns["mass_field"]["unit"] == "kg" and (ns["mass_field"]["min"], ns["mass_field"]["max"]) == (0, 1e5)
    assert ns["provenance"]["k2x_N_per_m"] == "paper"
    assert set(flipflow.presets()) == {"paper-calibrated", "paper-printed"}


def test_period_figure_is_its_spec_drawn_from_the_api_period(ns):
    fig, period = ns["fig"], ns["body"]["period"]
    assert fig.layout.title.text == title_of("period")
    assert len(fig.data) == 10  # 5 DOFs × (without, with impact)
    x2_with = [t for t in fig.data if t.name == "with impact" and t.yaxis == "y3"][0]
    assert list(x2_with.y) == period["with_impact"]["x2_mm"]
    assert list(x2_with.x) == period["t_s"]  # app/figures/build.py's default units: s, mm
    in_ms = ns["r"].plot_period(units={"time": "ms", "len": "um"})
    assert in_ms.data[0].x[1] == pytest.approx(period["t_s"][1] * 1e3, rel=1e-12)
    assert in_ms.data[0].y[1] == pytest.approx(period["without_impact"]["x1_mm"][1] * 1e3, rel=1e-12)
    assert ns["r"].plot_impact().layout.title.text == title_of("fig9")
    assert len(ns["r"].plot_trajectory().data) == 4


def test_sweep_is_the_core_sweep_and_its_figure(ns):
    sw, fig = ns["sw"], ns["fig_sweep"]
    f = np.linspace(1, 30, 400)
    core = FlipFlowModel(ns["s"]).run_sweep(2 * np.pi * f)
    assert sw.amplitude("y2") == pytest.approx(core.curve("y2"), rel=EXACT)
    assert fig.layout.title.text == title_of("sweep")
    assert len(fig.data) == 8  # x1, y1, x2, y2 × (without, with impact)
    y2_with = [t for t in fig.data if t.name == "with impact" and t.yaxis == "y4"][0]
    assert np.array(y2_with.y) == pytest.approx(core.curve("y2") * 1e3, rel=1e-12)  # 0-pk in mm
    natural = [s.x0 for s in fig.layout.shapes if s.xref == "x" and s.line.dash == "dot"]
    assert natural == pytest.approx(sorted(ns["modes"].natural_frequencies_hz), rel=1e-12)
    assert sw.to_dict()["amplitude_with_impact"]["y2_m"] == pytest.approx(core.curve("y2").tolist(), rel=EXACT)


def test_study_draws_fig14_with_the_papers_members(ns):
    study, fig = ns["study"], ns["fig14"]
    assert study.values == [5000.0, 6000.0, 7000.0]
    assert fig.layout.title.text == title_of("fig14")
    assert len(fig.data) == 16  # 4 panels × (3 members with impact + the baseline without)
    assert {t.name for t in fig.data} == {"with impact, m = 5000 kg", "with impact, m = 6000 kg",
                                          "with impact, m = 7000 kg", "without impact (baseline)"}
    member = FlipFlowModel(ns["s"].with_changes(material_mass_kg=5000.0)).run_solve()
    assert study.to_dict()["members"][0]["amplitude_change"]["x2"] == pytest.approx(member.amplitude_change["x2"],
                                                                                    rel=EXACT)


def test_transient_figures_are_their_specs(ns):
    tr, fig = ns["tr"], ns["fig_transient"]
    assert fig.layout.title.text == title_of("transient") and len(fig.data) == 10
    assert tr.to_dict()["t_s"][-1] == pytest.approx(5.0, abs=tr.steady.with_impact.period / 64)
    for spec_id, dofs in (("fig10", 2), ("fig11", 2), ("fig13", 1)):
        paper = tr.plot(spec_id)
        assert paper.layout.title.text == title_of(spec_id)
        assert len(paper.data) == 4 * dofs  # from rest without, with; steady without, with
    with pytest.raises(ValueError, match="figure"):
        tr.plot("fig14")


def test_campbell_crossings_are_the_resonance_margins(ns):
    """mode n crosses the k× speed line at ω_n/k; its distance from ω is (ω_n − kω)/(kω)."""
    crossings, r = ns["crossings"], ns["r"]
    assert len(crossings) == 15  # 5 modes × k = 1, 2, 3
    omega = ns["s"].speed_rpm * 2 * math.pi / 60
    for c in crossings:
        assert c["crossing_speed_rad_s"] == pytest.approx(c["natural_frequency_rad_s"] / c["harmonic"], rel=EXACT)
        assert c["relative_distance"] == pytest.approx(c["crossing_speed_rad_s"] / omega - 1, rel=1e-9)
        assert c["flagged"] == (abs(c["relative_distance"]) < 0.10)
    flagged = [m for m in r.design_checks.resonance_margins if m.flagged]
    assert len(flagged) == sum(c["flagged"] for c in crossings)


def test_campbell_figure_is_its_spec_with_crossings_at_60_fn_over_k(ns):
    """The dashboard's "campbell" spec, drawn from the block POST /api/solve serves for the same scenario."""
    fig, modes = ns["fig_campbell"], ns["modes"]
    assert fig.layout.title.text == title_of("campbell")
    assert len(fig.data) == sum(len(p["traces"]) for p in figure_spec("campbell")["panels"]) == 4  # 1×, 2×, 3×, crossings
    n = ns["s"].speed_rpm
    in_rpm = modes.plot_campbell(units={"freq": "rpm"})
    crossings = traces_of(in_rpm)["crossings"]
    want = sorted(60 * f / k for f in modes.natural_frequencies_hz for k in (1, 2, 3) if 60 * f / k <= 2 * n)
    assert sorted(crossings.x) == pytest.approx(want, rel=1e-9) and len(want) == 14  # f5 at 1× is beyond 2n
    assert in_rpm.layout.xaxis.range == pytest.approx((0, 2 * n), rel=1e-12)
    served = ns["body"]["design_checks"]["campbell"]
    assert fig.to_dict() == build_figure("campbell", {"campbell": served}, x_range=served["speed_range_hz"]).to_dict()


def test_provenance_refers_to_the_preset_a_scenario_comes_from():
    printed = flipflow.Model(flipflow.load_preset("paper-printed", binding_coefficient=0.3))
    assert printed.preset == "paper-printed"
    prov = printed.solve().to_dict()["provenance"]
    assert prov["binding_coefficient"] == "user" and prov["k2x_N_per_m"] != "user"


@pytest.mark.parametrize("call, field", [
    (lambda: flipflow.load_preset("paper-calibrated", gamma_deg=50), "gamma_deg"),
    (lambda: flipflow.load_preset("paper-calibrated", no_such_field_m=1.0), "no_such_field_m"),
    (lambda: flipflow.load_preset("no-such-preset"), "preset"),
    (lambda: flipflow.Model().sweep(f_hz=[0.01, 10.0]), "f_hz"),
    (lambda: flipflow.Model().sweep(f_hz=[1.0, float("nan")]), "f_hz"),
    (lambda: flipflow.Model().sweep(samples_per_period=100), "samples_per_period"),
    (lambda: flipflow.Model().transient(duration_s=-1), "duration_s"),
    (lambda: flipflow.Model().solve(resonance_margin=2), "resonance_margin"),
    (lambda: flipflow.Model().study("material_mass_kg", [5000, -1]), "material_mass_kg"),
    (lambda: flipflow.Model().study("mass_placement", [1]), "field"),
    (lambda: flipflow.Model().study("material_mass_kg", ["abc"]), "values"),
    (lambda: flipflow.Model(preset="no-such-preset"), "preset"),
])
def test_bad_input_is_refused_naming_the_field(call, field):
    with pytest.raises(flipflow.InvalidInput) as info:
        call()
    assert info.value.errors[0]["field"] == field and str(info.value).startswith(f"{field}: "), str(info.value)


def test_a_model_of_a_preset_name_is_that_preset():
    m = flipflow.Model(preset="paper-printed")
    assert m.scenario == flipflow.load_preset("paper-printed") and m.preset == "paper-printed"
    assert "user" not in m.solve().to_dict()["provenance"].values()  # every value is the preset's own


def test_figure_units_and_options_are_checked(ns):
    r = ns["r"]
    for units, words in (({"length": "um"}, "unknown key 'length'"), ({"freq": "RPM"}, "'RPM' is not one of Hz, rpm")):
        with pytest.raises(ValueError, match=words):
            r.plot_period(units=units)
    with pytest.raises(TypeError, match="unknown figure option 'foo'"):
        r.plot_period(foo=1)
    fig = r.plot_period(units={"len": "um", "time": "ms"})
    assert fig.layout.xaxis.title.text.endswith("[ms]") and "[µm]" in fig.layout.yaxis.title.text


def test_the_physics_never_imports_the_web_layer():
    """The README's rule: no module of core/ (flipflow.core) imports flipflow.app or flipflow's top."""
    core = Path(flipflow.core.__file__).parent
    for path in sorted(core.glob("*.py")):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom):
                names = [("." * node.level) + (node.module or "")]
            elif isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            else:
                continue
            for name in names:
                assert not (name == "flipflow" or name.startswith(("flipflow.app", "..")) or name.startswith("app")), \
                    f"{path.name} imports {name}"


def test_readme_recording_gives_its_segments_orbits_and_rows(ns):
    assert ns["speeds_rpm"] == [600, 650, 700, 750, 813]
    for sensor, (measured, model) in ns["stroke_m"].items():
        assert measured == pytest.approx(model, rel=0.01), sensor
    assert isinstance(ns["fig_orbits"], go.Figure) and ns["fig_orbits"].layout.yaxis.scaleanchor == "x"
    assert {t.name for t in ns["fig_orbits"].data} >= {"measured, feed_left", "model, feed_left"}
    assert len(ns["rows"].rows) == 5 * 4 * 4 and ns["rows"].points
    assert {r["case"] for r in ns["table"]} == {"measured", "model", "model_without_impact"}
    with pytest.raises(flipflow.InvalidInput, match="sensors"):
        flipflow.read_recording("run-up.csv", {"sensors": []})


def test_the_library_solves_without_the_web_stack():
    """`import flipflow` and a solve load no web server, viewer or browser driver (they load with a server,
    a 3D view or a figure export)."""
    code = ("import flipflow, sys; flipflow.Model(flipflow.load_preset('paper-calibrated')).solve(); "
            "print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('fastapi', 'uvicorn', 'viser', 'starlette', 'kaleido', 'prometheus_client')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300, cwd="/")
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"
