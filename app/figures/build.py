"""The Python builder of the figure specs (app/figures/specs.py): Plotly {data, layout} and plotly Figures.

static/js/figures.js implements the same steps in the same order (tests/app/report/test_figures.py compares them).
"""

from __future__ import annotations

import re
from typing import Any

import plotly.graph_objects as go

from .specs import (DEFAULT_UNITS, MARKER_LABEL_BACKGROUND, MARKER_LABEL_GAP, MARKER_LABEL_ROWS, UNIT_CHOICES,
                    figure_spec)

ABSCISSA = {"time": "t_s", "frequency": "f_hz"}


def unit_of(axis: dict[str, Any], units: dict[str, str]) -> tuple[float, str]:
    """(factor from the API's unit, display unit) of an axis under the unit choices (the axis carries its
    conversions from core.presentation: `toggle`, `shown`, `amplitude_factor`)."""
    if axis.get("unit"):
        return 1.0, axis["unit"]
    factor, unit = axis["shown"][units[axis["toggle"]]] if axis["toggle"] else axis["shown"]
    if axis.get("amplitude_factor"):
        factor *= axis["amplitude_factor"][units["amp"]]
    return factor, unit


def axis_title(axis: dict[str, Any], units: dict[str, str]) -> str:
    """The quantity, its symbol and the unit in brackets: "frequency f [Hz]", "speed n [rpm]",
    "x₁ amplitude 0-pk [mm]"."""
    _, unit = unit_of(axis, units)
    if axis["quantity"] == "amplitude":
        return f"{axis['label']} amplitude {'p-p' if units['amp'] == 'pp' else '0-pk'} [{unit}]"
    if unit == "rpm":
        return f"{axis['rpm_name']} [{unit}]"
    return " ".join(part for part in (axis["name"], axis["label"]) if part) + f" [{unit}]"


def format_value(v: float) -> str:
    """6 significant digits, printed as JavaScript's String(Number(v.toPrecision(6))) prints them."""
    x = float(f"{v:.6g}")
    if x == int(x) and abs(x) < 1e21:
        return str(int(x))
    return re.sub(r"e([+-])0*(\d)", lambda m: f"e{'-' if m.group(1) == '-' else '+'}{m.group(2)}", repr(x))


def member_label(spec: dict[str, Any], source: dict[str, Any], value: float | str) -> str:
    """"label = value unit" of a study member; a member named by text (a sensor, a channel) is its name."""
    if isinstance(value, str):
        return value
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
    if trace["rows"]:
        rows = source.get(trace["rows"]) or []
        return [({key: [row[key] for row in rows] for key in rows[0]}, None)] if rows else []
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
            if trace["points"]:
                out[-1].update(_points(trace, frame, compare, meta_x))
    return out


def _points(trace: dict[str, Any], frame: dict[str, Any], compare: bool, meta_x: str) -> dict[str, Any]:
    """Labelled markers instead of a line, in the flagged colour where the frame's flag is set; a label the
    frame's `shown` field leaves out is only in the hover."""
    p = trace["points"]
    colors = [trace["compare_style"]["color"] if compare else p["colors"][1 if flag else 0] for flag in frame[p["flag"]]]
    labels = list(frame[p["text"]])
    shown = frame.get(p["shown"]) or [True] * len(labels)  # a source without the field: every label
    return {"mode": "markers+text", "text": [t if s else "" for t, s in zip(labels, shown)], "customdata": labels,
            "textposition": "top left", "textfont": {"size": 9},
            "marker": {"symbol": p["symbol"], "size": p["size"], "line": {"width": p["line_width"]}, "color": colors},
            "hovertemplate": f"%{{customdata}}<br>{meta_x}: %{{x:.5g}}<extra></extra>"}


def _markers(spec, p_index, panel, sources, units, x_range=None) -> tuple[list[dict], list[dict]]:
    """Shapes and their labels (annotations): the margin band, the vertical lines at the natural frequencies /
    operating speed, the horizontal lines at the natural frequencies."""
    if not panel["markers"] or not panel["traces"]:
        return [], []
    source = sources.get(panel["traces"][0]["source"]) or {}
    a = "" if p_index == 0 else str(p_index + 1)
    band = _margin_band(spec, panel, source, units, a)
    lines = _vertical_markers(spec, panel, source, units, a, x_range)
    levels = _frequency_levels(spec, panel, source, units, a)
    return band[0] + lines[0] + levels[0], band[1] + lines[1] + levels[1]


