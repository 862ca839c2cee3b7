"""One definition per figure: the paper's Figs 9-16 and the dashboard's views of the same data.

Each figure is a declarative, JSON-ready spec (`figure_specs()`, served by GET /api/figures and
in GET /api/schema under "figures"). Two interpreters draw a spec: `figure_dict`/`build_figure`
in app/figures/build.py (PNG export, notebooks) and `buildFigure` in static/js/figures.js (report page,
dashboard).
They produce the same Plotly {data, layout}; tests/app/report/test_figures.py runs both on the same input.

Spec format (every key always present):

    {"id": "fig10", "paper_figure": 10 | None, "title": str, "caption": str,
     "sources": ["transient", "steady"],           # the data the figure reads
     "study": None | {"name", "field", "label", "unit"},   # Figs 14-16: which paper study
     "grid": {"rows", "columns", "column_widths": [..] | None, "horizontal_gap", "vertical_gap"},
     "size": {"width", "height"},                  # px, for the page and the PNG
     "default_units": {"len", "freq", "amp", "time"},  # the unit choices a builder starts from
     "layout", "axis", "panel_title", "title_margin_top", "marker_styles", "dof_symbols",  # drawing constants
     "level_label_shift_px", "margin_label_step", "marker_labels": {"gap", "rows", "background"},  # both builders read, so
                                                   # the browser copies none of them
     "panels": [{"title": str,
                 "x": {"quantity": "time" | "frequency" | "displacement", "dof": None | "x1", "label": str,
                       "name": str, "rpm_name": None | str,    # the axis title: "<name> <label> [unit]" (name may be "")
                       "rangemode": None | "tozero",           # Plotly's autorange mode (None: its default)
                       "unit": None | str,                     # a fixed unit (°, dB, the channel's), no toggle
                       "toggle": None | "len" | "freq" | "time",  # the unit choice the axis follows, and its
                       "shown": {choice: [factor, unit]} | [factor, unit] | None,  # conversions from the
                       "amplitude_factor": None | {"0pk": 1, "pp": 2}},  # API's unit (core.presentation)
                 "y": {"quantity": "displacement" | "amplitude" | "force" | "moment" | "frequency", ...},
                 "log_y": bool, "equal_aspect": bool,          # (in rpm the title is "<rpm_name> [rpm]")
                 "markers": [] | ["natural_frequencies", "operating_speed", "margin_band",
                                  "natural_frequency_levels"],  # vertical lines, the band around the
                 "traces": [TRACE, ...]}, ...]}                 # operating speed, horizontal lines
    TRACE = {"name": str,            # "{member}" is replaced by "m = 5000 kg" for study members
             "source": "impact" | "steady" | "transient" | "sweep" | "study",
             "members": None | "each" | "baseline",   # study traces: one per member / the baseline
             "case": None | "with_impact" | "without_impact",
             "x": None | [series keys],  # None: the source's abscissa (t_s or f_hz); else their sum
             "y": [series keys],         # summed: ["x1_mm", "x2_mm"] is the floating frame x1 + x2
             "style": {"color", "dash", "width"}, "palette": None | [colors],
             "compare_style": {"color", "dash", "width"},   # the style of case A (options.compare)
             "rows": None | key,         # the x, y keys name fields of the records source[key], one point each
             "points": None | {"text": key, "flag": key, "colors": [color, flagged color], "symbol", "size",
                               "line_width", "shown": None | key}}   # labelled markers instead of a line,
                                        # coloured by a flag; where the `shown` field is false the label is
                                        # only in the hover (crowded crossings)

Sources carry the API's JSON shapes and units (mm, rad, N, N·m, s, Hz):
  impact    = {"t_s", "Fx_N", "Fy_N", "M1_N_m"}                 (POST /api/solve "period")
  steady    = {"t_s", "with_impact": {"x1_mm", ..., "phi_rad"}, "without_impact": {...}}
  transient = the same shape (POST /api/time transient lines, concatenated)
  sweep     = {"f_hz", "with_impact", "without_impact", "natural_frequencies_hz", "operating_frequency_hz"}
  study     = {"members": [{"value", "sweep": <sweep>}], "baseline": None | {"value", "sweep"},
               "label"?, "unit"?, "operating_frequency_hz"?}
  campbell  = POST /api/solve design_checks.campbell: {"operating_frequency_hz", "resonance_margin",
               "natural_frequencies_hz", "dominant_dofs", "order_1_hz": {"x", "y"}, ..., "crossings": [
               {"speed_hz", "natural_frequency_hz", "label", "flagged", ...}], "speed_range_hz", ...}
A series is a list sharing the source's abscissa, or {"x": [...], "y": [...]} with its own
(the report's min/max envelopes of the transients). A trace whose data is missing is left out.
"""

