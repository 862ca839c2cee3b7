"""One definition per figure: the paper's Figs 9-16 and the dashboard's views of the same data.

Each figure is a declarative, JSON-ready spec (`figure_specs()`, served by GET /api/figures and
in GET /api/schema under "figures"). Two interpreters draw a spec: `figure_dict`/`build_figure`
here (PNG export, notebooks) and `buildFigure` in static/js/figures.js (report page, dashboard).
They produce the same Plotly {data, layout}; tests/test_figures.py runs both on the same input.

Spec format (every key always present):

    {"id": "fig10", "paper_figure": 10 | None, "title": str, "caption": str,
     "sources": ["transient", "steady"],           # the data the figure reads
     "study": None | {"name", "field", "label", "unit"},   # Figs 14-16: which paper study
     "grid": {"rows", "columns", "column_widths": [..] | None, "horizontal_gap", "vertical_gap"},
     "size": {"width", "height"},                  # px, for the page and the PNG
     "layout", "axis", "title_margin_top", "marker_styles",   # the drawing constants both builders read,
     "marker_labels": {"gap", "rows", "background"},        # so the browser copies none of them
     "panels": [{"title": str,
                 "x": {"quantity": "time" | "frequency" | "displacement", "dof": None | "x1", "label": str,
                       "name": str, "rpm_name": None | str},   # the axis title: "<name> <label> [unit]",
                 "y": {"quantity": "displacement" | "amplitude" | "force" | "moment", ...},  # in rpm "<rpm_name> [rpm]"
                 "log_y": bool, "equal_aspect": bool,
                 "markers": [] | ["natural_frequencies", "operating_speed"],
                 "traces": [TRACE, ...]}, ...]}
    TRACE = {"name": str,            # "{member}" is replaced by "m = 5000 kg" for study members
             "source": "impact" | "steady" | "transient" | "sweep" | "study",
             "members": None | "each" | "baseline",   # study traces: one per member / the baseline
             "case": None | "with_impact" | "without_impact",
             "x": None | [series keys],  # None: the source's abscissa (t_s or f_hz); else their sum
             "y": [series keys],         # summed: ["x1_mm", "x2_mm"] is the floating frame x1 + x2
             "style": {"color", "dash", "width"}, "palette": None | [colors],
             "compare_style": {"color", "dash", "width"}}   # the style of case A (options.compare)

Sources carry the API's JSON shapes and units (mm, rad, N, N·m, s, Hz):
  impact    = {"t_s", "Fx_N", "Fy_N", "M1_N_m"}                 (POST /api/solve "period")
  steady    = {"t_s", "with_impact": {"x1_mm", ..., "phi_rad"}, "without_impact": {...}}
  transient = the same shape (POST /api/time transient lines, concatenated)
  sweep     = {"f_hz", "with_impact", "without_impact", "natural_frequencies_hz", "operating_frequency_hz"}
  study     = {"members": [{"value", "sweep": <sweep>}], "baseline": None | {"value", "sweep"},
               "label"?, "unit"?, "operating_frequency_hz"?}
A series is a list sharing the source's abscissa, or {"x": [...], "y": [...]} with its own
(the report's min/max envelopes of the transients). A trace whose data is missing is left out.
"""

from __future__ import annotations

import re
from typing import Any

import plotly.graph_objects as go

DOFS = ("x1", "y1", "x2", "y2", "phi")
LINEAR_DOFS = DOFS[:4]
DOF_SYMBOL = {"x1": "x₁", "y1": "y₁", "x2": "x₂", "y2": "y₂", "phi": "φ"}
SERIES_KEY = {dof: ("phi_rad" if dof == "phi" else f"{dof}_mm") for dof in DOFS}

COLORS = {"with": "#c62828", "without": "#1565c0", "compare_with": "#424242", "compare_without": "#9e9e9e",
          "baseline": "#000000", "operating": "#2e7d32", "natural": "#8d6e63",
          "Fx": "#1565c0", "Fy": "#ef6c00", "M1": "#2e7d32"}