def _margin_band(spec, panel, source, units, a) -> tuple[list[dict], list[dict]]:
    """The shaded bands n·(1 ± margin) around the operating speed: the fail threshold's and, wider and
    lighter, the pass threshold's (`resonance_pass_margin`, where given); each labelled "±10 %" inside its
    top right (the wider one's label a line lower)."""
    f_hz, margin = source.get("operating_frequency_hz"), source.get("resonance_margin")
    if "margin_band" not in panel["markers"] or f_hz is None or margin is None:
        return [], []
    fx, _ = unit_of(panel["x"], units)
    style = spec["marker_styles"]["margin_band"]
    margins = [margin] + [m for m in [source.get("resonance_pass_margin")] if m is not None and m > margin]
    shapes, notes = [], []
    for row, m in enumerate(margins):
        x0, x1 = f_hz * (1 - m) * fx, f_hz * (1 + m) * fx
        shapes.append({"type": "rect", "xref": f"x{a}", "yref": f"y{a} domain", "x0": x0, "x1": x1, "y0": 0, "y1": 1,
                       "fillcolor": style["fill"], "line": {"width": 0}, "layer": "below"})
        notes.append({"text": f"±{format_value(100 * m)} %", "xref": f"x{a}", "yref": f"y{a} domain", "x": x1,
                      "y": 1 - spec["margin_label_step"] * row, "xanchor": "left", "yanchor": "top", "showarrow": False,
                      "font": {"size": 9, "color": style["color"]}})
    return shapes, notes


def _frequency_levels(spec, panel, source, units, a) -> tuple[list[dict], list[dict]]:
    """Horizontal lines at the natural frequencies, labelled "f1 (x₁)" at the right edge; labels of levels
    closer than MARKER_LABEL_GAP of the frequency range are moved left, row by row."""
    freqs = source.get("natural_frequencies_hz") or []
    if "natural_frequency_levels" not in panel["markers"] or not freqs:
        return [], []
    fy, _ = unit_of(panel["y"], units)
    style = spec["marker_styles"]["natural_frequency_levels"]
    dofs = source.get("dominant_dofs") or []
    span = source.get("frequency_range_hz") or [min(freqs), max(freqs)]
    shapes, notes = [], []
    for k, (f_hz, level) in enumerate(zip(freqs, _label_levels(freqs, span[1] - span[0]))):
        y = f_hz * fy
        text = f"f{k + 1}" + (f" ({spec['dof_symbols'][dofs[k]]})" if k < len(dofs) else "")
        shapes.append({"type": "line", "xref": f"x{a} domain", "yref": f"y{a}", "x0": 0, "x1": 1, "y0": y, "y1": y,
                       "line": dict(style)})
        notes.append({"text": text, "xref": f"x{a} domain", "yref": f"y{a}", "x": 1, "y": y, "xanchor": "right",
                      "yanchor": "bottom", "xshift": -spec["level_label_shift_px"] * level, "bgcolor": MARKER_LABEL_BACKGROUND,
                      "showarrow": False, "font": {"size": 9, "color": style["color"]}})
    return shapes, notes


def _vertical_markers(spec, panel, source, units, a, x_range) -> tuple[list[dict], list[dict]]:
    """Vertical lines at the natural frequencies / operating speed, their labels staggered in rows."""
    fx, _ = unit_of(panel["x"], units)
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
        for axis, spec_axis in ((x_axis, panel["x"]), (y_axis, panel["y"])):
            if spec_axis["rangemode"]:
                axis["rangemode"] = spec_axis["rangemode"]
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
                                          **spec["panel_title"]})
        shapes, notes = _markers(spec, i, panel, sources, units, x_range)
        layout["shapes"] += shapes
        layout["annotations"] += notes
    seen: set[str] = set()
    for trace in data:
        trace["showlegend"] = trace["name"] not in seen
        seen.add(trace["name"])
    return {"data": data, "layout": layout}


FIGURE_OPTIONS = ("compare", "title", "x_range", "revision")  # figure_dict's keyword options


def checked_units(units: dict[str, str] | None) -> dict[str, str]:
    """The unit choices, each key and value one of UNIT_CHOICES (ValueError naming the bad one)."""
    for key, value in (units or {}).items():
        if key not in UNIT_CHOICES:
            raise ValueError(f"units: unknown key {key!r}; one of {', '.join(UNIT_CHOICES)}")
        if value not in UNIT_CHOICES[key]:
            raise ValueError(f"units[{key!r}]: {value!r} is not one of {', '.join(UNIT_CHOICES[key])}")
    return {**DEFAULT_UNITS, **(units or {})}


def build_figure(spec_id: str, data: dict[str, Any], units: dict[str, str] | None = None,
                 **options: Any) -> go.Figure:
    """The plotly Figure of one spec (PNG export, notebooks); units as UNIT_CHOICES, options as for
    `figure_dict` (TypeError naming an unknown one)."""
    unknown = sorted(set(options) - set(FIGURE_OPTIONS))
    if unknown:
        raise TypeError(f"unknown figure option {unknown[0]!r}; one of {', '.join(FIGURE_OPTIONS)}")
    fig = figure_dict(spec_id, data, checked_units(units), **options)
    return go.Figure(data=fig["data"], layout=fig["layout"])