from __future__ import annotations

from typing import Any

from flipflow.core.model import HARMONICS_CHECKED
from flipflow.core.presentation import (AMPLITUDE_FACTOR, DEFAULT_UNITS, DOF_SYMBOL, DOFS, LINEAR_DOFS,  # noqa: F401
                                        UNIT_CHOICES, axis_units, series_key)

SERIES_KEY = {dof: series_key(dof) for dof in DOFS}

COLORS = {"with": "#c62828", "without": "#1565c0", "compare_with": "#424242", "compare_without": "#9e9e9e",
          "baseline": "#000000", "operating": "#2e7d32", "natural": "#8d6e63",
          "Fx": "#1565c0", "Fy": "#ef6c00", "M1": "#2e7d32"}
PALETTE = ["#1565c0", "#c62828", "#2e7d32", "#6a1b9a", "#ef6c00", "#00838f", "#ad1457", "#4e342e"]
# Plotly layout and axis fragments every figure starts from (both builders copy them from the spec)
BASE_LAYOUT = {"font": {"size": 11}, "paper_bgcolor": "#fff", "plot_bgcolor": "#fff", "hovermode": "closest",
               "margin": {"t": 28, "l": 64, "r": 16, "b": 84},
               "legend": {"orientation": "h", "x": 0, "y": 0, "yref": "container", "yanchor": "bottom"}}
MARKER_LABEL_GAP = 0.04  # labels of markers closer than this fraction of the frequency span are staggered
MARKER_LABEL_ROWS = 2  # above the panel's top edge, and just below it (inside, on a light background)
MARKER_LABEL_BACKGROUND = "rgba(255,255,255,0.8)"
MARGIN_LABEL_STEP = 0.06  # the wider (pass) resonance band's label sits this fraction of the plot height lower
# a Campbell crossing is labelled only where its label box (about 14 characters of 9 px text beside the
# marker) stays clear of the labels of crossings nearer the operating speed: this fraction of the diagram's
# speed and frequency spans (a 480 px by 560 px plot area on a 1280 px wide page); the others keep a hover
CROSSING_LABEL_GAP = {"speed": 0.2, "frequency": 0.035}
LEVEL_LABEL_SHIFT_PX = 44  # the next row of a horizontal line's labels sits this far left of the last
TITLE_MARGIN_TOP = 60  # px above the panels when the figure carries its title (PNG export)
# tick labels as plain numbers (15,000 µm, not Plotly's SI-prefixed 15k µm); log axes set their own
BASE_AXIS = {"automargin": True, "gridcolor": "#e6e6e6", "zerolinecolor": "#bdbdbd", "linecolor": "#9e9e9e",
             "mirror": True, "ticks": "outside", "ticklen": 3, "exponentformat": "none", "separatethousands": True}
# a panel's title inside its top-left corner: above the panel it would sit on the tick labels of the panel above
PANEL_TITLE = {"x": 0.01, "y": 0.99, "xanchor": "left", "yanchor": "top", "showarrow": False, "font": {"size": 10},
               "bgcolor": MARKER_LABEL_BACKGROUND}
MARKER_STYLES = {"natural_frequencies": {"color": COLORS["natural"], "width": 1, "dash": "dot"},
                 "operating_speed": {"color": COLORS["operating"], "width": 1.5, "dash": "solid"},
                 "natural_frequency_levels": {"color": COLORS["natural"], "width": 1.6, "dash": "solid"},
                 "margin_band": {"color": COLORS["operating"], "fill": "rgba(46,125,50,0.10)"}}