PALETTE = ["#1565c0", "#c62828", "#2e7d32", "#6a1b9a", "#ef6c00", "#00838f", "#ad1457", "#4e342e"]
DEFAULT_UNITS = {"len": "mm", "freq": "Hz", "amp": "0pk", "time": "s"}
# Plotly layout and axis fragments every figure starts from (both builders copy them from the spec)
BASE_LAYOUT = {"font": {"size": 11}, "paper_bgcolor": "#fff", "plot_bgcolor": "#fff", "hovermode": "closest",
               "margin": {"t": 28, "l": 64, "r": 16, "b": 84},
               "legend": {"orientation": "h", "x": 0, "y": 0, "yref": "container", "yanchor": "bottom"}}
MARKER_LABEL_GAP = 0.04  # labels of markers closer than this fraction of the frequency span are staggered
MARKER_LABEL_ROWS = 2  # above the panel's top edge, and just below it (inside, on a light background)
MARKER_LABEL_BACKGROUND = "rgba(255,255,255,0.8)"
TITLE_MARGIN_TOP = 60  # px above the panels when the figure carries its title (PNG export)
BASE_AXIS = {"automargin": True, "gridcolor": "#e6e6e6", "zerolinecolor": "#bdbdbd", "linecolor": "#9e9e9e",
             "mirror": True, "ticks": "outside", "ticklen": 3}
MARKER_STYLES = {"natural_frequencies": {"color": COLORS["natural"], "width": 1, "dash": "dot"},
                 "operating_speed": {"color": COLORS["operating"], "width": 1.5, "dash": "solid"}}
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
           compare: dict[str, Any] | None = None) -> dict[str, Any]:
    grey = COLORS["compare_without"] if case == "without_impact" else COLORS["compare_with"]
    return {"name": name, "source": source, "members": members, "case": case, "x": x, "y": y,
            "style": style, "palette": palette, "compare_style": compare or _style(grey, "dot", 1.1)}


