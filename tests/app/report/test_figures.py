"""The figure definitions (app/figures/specs.py): each figure's traces carry the data in the chosen unit, and
the browser's builder (static/js/figures.js) gives the same Plotly {data, layout} as the Python one."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from flipflow.app.figures import specs as S
from flipflow.app.figures import build as F

STATIC = Path(__file__).resolve().parents[3] / "static"
T = [0.0, 0.01, 0.02, 0.03]
F_HZ = [1.0, 5.0, 12.5, 30.0]


def dof_series(scale: float) -> dict[str, list[float]]:
    """{x1_mm: [...], ..., phi_rad: [...]}: distinct values per DOF and sample."""
    return {S.SERIES_KEY[d]: [scale * (i + 1) * (k + 0.5) * (-1) ** k for k in range(4)]
            for i, d in enumerate(S.DOFS)}


def sweep(scale: float) -> dict:
    return {"f_hz": F_HZ, "with_impact": dof_series(scale), "without_impact": dof_series(scale / 3)}


SOURCES = {
    "impact": {"t_s": T, "Fx_N": [1000.0, -2000.0, 512.0, 0.0], "Fy_N": [-4.0e5, 3.0e5, 1.0, 2.0],
               "M1_N_m": [-4.18e5, 1.5e3, 7.0, 0.0]},
    "steady": {"t_s": T, "with_impact": dof_series(1.0), "without_impact": dof_series(0.25)},
    # the report's transients: min/max envelopes, each series on its own abscissa
    "transient": {"with_impact": {k: {"x": [t * 2 for t in T], "y": v} for k, v in dof_series(2.0).items()},
                  "without_impact": {k: {"x": [t * 3 for t in T], "y": v} for k, v in dof_series(0.5).items()}},
    "sweep": {**sweep(1.0), "natural_frequencies_hz": [2.5, 7.25], "operating_frequency_hz": 13.55},
    "study": {"members": [{"value": v, "sweep": sweep(v / 1000)} for v in (5000.0, 6000.0, 7000.0)],
              "baseline": {"value": 6000.0, "sweep": sweep(6.0)}, "operating_frequency_hz": 13.55},
    # POST /api/solve's design_checks.campbell in its shape: two modes, the crossings inside 0..2n
    "campbell": {"operating_frequency_hz": 13.55, "resonance_margin": 0.1, "speed_range_hz": [0.0, 27.1],
                 "frequency_range_hz": [0.0, 44.7], "natural_frequencies_hz": [2.5, 14.1], "dominant_dofs": ["x1", "phi"],
                 "order_1_hz": {"x": [0.0, 27.1], "y": [0.0, 27.1]}, "order_2_hz": {"x": [0.0, 22.35], "y": [0.0, 44.7]},
                 "order_3_hz": {"x": [0.0, 14.9], "y": [0.0, 44.7]},
                 "crossings": [{"mode": m, "harmonic": k, "natural_frequency_hz": f, "speed_hz": f / k,
                                "relative_distance": f / k / 13.55 - 1, "flagged": abs(f / k / 13.55 - 1) < 0.1,
                                "label": f"f{m}·{k}×", "labelled": (m, k) != (1, 3)}
                               for m, f in ((1, 2.5), (2, 14.1)) for k in (1, 2, 3)]},
    # app/measurements/view.py's sources of a recording's figures: members named by sensor or channel
    "orbits": {"members": [{"value": name, "sweep": {case: {"x_mm": [dx + v for v in (1.0, 0.0, -1.0, 1.0)],
                                                           "y_mm": [0.0, 2.0 * f, 0.0, 0.0]}
                                                    for case, f in (("measured", 1.0), ("with_impact", 1.1),
                                                                    ("without_impact", 0.5))}}
                           for name, dx in (("feed_left", 0.0), ("discharge_left", 5.0))]},
    "trend": {"members": [{"value": "feed_left", "sweep": {"f_hz": [10.0, 13.55],
                                                           "measured": {"stroke_mm": [8.0, 9.0], "angle_deg": [40.0, 45.0]},
                                                           "with_impact": {"stroke_mm": [8.1, 9.2], "angle_deg": [41.0, 44.0]}}}]},
    "spectra": {"members": [{"value": "ch1", "sweep": {"f_hz": F_HZ, "rms": [0.1, 1.0, 0.01, 0.001]}}],
                "operating_frequency_hz": 13.55},
}
UM_PP_RPM_MS = {"len": "um", "amp": "pp", "freq": "rpm", "time": "ms"}


def traces(fig: dict, panel: int) -> list[dict]:
    suffix = "" if panel == 0 else str(panel + 1)
    return [t for t in fig["data"] if t["yaxis"] == f"y{suffix}"]


def scaled(values, factor):
    return [v * factor for v in values]


def approx_list(values):
    return pytest.approx(values, rel=1e-12, abs=1e-15)


# ------------------------------------------------------------------------- the specs


def test_specs_are_json_and_cover_figs_9_to_16_once():
    specs = S.figure_specs()
    assert json.loads(json.dumps(specs, allow_nan=False)) == specs
    ids = [s["id"] for s in specs]
    assert len(ids) == len(set(ids))
    assert sorted(s["paper_figure"] for s in specs if s["paper_figure"]) == list(range(9, 17))
    for s in specs:
        assert s["title"] and s["caption"] and s["panels"]
        assert len(s["panels"]) <= s["grid"]["rows"] * s["grid"]["columns"]
        assert set(s["sources"]) <= {"impact", "steady", "transient", "sweep", "study", "campbell", "orbits", "trend",
                                     "spectra"}
        for p in s["panels"]:
            assert p["x"]["quantity"] in ("time", "frequency", "displacement")
            assert p["y"]["quantity"] in ("displacement", "amplitude", "force", "moment", "frequency", "angle",
                                          "spectrum")
            assert p["y"]["unit"] or p["y"]["quantity"] not in ("angle", "spectrum")  # no unit toggle of their own
    with pytest.raises(KeyError, match="fig99"):
        S.figure_spec("fig99")


def test_panel_domains_tile_the_grid_without_overlap():
    spec = S.figure_spec("fig10")  # 2 x 3, widths 2 : 2 : 1.2
    doms = [F.panel_domains(spec["grid"], i) for i in range(6)]
    assert doms[0][0][0] == 0 and doms[2][0][1] == 1 and doms[0][1][1] == 1 and doms[3][1][0] == 0
    assert doms[0][0][1] < doms[1][0][0] < doms[1][0][1] < doms[2][0][0]
    assert (doms[0][0][1] - doms[0][0][0]) / (doms[2][0][1] - doms[2][0][0]) == pytest.approx(2 / 1.2, rel=1e-4)
    assert doms[3][1][1] < doms[0][1][0]


# ------------------------------------------------------------------------- one value test per figure


def test_fig9_force_in_kN_and_moment_in_kN_m():
    fig = F.figure_dict("fig9", SOURCES, UM_PP_RPM_MS)
    imp = SOURCES["impact"]
    for panel, key, unit in ((0, "Fx_N", "kN"), (1, "Fy_N", "kN"), (2, "M1_N_m", "kN·m")):
        (tr,) = traces(fig, panel)
        assert tr["y"] == approx_list(scaled(imp[key], 1e-3))
        assert tr["x"] == approx_list(scaled(T, 1000.0))  # ms
        assert fig["layout"][f"yaxis{'' if panel == 0 else panel + 1}"]["title"]["text"].endswith(f"[{unit}]")
    assert fig["layout"]["title"]["text"].startswith("Fig. 9 — ")


def test_fig10_main_frame_from_rest_and_steady_in_um():
    fig = F.figure_dict("fig10", SOURCES, {"len": "um"})
    tr = SOURCES["transient"]
    (without,) = traces(fig, 0)
    assert without["y"] == approx_list(scaled(tr["without_impact"]["x1_mm"]["y"], 1000.0))
    assert without["x"] == approx_list(tr["without_impact"]["x1_mm"]["x"])
    (with_,) = traces(fig, 4)  # y1, with impact
    assert with_["y"] == approx_list(scaled(tr["with_impact"]["y1_mm"]["y"], 1000.0))
    steady = {t["name"]: t for t in traces(fig, 2)}
    assert steady["with impact, steady"]["y"] == approx_list(scaled(SOURCES["steady"]["with_impact"]["x1_mm"], 1000.0))
    assert steady["without impact, steady"]["x"] == approx_list(T)
    assert fig["layout"]["yaxis"]["title"]["text"] == "displacement x₁ [µm]"


def test_fig11_floating_frame_in_mm():
    fig = F.figure_dict("fig11", SOURCES)
    (tr,) = traces(fig, 3)  # y2 from rest without impact
    assert tr["y"] == approx_list(SOURCES["transient"]["without_impact"]["y2_mm"]["y"])
    steady = {t["name"]: t["y"] for t in traces(fig, 2)}
    assert steady["with impact, steady"] == approx_list(SOURCES["steady"]["with_impact"]["x2_mm"])


def test_fig12_floating_trajectory_is_the_sum_of_main_and_relative():
    fig = F.figure_dict("fig12", SOURCES, {"len": "um"})
    q = SOURCES["steady"]["with_impact"]
    floating = next(t for t in traces(fig, 0) if t["name"] == "with impact")
    assert floating["x"] == approx_list([(a + b) * 1000 for a, b in zip(q["x1_mm"], q["x2_mm"])])
    assert floating["y"] == approx_list([(a + b) * 1000 for a, b in zip(q["y1_mm"], q["y2_mm"])])
    main = next(t for t in traces(fig, 1) if t["name"] == "without impact")
    assert main["x"] == approx_list(scaled(SOURCES["steady"]["without_impact"]["x1_mm"], 1000.0))
    assert fig["layout"]["yaxis"]["scaleanchor"] == "x" and fig["layout"]["yaxis2"]["scaleanchor"] == "x2"


def test_fig13_phi_stays_in_rad_whatever_the_length_unit():
    fig = F.figure_dict("fig13", SOURCES, UM_PP_RPM_MS)
    (tr,) = traces(fig, 1)
    assert tr["y"] == approx_list(SOURCES["transient"]["with_impact"]["phi_rad"]["y"])
    assert tr["x"] == approx_list(scaled(SOURCES["transient"]["with_impact"]["phi_rad"]["x"], 1000.0))
    assert fig["layout"]["yaxis"]["title"]["text"] == "rotation φ [rad]"


@pytest.mark.parametrize("fig_id, names", [
    ("fig14", ["with impact, m = 5000 kg", "with impact, m = 6000 kg", "with impact, m = 7000 kg"]),
    ("fig15", ["with impact, η = 5000", "with impact, η = 6000", "with impact, η = 7000"]),
    ("fig16", ["with impact, T = 5000 g", "with impact, T = 6000 g", "with impact, T = 7000 g"]),
])
def test_figs_14_to_16_members_and_baseline_peak_to_peak(fig_id, names):
    fig = F.figure_dict(fig_id, SOURCES, UM_PP_RPM_MS)
    study = SOURCES["study"]
    for panel, dof in enumerate(S.LINEAR_DOFS):
        got = traces(fig, panel)
        assert [t["name"] for t in got] == names + ["without impact (baseline)"]
        key = S.SERIES_KEY[dof]
        for t, m in zip(got, study["members"]):
            assert t["y"] == approx_list(scaled(m["sweep"]["with_impact"][key], 2000.0))  # µm, peak-to-peak
            assert t["x"] == approx_list(scaled(F_HZ, 60.0))  # rpm
        assert got[-1]["y"] == approx_list(scaled(study["baseline"]["sweep"]["without_impact"][key], 2000.0))
        assert len({t["line"]["color"] for t in got[:3]}) == 3
    layout = fig["layout"]
    assert layout["yaxis"]["type"] == "log" and layout["yaxis"]["title"]["text"] == "x₁ amplitude p-p [µm]"
    assert [s["x0"] for s in layout["shapes"]] == pytest.approx([13.55 * 60] * 4)


def test_period_view_stacks_the_five_dofs():
    fig = F.figure_dict("period", SOURCES, {"time": "ms"})
    for panel, dof in enumerate(S.DOFS):
        got = {t["name"]: t for t in traces(fig, panel)}
        assert got["with impact"]["y"] == approx_list(SOURCES["steady"]["with_impact"][S.SERIES_KEY[dof]])
        assert got["without impact"]["x"] == approx_list(scaled(T, 1000.0))


def test_transient_view_and_trajectory_view():
    fig = F.figure_dict("transient", SOURCES)
    (w,) = [t for t in traces(fig, 4) if t["name"] == "with impact"]
    assert w["y"] == approx_list(SOURCES["transient"]["with_impact"]["phi_rad"]["y"])
    traj, fig12 = F.figure_dict("trajectory", SOURCES)["data"], F.figure_dict("fig12", SOURCES)["data"]
    assert [(t["x"], t["y"]) for t in traj] == [(t["x"], t["y"]) for t in fig12] and len(traj) == 4


def test_sweep_view_markers_in_rpm():
    fig = F.figure_dict("sweep", SOURCES, {"freq": "rpm"})
    got = {t["name"]: t for t in traces(fig, 3)}
    assert got["with impact"]["y"] == approx_list(SOURCES["sweep"]["with_impact"]["y2_mm"])
    assert got["without impact"]["x"] == approx_list(scaled(F_HZ, 60.0))
    xs = sorted({s["x0"] for s in fig["layout"]["shapes"]})
    assert xs == pytest.approx([2.5 * 60, 7.25 * 60, 13.55 * 60])
    assert {a["text"] for a in fig["layout"]["annotations"]} >= {"f1", "f2", "n"}
    assert fig["layout"]["xaxis"]["title"]["text"] == "speed n [rpm]"
    assert F.figure_dict("sweep", SOURCES)["layout"]["xaxis"]["title"]["text"] == "frequency f [Hz]"


CLOSE_MARKERS = {**SOURCES["sweep"], "f_hz": [1.0, 30.0], "natural_frequencies_hz": [2.5, 7.25, 12.9, 14.1],
                 "operating_frequency_hz": 13.55}


def test_marker_labels_do_not_overlap():
    """Labels of markers closer than MARKER_LABEL_GAP of the span sit on different rows (above / below the
    panel's top edge: yanchor bottom / top); the
    default preset's φ mode (f4) lies 4 % above the operating speed n."""
    fig = F.figure_dict("sweep", {"sweep": CLOSE_MARKERS})
    notes = [a for a in fig["layout"]["annotations"] if a["xref"] == "x" and a["text"] in ("f1", "f2", "f3", "f4", "n")]
    assert [a["text"] for a in notes] == ["f1", "f2", "f3", "n", "f4"]  # sorted by frequency
    gap = S.MARKER_LABEL_GAP * (30.0 - 1.0)
    for i, a in enumerate(notes):
        for b in notes[i + 1:]:
            if abs(a["x"] - b["x"]) < gap:
                assert a["yanchor"] != b["yanchor"], (a["text"], b["text"])
    by = {a["text"]: a["yanchor"] for a in notes}
    assert by["n"] != by["f4"] and by["f3"] != by["n"] and by["f1"] == by["f2"] == "bottom"


@pytest.mark.parametrize("units, factor, x_title", [({}, 1.0, "speed n/60 [Hz]"), ({"freq": "rpm"}, 60.0, "speed n [rpm]")])
def test_campbell_crossings_at_60_fn_over_k_with_the_speed_lines_and_the_margin_band(units, factor, x_title):
    c = SOURCES["campbell"]
    fig = F.figure_dict("campbell", SOURCES, units, x_range=c["speed_range_hz"])
    got = {t["name"]: t for t in fig["data"]}
    assert list(got) == ["1× speed", "2× speed", "3× speed", "crossings"]
    assert got["2× speed"]["x"] == approx_list(scaled(c["order_2_hz"]["x"], factor))
    assert got["2× speed"]["y"] == approx_list(scaled(c["order_2_hz"]["y"], factor))
    cross = got["crossings"]
    assert cross["mode"] == "markers+text" and cross["customdata"] == [r["label"] for r in c["crossings"]]
    assert cross["text"] == [r["label"] if r["labelled"] else "" for r in c["crossings"]]  # crowded: hover only
    assert cross["x"] == approx_list([60 * r["natural_frequency_hz"] / r["harmonic"] * factor / 60 for r in c["crossings"]])
    assert cross["y"] == approx_list([r["natural_frequency_hz"] * factor for r in c["crossings"]])
    flagged = [col == S.COLORS["with"] for col in cross["marker"]["color"]]
    assert flagged == [r["flagged"] for r in c["crossings"]] and flagged.count(True) == 1  # f2 (φ) at 1×: +4.1 %
    layout = fig["layout"]
    assert layout["xaxis"]["title"]["text"] == x_title and layout["xaxis"]["range"] == approx_list([0, 27.1 * factor])
    band, n_line, *levels = layout["shapes"]
    assert (band["type"], band["x0"], band["x1"]) == ("rect", pytest.approx(13.55 * 0.9 * factor), pytest.approx(13.55 * 1.1 * factor))
    assert n_line["x0"] == pytest.approx(13.55 * factor) and n_line["yref"] == "y domain"
    assert [(s["y0"], s["xref"]) for s in levels] == [(pytest.approx(f * factor), "x domain") for f in (2.5, 14.1)]
    assert [a["text"] for a in layout["annotations"]] == ["±10 %", "n", "f1 (x₁)", "f2 (φ)"]


def test_study_view_labels_from_the_source():
    study = {**SOURCES["study"], "label": "k₂ₓ", "unit": "N/m"}
    fig = F.figure_dict("study", {"study": study})
    names = [t["name"] for t in traces(fig, 0)]
    assert names == [f"k₂ₓ = {v} N/m ({case})" for case in ("with", "w/o") for v in (5000, 6000, 7000)]
    got = {t["name"]: t["y"] for t in traces(fig, 1)}
    assert got["k₂ₓ = 7000 N/m (w/o)"] == approx_list(study["members"][2]["sweep"]["without_impact"]["y1_mm"])


def test_compare_case_is_drawn_first_in_grey_and_missing_data_is_left_out():
    case_a = {"impact": {"t_s": T, "Fx_N": [1.0, 2.0, 3.0, 4.0]}}
    fig = F.figure_dict("fig9", {"impact": {"t_s": T, "Fx_N": SOURCES["impact"]["Fx_N"]}}, compare=case_a)
    assert [t["name"] for t in fig["data"]] == ["A · F_x", "F_x"]
    assert fig["data"][0]["y"] == approx_list([1e-3, 2e-3, 3e-3, 4e-3]) and fig["data"][0]["uid"].startswith("A-")
    assert fig["data"][0]["line"]["color"] != fig["data"][1]["line"]["color"]
    assert F.figure_dict("fig14", {})["data"] == []


def test_orbit_views_name_each_sensor_and_keep_degrees_in_any_unit():
    fig = F.figure_dict("orbits", SOURCES, UM_PP_RPM_MS)
    names = [t["name"] for t in fig["data"]]
    assert names[:2] == ["measured, feed_left", "measured, discharge_left"]
    assert fig["data"][1]["x"] == approx_list([6000.0, 5000.0, 4000.0, 6000.0])  # µm
    assert fig["layout"]["yaxis"]["scaleanchor"] == "x"  # to scale
    trend = F.figure_dict("orbit_trend", SOURCES, {"freq": "rpm", "len": "um"})
    angle = traces(trend, 1)[0]
    assert angle["y"] == [40.0, 45.0] and angle["x"] == approx_list([600.0, 813.0])
    assert trend["layout"]["yaxis2"]["title"]["text"] == "stroke angle [°]"
    spectra = F.figure_dict("recording_spectra", SOURCES)
    assert spectra["data"][0]["name"] == "ch1" and spectra["layout"]["yaxis"]["type"] == "log"
    assert spectra["layout"]["yaxis"]["title"]["text"] == "RMS amplitude [channel unit]"


def test_format_value_prints_like_javascript():
    assert [F.format_value(v) for v in (6000.0, 0.2, 2.4000000001, 1e-7, 1234567.0, -0.5)] == \
        ["6000", "0.2", "2.4", "1e-7", "1234570", "-0.5"]


def test_build_figure_is_a_plotly_figure():
    fig = F.build_figure("fig16", SOURCES)
    assert len(fig.data) == 16 and fig.layout.yaxis4.type == "log"
    assert math.isclose(fig.data[0].y[1], SOURCES["study"]["members"][0]["sweep"]["with_impact"]["x1_mm"][1])


# ------------------------------------------------------------------------- the same figure in the browser


def browser_figures(browser, cases: list[dict]) -> list[dict]:
    """static/js/figures.js's buildFigure on each case, in Debian's chromium (the module served from disk)."""
    page = browser.new_page()
    try:
        def serve(route):
            name = route.request.url.split("http://figures.test/", 1)[1]
            body = (STATIC / name).read_text() if name.endswith(".js") else "<!doctype html><title>figures</title>"
            route.fulfill(status=200, body=body,
                          content_type="text/javascript" if name.endswith(".js") else "text/html")
        page.route("http://figures.test/**", serve)
        page.goto("http://figures.test/index.html")
        return page.evaluate("""async (cases) => {
            const m = await import('/js/figures.js');
            return cases.map((c) => m.buildFigure(c.spec, c.sources, c.units, c.options));
        }""", cases)
    finally:
        page.close()


def test_javascript_builder_matches_python(browser):
    unit_sets = [{}, UM_PP_RPM_MS, {"len": "um", "freq": "rpm"}]
    cases = []
    for spec in S.figure_specs():
        for units in unit_sets:
            cases.append({"spec": spec, "sources": SOURCES, "units": units, "options": {}})
        cases.append({"spec": spec, "sources": SOURCES, "units": {}, "options": {
            "compare": SOURCES, "title": False, "xRange": [1.0, 30.0], "revision": "r1"}})
    for units in unit_sets:  # staggered marker labels
        cases.append({"spec": S.figure_spec("sweep"), "sources": {"sweep": CLOSE_MARKERS}, "units": units, "options": {}})
    js = browser_figures(browser, cases)
    for case, got in zip(cases, js):
        o = case["options"]
        py = F.figure_dict(case["spec"], case["sources"], case["units"], compare=o.get("compare"),
                           title=o.get("title", True), x_range=o.get("xRange"), revision=o.get("revision"))
        assert got == json.loads(json.dumps(py)), (case["spec"]["id"], case["units"], o.keys())