ORDER_DASH = ("solid", "dash", "dot")  # the 1×, 2×, 3× speed lines of the Campbell diagram
PAPER_STUDY_FIGURES = (
    (14, "material_mass", "material_mass_kg", "m", "kg", "material mass"),
    (15, "binding_coefficient", "binding_coefficient", "η", "", "binding coefficient"),
    (16, "material_acceleration", "panel_accel_g", "T", "g", "material (panel) acceleration"),
)


# --------------------------------------------------------------------------- spec pieces

def _style(color: str, dash: str = "solid", width: float = 1.4) -> dict[str, Any]:
    return {"color": color, "dash": dash, "width": width}


def _trace(name: str, source: str, y: list[str], style: dict[str, Any], case: str | None = None,
           x: list[str] | None = None, members: str | None = None, palette: list[str] | None = None,
           compare: dict[str, Any] | None = None, rows: str | None = None,
           points: dict[str, Any] | None = None) -> dict[str, Any]:
    grey = COLORS["compare_without"] if case == "without_impact" else COLORS["compare_with"]
    return {"name": name, "source": source, "members": members, "case": case, "x": x, "y": y,
            "style": style, "palette": palette, "compare_style": compare or _style(grey, "dot", 1.1),
            "rows": rows, "points": points}


def _axis(quantity: str, dof: str | None = None, label: str | None = None, name: str | None = None) -> dict[str, Any]:
    """An axis; `name` "" leaves the quantity's word out of its title ("x₁ [mm]", for short stacked panels)."""
    default = {"time": "t", "frequency": "f"}.get(quantity, DOF_SYMBOL.get(dof or "", ""))
    if name is None:
        name = "rotation" if dof == "phi" and quantity == "displacement" else quantity
    toggle, shown = axis_units(quantity, dof)
    return {"quantity": quantity, "dof": dof, "label": label or default, "name": name,
            "rpm_name": "speed n" if quantity == "frequency" else None, "rangemode": None, "unit": None,
            "toggle": toggle, "shown": shown,
            "amplitude_factor": dict(AMPLITUDE_FACTOR) if quantity == "amplitude" else None}


def _panel(title: str, x: dict, y: dict, traces: list[dict], log_y: bool = False, equal_aspect: bool = False,
           markers: list[str] | None = None) -> dict[str, Any]:
    return {"title": title, "x": x, "y": y, "log_y": log_y, "equal_aspect": equal_aspect,
            "markers": markers or [], "traces": traces}


def _grid(rows: int, columns: int, widths: list[float] | None = None, hgap: float = 0.07,
          vgap: float = 0.1) -> dict[str, Any]:
    return {"rows": rows, "columns": columns, "column_widths": widths, "horizontal_gap": hgap, "vertical_gap": vgap}


def _spec(fig_id: str, paper: int | None, title: str, caption: str, grid: dict, panels: list[dict],
          height: int, study: dict | None = None, width: int = 1100) -> dict[str, Any]:
    sources = sorted({t["source"] for p in panels for t in p["traces"]})
    return {"id": fig_id, "paper_figure": paper, "title": title, "caption": caption, "sources": sources,
            "study": study, "grid": grid, "size": {"width": width, "height": height}, "panels": panels,
            "layout": BASE_LAYOUT, "title_margin_top": TITLE_MARGIN_TOP, "axis": BASE_AXIS, "panel_title": PANEL_TITLE,
            "marker_styles": MARKER_STYLES, "dof_symbols": DOF_SYMBOL, "default_units": DEFAULT_UNITS, "level_label_shift_px": LEVEL_LABEL_SHIFT_PX,
            "margin_label_step": MARGIN_LABEL_STEP, "marker_labels": {"gap": MARKER_LABEL_GAP, "rows": MARKER_LABEL_ROWS, "background": MARKER_LABEL_BACKGROUND}}


def _case_traces(source: str, dof: str, label_suffix: str, dash_without: str = "dash") -> list[dict]:
    key = SERIES_KEY[dof]
    return [_trace(f"without impact{label_suffix}", source, [key], _style(COLORS["without"], dash_without, 1.2),
                   "without_impact"),
            _trace(f"with impact{label_suffix}", source, [key], _style(COLORS["with"], "solid", 1.4), "with_impact")]