def _axis(quantity: str, dof: str | None = None, label: str | None = None) -> dict[str, Any]:
    default = {"time": "t", "frequency": "f"}.get(quantity, DOF_SYMBOL.get(dof or "", ""))
    name = "rotation" if dof == "phi" and quantity == "displacement" else quantity
    return {"quantity": quantity, "dof": dof, "label": label or default, "name": name,
            "rpm_name": "speed n" if quantity == "frequency" else None}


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
            "layout": BASE_LAYOUT, "title_margin_top": TITLE_MARGIN_TOP, "axis": BASE_AXIS,
            "marker_styles": MARKER_STYLES,
            "marker_labels": {"gap": MARKER_LABEL_GAP, "rows": MARKER_LABEL_ROWS, "background": MARKER_LABEL_BACKGROUND}}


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
    panels = [_panel(title, _axis("time"), _axis(q, label=label),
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


def _dashboard_views() -> list[dict[str, Any]]:
    """The dashboard's views of the same figures: all five DOFs stacked, the sweep and any study."""
    def stacked(source: str) -> list[dict]:
        return [_panel("", _axis("time"), _axis("displacement", dof), _case_traces(source, dof, ""))
                for dof in DOFS]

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
    ]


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
    return paper + _dashboard_views()


def figure_spec(spec_id: str) -> dict[str, Any]:
    """The spec with this id (KeyError naming the known ids otherwise)."""
    for spec in figure_specs():
        if spec["id"] == spec_id:
            return spec
    raise KeyError(f"no figure {spec_id!r}; known: {', '.join(s['id'] for s in figure_specs())}")


# --------------------------------------------------------------------------- the Python builder
# static/js/figures.js implements the same steps in the same order (tests/test_figures.py compares them).

ABSCISSA = {"time": "t_s", "frequency": "f_hz"}


def unit_of(axis: dict[str, Any], units: dict[str, str]) -> tuple[float, str]:
    """(factor from the API's unit, display unit) of an axis under the unit choices."""
    q, dof = axis["quantity"], axis["dof"]
    if q == "time":
        return (1000.0, "ms") if units["time"] == "ms" else (1.0, "s")
    if q == "frequency":
        return (60.0, "rpm") if units["freq"] == "rpm" else (1.0, "Hz")
    if q in ("force", "moment"):
        return 1e-3, "kN" if q == "force" else "kN·m"
    factor, unit = (1.0, "rad") if dof == "phi" else ((1000.0, "µm") if units["len"] == "um" else (1.0, "mm"))
    if q == "amplitude" and units["amp"] == "pp":
        factor *= 2
    return factor, unit


def axis_title(axis: dict[str, Any], units: dict[str, str]) -> str:
    """The quantity, its symbol and the unit in brackets: "frequency f [Hz]", "speed n [rpm]",
    "x₁ amplitude 0-pk [mm]"."""
    _, unit = unit_of(axis, units)
    if axis["quantity"] == "amplitude":
        return f"{axis['label']} amplitude {'p-p' if units['amp'] == 'pp' else '0-pk'} [{unit}]"
    if unit == "rpm":
        return f"{axis['rpm_name']} [{unit}]"
    return f"{axis['name']} {axis['label']} [{unit}]"


def format_value(v: float) -> str:
    """6 significant digits, printed as JavaScript's String(Number(v.toPrecision(6))) prints them."""
    x = float(f"{v:.6g}")
    if x == int(x) and abs(x) < 1e21:
        return str(int(x))
    return re.sub(r"e([+-])0*(\d)", lambda m: f"e{'-' if m.group(1) == '-' else '+'}{m.group(2)}", repr(x))


def member_label(spec: dict[str, Any], source: dict[str, Any], value: float) -> str:
    study = spec["study"] or {}
    label = source.get("label", study.get("label", "value"))
    unit = source.get("unit", study.get("unit", ""))
    return f"{label} = {format_value(value)}{' ' + unit if unit else ''}"


def _frames(source: dict[str, Any] | None, trace: dict[str, Any]) -> list[tuple[dict[str, Any], float | None]]:
    """(object holding the series, study member value) for each line the trace draws."""
    if not source:
        return []
    if trace["members"] == "each":
        return [(m["sweep"], m["value"]) for m in source.get("members") or [] if m.get("sweep")]
    if trace["members"] == "baseline":
        base = source.get("baseline")
        return [(base["sweep"], base["value"])] if base and base.get("sweep") else []
    return [(source, None)]


def _series(frame: dict[str, Any], case: str | None, key: str) -> Any:
    holder = frame.get(case) if case else frame
    return holder.get(key) if holder else None


def _summed(parts: list[list[float]]) -> list[float]:
    out = list(parts[0])
    for part in parts[1:]:
        out = [a + b for a, b in zip(out, part)]
    return out


def _xy(frame: dict[str, Any], trace: dict[str, Any], abscissa: str | None) -> tuple[list, list] | None:
    ys = [_series(frame, trace["case"], k) for k in trace["y"]]
    if any(y is None for y in ys):
        return None
    if trace["x"]:
        xs = [_series(frame, trace["case"], k) for k in trace["x"]]
        return None if any(x is None for x in xs) else (_summed(xs), _summed(ys))
    if isinstance(ys[0], dict):
        return list(ys[0]["x"]), list(ys[0]["y"])
    x = frame.get(abscissa) if abscissa else None
    return None if x is None else (list(x), _summed(ys))


def _scaled(values: list[float], factor: float) -> list[float]:
    return list(values) if factor == 1 else [v * factor for v in values]


def panel_domains(grid: dict[str, Any], index: int) -> tuple[list[float], list[float]]:
    """(x domain, y domain) of panel `index` (row-major) in the figure's grid."""
    rows, cols = grid["rows"], grid["columns"]
    row, col = index // cols, index % cols
    widths = grid["column_widths"] or [1] * cols
    total = sum(widths)
    usable_w = 1 - grid["horizontal_gap"] * (cols - 1)
    x0 = sum(widths[:col]) / total * usable_w + col * grid["horizontal_gap"]
    height = (1 - grid["vertical_gap"] * (rows - 1)) / rows
    y1 = 1 - row * (height + grid["vertical_gap"])
    return [_unit_interval(x0), _unit_interval(x0 + widths[col] / total * usable_w)], \
        [_unit_interval(y1 - height), _unit_interval(y1)]


def _unit_interval(v: float) -> float:
    """Rounded to 1e-6 and clipped to [0, 1] (Plotly refuses -5e-17)."""
    return min(1.0, max(0.0, round(v, 6)))


def _line_style(trace: dict[str, Any], member: int, compare: bool) -> dict[str, Any]:
    if compare:
        return dict(trace["compare_style"])
    if trace["palette"]:
        return {**trace["style"], "color": trace["palette"][member % len(trace["palette"])]}
    return dict(trace["style"])


def _trace_dicts(spec: dict[str, Any], p_index: int, panel: dict[str, Any], sources: dict[str, Any],
                 units: dict[str, str], compare: bool) -> list[dict[str, Any]]:
    """The Plotly traces of one panel (case A's when `compare`: named "A · ...", uid "A-...")."""
    fx, _ = unit_of(panel["x"], units)
    fy, _ = unit_of(panel["y"], units)
    a = "" if p_index == 0 else str(p_index + 1)
    meta_x, meta_y = axis_title(panel["x"], units), axis_title(panel["y"], units)
    out = []
    for t_index, trace in enumerate(panel["traces"]):
        source = sources.get(trace["source"])
        for k, (frame, value) in enumerate(_frames(source, trace)):
            xy = _xy(frame, trace, ABSCISSA.get(panel["x"]["quantity"]))
            if xy is None:
                continue
            name = trace["name"] if value is None else trace["name"].replace("{member}", member_label(spec, source, value))
            uid = f"{spec['id']}-{p_index}-{t_index}" + (f"-{k}" if trace["members"] == "each" else "")
            if compare:
                name, uid = "A · " + name, "A-" + uid
            out.append({"type": "scatter", "mode": "lines", "x": _scaled(xy[0], fx), "y": _scaled(xy[1], fy),
                        "name": name, "legendgroup": name, "line": _line_style(trace, k, compare),
                        "xaxis": f"x{a}", "yaxis": f"y{a}", "uid": uid,
                        "meta": {"x": meta_x, "y": meta_y, "series": name}, "hovertemplate": "%{y:.5g}"})
    return out


def _markers(spec, p_index, panel, sources, units, x_range=None) -> tuple[list[dict], list[dict]]:
    """Vertical lines (shapes) and their labels (annotations) at the natural frequencies / operating speed."""
    if not panel["markers"] or not panel["traces"]:
        return [], []
    source = sources.get(panel["traces"][0]["source"]) or {}
    fx, _ = unit_of(panel["x"], units)
    a = "" if p_index == 0 else str(p_index + 1)
    lines = []
    if "natural_frequencies" in panel["markers"]:
        lines += [("natural_frequencies", f, f"f{k + 1}") for k, f in enumerate(source.get("natural_frequencies_hz") or [])]
    if "operating_speed" in panel["markers"] and source.get("operating_frequency_hz") is not None:
        lines.append(("operating_speed", source["operating_frequency_hz"], "n"))
    lines.sort(key=lambda line: line[1])
    levels = _label_levels([f for _, f, _ in lines], _marker_span(source, lines, x_range))
    shapes, notes = [], []
    for (kind, f_hz, text), level in zip(lines, levels):
        style = spec["marker_styles"][kind]
        x = f_hz * fx
        shapes.append({"type": "line", "xref": f"x{a}", "yref": f"y{a} domain", "x0": x, "x1": x, "y0": 0, "y1": 1,
                       "line": dict(style)})
        notes.append({"text": text, "xref": f"x{a}", "yref": f"y{a} domain", "x": x, "y": 1,
                      "yanchor": "top" if level else "bottom", "bgcolor": MARKER_LABEL_BACKGROUND,
                      "showarrow": False, "font": {"size": 9, "color": style["color"]}})
    return shapes, notes


def _marker_span(source: dict[str, Any], lines: list[tuple[str, float, str]], x_range: list[float] | None) -> float:
    """The frequency span [Hz] the panel shows: the requested range, else the source's f_hz, else the markers'."""
    if x_range:
        return x_range[1] - x_range[0]
    f = source.get("f_hz") or [f for _, f, _ in lines]
    return max(f) - min(f) if len(f) > 1 else 1.0


def _label_levels(freqs: list[float], span: float) -> list[int]:
    """Per sorted marker, the row of its label: the first row whose last label is at least
    MARKER_LABEL_GAP of the span away (labels closer than that would overlap); rows beyond the last alternate."""
    last: list[float] = []
    out = []
    for i, f in enumerate(freqs):
        level = next((k for k, g in enumerate(last) if abs(f - g) >= MARKER_LABEL_GAP * span), None)
        if level is None:
            level = len(last) if len(last) < MARKER_LABEL_ROWS else i % MARKER_LABEL_ROWS
        if level == len(last):
            last.append(f)
        else:
            last[level] = f
        out.append(level)
    return out


def figure_dict(spec: dict[str, Any] | str, sources: dict[str, Any], units: dict[str, str] | None = None,
                compare: dict[str, Any] | None = None, title: bool = True, x_range: list[float] | None = None,
                revision: Any = None) -> dict[str, Any]:
    """Plotly {data, layout} of a spec (or its id) from API-shaped `sources`; `compare`: case A's sources,
    drawn first in the compare style; `x_range` in the abscissa's API unit (s or Hz)."""
    spec = figure_spec(spec) if isinstance(spec, str) else spec
    units = {**DEFAULT_UNITS, **(units or {})}
    layout: dict[str, Any] = {**spec["layout"], "height": spec["size"]["height"], "annotations": [], "shapes": []}
    layout["margin"] = dict(spec["layout"]["margin"])
    if title:
        number = f"Fig. {spec['paper_figure']} — " if spec["paper_figure"] else ""
        layout["title"] = {"text": number + spec["title"], "x": 0.01, "xanchor": "left"}
        layout["margin"]["t"] = spec["title_margin_top"]
    if revision is not None:
        layout["uirevision"] = revision
    data: list[dict[str, Any]] = []
    for i, panel in enumerate(spec["panels"]):
        if compare:
            data += _trace_dicts(spec, i, panel, compare, units, True)
        data += _trace_dicts(spec, i, panel, sources, units, False)
        a = "" if i == 0 else str(i + 1)
        x_dom, y_dom = panel_domains(spec["grid"], i)
        x_axis = {**spec["axis"], "domain": x_dom, "anchor": f"y{a}", "title": {"text": axis_title(panel["x"], units)}}
        y_axis = {**spec["axis"], "domain": y_dom, "anchor": f"x{a}", "title": {"text": axis_title(panel["y"], units)}}
        if x_range and panel["x"]["quantity"] in ABSCISSA:
            fx, _ = unit_of(panel["x"], units)
            x_axis["range"] = [x_range[0] * fx, x_range[1] * fx]
        if panel["log_y"]:
            y_axis.update(type="log", exponentformat="power", dtick=1)
        if panel["equal_aspect"]:
            y_axis.update(scaleanchor=f"x{a}", scaleratio=1)
        layout[f"xaxis{a}"], layout[f"yaxis{a}"] = x_axis, y_axis
        if panel["title"]:
            layout["annotations"].append({"text": panel["title"], "xref": f"x{a} domain", "yref": f"y{a} domain",
                                          "x": 0.5, "y": 1, "xanchor": "center", "yanchor": "bottom",
                                          "showarrow": False, "font": {"size": 11}})
        shapes, notes = _markers(spec, i, panel, sources, units, x_range)
        layout["shapes"] += shapes
        layout["annotations"] += notes
    seen: set[str] = set()
    for trace in data:
        trace["showlegend"] = trace["name"] not in seen
        seen.add(trace["name"])
    return {"data": data, "layout": layout}


def build_figure(spec_id: str, data: dict[str, Any], units: dict[str, str] | None = None,
                 **options: Any) -> go.Figure:
    """The plotly Figure of one spec (PNG export, notebooks); options as for `figure_dict`."""
    fig = figure_dict(spec_id, data, units, **options)
    return go.Figure(data=fig["data"], layout=fig["layout"])