def _from_rest_panels(dof: str) -> list[dict]:
    """One row of Figs 10, 11, 13: from rest without impact, with impact, and the steady state."""
    key = SERIES_KEY[dof]
    sym = DOF_SYMBOL[dof]
    rest = [_panel(f"{sym}, {label}, from rest", _axis("time"), _axis("displacement", dof),
                   [_trace(f"from rest, {label}", "transient", [key],
                           _style(COLORS["with" if case == "with_impact" else "without"], "solid", 0.7), case)])
            for case, label in (("without_impact", "without impact"), ("with_impact", "with impact"))]
    steady = _panel(f"{sym}, steady state", _axis("time"), _axis("displacement", dof),
                    _case_traces("steady", dof, ", steady", "dot"))
    return rest + [steady]


def _time_figure(fig_id: str, paper: int, title: str, caption: str, dofs: tuple[str, ...]) -> dict[str, Any]:
    panels = [p for dof in dofs for p in _from_rest_panels(dof)]
    return _spec(fig_id, paper, title, caption, _grid(len(dofs), 3, [2, 2, 1.2], 0.06, 0.16), panels,
                 300 + 260 * len(dofs))


def _fig9() -> dict[str, Any]:
    rows = (("Fx_N", "F_x", "force", "(A) impact force F_x", "Fx"), ("Fy_N", "F_y", "force", "(B) impact force F_y", "Fy"),
            ("M1_N_m", "M_1", "moment", "(C) impact moment M_1", "M1"))
    panels = [_panel(title, _axis("time"), _axis(q, label=label, name=""),  # the panel's title names the quantity
                     [_trace(label, "impact", [key], _style(COLORS[color], "solid", 1.2))])
              for key, label, q, title, color in rows]
    return _spec("fig9", 9, "material impact force and moment", "Impact force F_x, F_y and moment M_1 of the "
                 "material on the panels in the steady state, booked at the launch time (eqs 20-40).",
                 _grid(3, 1, None, 0.07, 0.12), panels, 720)


def _trajectory_panels(source: str) -> list[dict]:
    def pair(x: list[str], y: list[str]) -> list[dict]:
        return [_trace("with impact", source, y, _style(COLORS["with"]), "with_impact", x),
                _trace("without impact", source, y, _style(COLORS["without"], "dash"), "without_impact", x)]
    return [_panel("(A) floating frame (x₁ + x₂, y₁ + y₂)", _axis("displacement", "x1", "x₁ + x₂"),
                   _axis("displacement", "y1", "y₁ + y₂"), pair(["x1_mm", "x2_mm"], ["y1_mm", "y2_mm"]),
                   equal_aspect=True),
            _panel("(B) main frame (x₁, y₁)", _axis("displacement", "x1"), _axis("displacement", "y1"),
                   pair(["x1_mm"], ["y1_mm"]), equal_aspect=True)]


def _fig12() -> dict[str, Any]:
    return _spec("fig12", 12, "centroid trajectories", "Centroid trajectories of the floating and the main "
                 "frame over one steady-state period, with and without impact.", _grid(1, 2, None, 0.12),
                 _trajectory_panels("steady"), 520)


def _amplitude_panels(traces_of, markers: list[str]) -> list[dict]:
    return [_panel(f"({'ABCD'[i]}) {DOF_SYMBOL[dof]}", _axis("frequency"), _axis("amplitude", dof),
                   traces_of(dof), log_y=True, markers=markers) for i, dof in enumerate(LINEAR_DOFS)]


def _study_figure(paper: int, name: str, field: str, label: str, unit: str, what: str) -> dict[str, Any]:
    def traces(dof: str) -> list[dict]:
        key = SERIES_KEY[dof]
        return [_trace("with impact, {member}", "study", [key], _style(PALETTE[0]), "with_impact",
                       members="each", palette=PALETTE[:3]),
                _trace("without impact (baseline)", "study", [key], _style(COLORS["baseline"], "dash", 1.0),
                       "without_impact", members="baseline")]
    return _spec(f"fig{paper}", paper, f"amplitude-frequency curves, {what}",
                 f"Amplitudes of x₁, y₁, x₂, y₂ over the excitation frequency for three values of the {what} "
                 "with impact, and the baseline without impact (section 5).", _grid(2, 2, None, 0.08, 0.14),
                 _amplitude_panels(traces, ["operating_speed"]), 760,
                 {"name": name, "field": field, "label": label, "unit": unit})


def _campbell() -> dict[str, Any]:
    """Natural frequencies against speed: the modes (horizontal), the k× speed lines and their crossings."""
    orders = [_trace(f"{k}× speed", "campbell", [f"order_{k}_hz"], _style("#616161", ORDER_DASH[i], 1.0))
              for i, k in enumerate(HARMONICS_CHECKED)]
    crossings = _trace("crossings", "campbell", ["natural_frequency_hz"], _style("#424242"), x=["speed_hz"],
                       rows="crossings", points={"text": "label", "flag": "flagged", "colors": ["#424242", COLORS["with"]],
                                                 "symbol": "circle-open", "size": 7, "line_width": 2,
                                                 "shown": "labelled"})
    x = {**_axis("frequency", label="n/60"), "name": "speed", "rangemode": "tozero"}
    y = {**_axis("frequency"), "rpm_name": "frequency f", "rangemode": "tozero"}
    return _spec("campbell", None, "Campbell diagram", "Natural frequencies against speed with the 1×, 2× and "
                 "3× speed lines. M and K do not depend on speed, so each mode is a horizontal line; it meets the "
                 "k× line at n = 60·f_n/k, labelled with the mode, k and the distance from the operating speed n, "
                 "whose resonance-margin band is shaded.", _grid(1, 1),
                 [_panel("", x, y, orders + [crossings],
                         markers=["margin_band", "operating_speed", "natural_frequency_levels"])], 520, width=900)


def _dashboard_views() -> list[dict[str, Any]]:
    """The dashboard's views of the same figures: all five DOFs stacked, the sweep, any study, the Campbell
    diagram."""
    def stacked(source: str) -> list[dict]:
        return [_panel("", _axis("time"), _axis("displacement", dof, name=""), _case_traces(source, dof, ""))
                for dof in DOFS]  # five panels in one card: "x₁ [mm]" fits beside a short panel

    def study_traces(dof: str) -> list[dict]:
        key = SERIES_KEY[dof]
        return [_trace("{member} (with)", "study", [key], _style(PALETTE[0], "solid", 1.5), "with_impact",
                       members="each", palette=PALETTE),
                _trace("{member} (w/o)", "study", [key], _style(PALETTE[0], "dash", 1.0), "without_impact",
                       members="each", palette=PALETTE)]
    return [
        _spec("period", None, "steady-state period", "The five DOFs over one steady-state period with and "
              "without impact (the steady column of Figs 10, 11, 13).", _grid(5, 1, None, 0.07, 0.04),
              stacked("steady"), 640, width=700),
        _spec("transient", None, "transient from rest", "The five DOFs from rest, with and without impact "
              "(the from-rest columns of Figs 10, 11, 13).", _grid(5, 1, None, 0.07, 0.04),
              stacked("transient"), 640, width=900),
        _spec("trajectory", None, "centroid trajectories", "Fig 12 of the current scenario.",
              _grid(1, 2, None, 0.12), _trajectory_panels("steady"), 420, width=900),
        _spec("sweep", None, "amplitude-frequency curves", "Amplitudes of x₁, y₁, x₂, y₂ over the excitation "
              "frequency with and without impact; natural frequencies and the operating speed marked.",
              _grid(2, 2, None, 0.08, 0.14),
              _amplitude_panels(lambda dof: _case_traces("sweep", dof, ""), ["natural_frequencies", "operating_speed"]),
              640),
        _spec("study", None, "parameter study", "One family of amplitude-frequency curves per value of the "
              "studied field (Figs 14-16 for any field).", _grid(2, 2, None, 0.08, 0.14),
              _amplitude_panels(study_traces, ["operating_speed"]), 640),
        _campbell(),
    ]


def _measurement_views() -> list[dict[str, Any]]:
    """A recording's figures (app/measurements/view.py builds their sources): the orbits measured vs the
    model per sensor, side by side in sensor order along the screen and to one scale; stroke and angle
    against speed; the spectra of a segment."""
    def each(name: str, source: str, case: str, y: list[str], dash: str, width: float, x: list[str] | None = None):
        return _trace(name, source, y, _style(PALETTE[0], dash, width), case, x, members="each", palette=PALETTE)

    orbit_traces = [each("measured, {member}", "orbits", "measured", ["y_mm"], "solid", 1.8, ["x_mm"]),
                    each("model, {member}", "orbits", "with_impact", ["y_mm"], "dash", 1.2, ["x_mm"]),
                    each("model w/o impact, {member}", "orbits", "without_impact", ["y_mm"], "dot", 1.0, ["x_mm"])]
    orbits = _spec("orbits", None, "orbits measured and model", "Per sensor the orbit of harmonics 1-3 measured "
                   "(solid) and the model's at the same point with impact (dashed) and without (dotted), in "
                   "screen axes (x along the deck towards the discharge end, y normal to it), side by side "
                   "from the feed to the discharge end, all to one scale.", _grid(1, 1),
                   [_panel("", _axis("displacement", "x1", "x (screen, sensors side by side)", ""),
                           _axis("displacement", "y1", "y (screen)", ""), orbit_traces, equal_aspect=True)],
                   460, width=1100)
    degrees = {**_axis("angle", label="stroke angle", name=""), "unit": "°"}
    trend_traces = {key: [each("measured, {member}", "trend", "measured", [key], "solid", 1.6),
                          each("model, {member}", "trend", "with_impact", [key], "dash", 1.1)]
                    for key in ("stroke_mm", "angle_deg")}
    trend = _spec("orbit_trend", None, "stroke and angle against speed", "Each steady segment's stroke and "
                  "stroke angle (from the screen's +x toward +y) per sensor, measured and the model with impact.",
                  _grid(1, 2, None, 0.1),
                  [_panel("stroke", _axis("frequency"), _axis("displacement", "x1", "stroke", ""), trend_traces["stroke_mm"]),
                   _panel("angle", _axis("frequency"), degrees, trend_traces["angle_deg"])], 420)
    spectra = _spec("recording_spectra", None, "spectra of a segment", "RMS amplitude spectrum (Welch) of every "
                    "channel of one steady segment, in the channel's unit.", _grid(1, 1),
                    [_panel("", _axis("frequency"), {**_axis("spectrum", label="RMS amplitude", name=""),
                                                     "unit": "channel unit"},
                            [_trace("{member}", "spectra", ["rms"], _style(PALETTE[0], "solid", 1.0),
                                    members="each", palette=PALETTE)], log_y=True, markers=["operating_speed"])],
                    420, width=900)
    return [orbits, trend, spectra]


def figure_specs() -> list[dict[str, Any]]:
    """Every figure definition, JSON-ready: Figs 9-16 of the paper, then the dashboard's views."""
    paper = [_fig9(),
             _time_figure("fig10", 10, "main frame displacement", "Main frame x₁, y₁ from rest without and "
                          "with impact, and the steady state.", ("x1", "y1")),
             _time_figure("fig11", 11, "floating frame displacement (relative)", "Floating frame x₂, y₂ "
                          "relative to the main frame, from rest without and with impact, and the steady state.",
                          ("x2", "y2")),
             _fig12(),
             _time_figure("fig13", 13, "overall rotation angle φ", "Rotation φ of the whole machine from rest "
                          "without and with impact, and the steady state.", ("phi",))]
    paper += [_study_figure(*args) for args in PAPER_STUDY_FIGURES]
    return paper + _dashboard_views() + _measurement_views()


def figure_spec(spec_id: str) -> dict[str, Any]:
    """The spec with this id (KeyError naming the known ids otherwise)."""
    for spec in figure_specs():
        if spec["id"] == spec_id:
            return spec
    raise KeyError(f"no figure {spec_id!r}; known: {', '.join(s['id'] for s in figure_specs())}")
