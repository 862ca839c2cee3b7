"""The design report's figures as inline SVG: Plotly's own drawing through kaleido, else a line-plot writer.

Every figure is `figure_dict(spec, sources, units)` of app/figures/build.py (the definitions of
app/figures/specs.py, the dashboard's builder). With a Chromium, kaleido renders those Plotly figures
to SVG in one session: exactly the dashboard's drawing. kaleido needs a Chromium for SVG too, so
without one (or when it does not start) `plain_svg` writes the same {data, layout} itself — lines,
labelled points, the marker lines and bands, panel titles, axes with their titles and ticks, a
legend — so that the HTML report never needs a browser or a script to be read.
"""

from __future__ import annotations

import logging
import math
import tempfile
from dataclasses import dataclass
from html import escape
from pathlib import Path
from typing import Any

from ..figures.export import RENDER_TIMEOUT_S, chromium_problem

log = logging.getLogger("flipflow")
WRITER = "flipflow's SVG line-plot writer"
DASH = {"solid": "", "dash": "6,4", "dot": "2,3", "dashdot": "6,3,2,3"}
FONT = "font-family=\"Helvetica, Arial, sans-serif\""


@dataclass(frozen=True)
class Drawn:
    """The figures' SVG texts and how they were drawn ("kaleido" or WRITER, with the reason)."""

    svgs: list[str]
    how: str
    reason: str


def kaleido_svgs(figures: list[tuple[dict[str, Any], int, int]], chromium: Path) -> list[str]:
    """Each (figure dict, width, height) as SVG rendered by kaleido in one Chromium session."""
    import kaleido  # imported here: only this path starts a browser

    with tempfile.TemporaryDirectory() as tmp:
        paths = [Path(tmp) / f"figure{i}.svg" for i in range(len(figures))]
        jobs = [{"fig": fig, "path": path, "opts": {"format": "svg", "width": w, "height": h}}
                for (fig, w, h), path in zip(figures, paths)]
        kaleido.write_fig_from_object_sync(jobs, kopts={"path": str(chromium), "mathjax": False,
                                                        "timeout": RENDER_TIMEOUT_S})
        return [p.read_text(encoding="utf-8") for p in paths]


def draw_svgs(figures: list[tuple[dict[str, Any], int, int]], chromium: Path | None) -> Drawn:
    """kaleido's SVG when `chromium` renders, else the plain writer's (the reason says why)."""
    reason = "no Chromium given" if chromium is None else chromium_problem(chromium)
    if not reason:
        try:
            return Drawn(kaleido_svgs(figures, chromium), "kaleido", "")
        except Exception as exc:  # the browser did not start, crashed or timed out: the report still gets figures
            log.warning("kaleido did not render the design report's figures: %s", exc)
            reason = f"Chromium at {chromium} did not render ({exc.args[0] if exc.args else type(exc).__name__})"
    return Drawn([plain_svg(fig, w, h) for fig, w, h in figures], WRITER, reason)


# --------------------------------------------------------------------------- the plain writer

def nice_ticks(lo: float, hi: float, n: int = 7) -> list[float]:
    """About n round tick values covering [lo, hi]."""
    if not hi > lo:
        return [lo]
    raw = (hi - lo) / n
    mag = 10 ** math.floor(math.log10(raw))
    step = next(m * mag for m in (1, 2, 2.5, 5, 10) if m * mag >= raw)
    first = math.ceil(lo / step - 1e-9) * step
    return [round(first + k * step, 12) for k in range(int((hi - first) / step + 1e-9) + 1)]


def tick_text(v: float) -> str:
    return f"{v:.4g}" if abs(v) >= 1e-12 else "0"


class Axis:
    """One axis: its domain in pixels, its data range (log: in decades), value -> pixel."""

    def __init__(self, spec: dict[str, Any], values: list[float], p0: float, p1: float):
        self.log = spec.get("type") == "log"
        self.p0, self.p1, self.title = p0, p1, (spec.get("title") or {}).get("text", "")
        vals = [math.log10(v) for v in values if v > 0] if self.log else values
        lo, hi = (min(vals), max(vals)) if vals else (0.0, 1.0)
        if spec.get("range"):
            lo, hi = spec["range"]
        elif spec.get("rangemode") == "tozero":
            lo, hi = min(lo, 0.0), max(hi, 0.0)
        if hi <= lo:
            lo, hi = lo - 0.5 - abs(lo) * 0.05, hi + 0.5 + abs(hi) * 0.05
        elif not self.log and not spec.get("range"):
            pad = 0.04 * (hi - lo)
            lo, hi = lo - pad, hi + pad
        self.lo, self.hi = lo, hi

    def px(self, v: float) -> float | None:
        if self.log:
            if v <= 0:
                return None
            v = math.log10(v)
        return self.p0 + (v - self.lo) / (self.hi - self.lo) * (self.p1 - self.p0)

    def ticks(self) -> list[tuple[float, str]]:
        if self.log:
            return [(10.0 ** k, f"1e{k}") for k in range(math.ceil(self.lo), math.floor(self.hi) + 1)]
        return [(t, tick_text(t)) for t in nice_ticks(self.lo, self.hi)]


def _axes_of(layout: dict[str, Any]) -> list[str]:
    return sorted((k[5:] for k in layout if k.startswith("xaxis")), key=lambda a: int(a or 1))


def _panel_axes(fig: dict[str, Any], a: str, box: tuple[float, float, float, float]) -> tuple[Axis, Axis]:
    """The x and y axes of panel `a` ("" for the first), scaled to its data and the figure's box."""
    layout = fig["layout"]
    xs, ys = layout[f"xaxis{a}"], layout[f"yaxis{a}"]
    mine = [t for t in fig["data"] if t.get("xaxis") == f"x{a}"]
    xv = [v for t in mine for v in t["x"] if v is not None]
    yv = [v for t in mine for v in t["y"] if v is not None]
    for s in layout.get("shapes", []):
        if s.get("xref") == f"x{a}":
            xv += [s["x0"], s["x1"]]
        if s.get("yref") == f"y{a}":
            yv += [s["y0"], s["y1"]]
    left, top, width, height = box
    xd, yd = xs.get("domain", [0, 1]), ys.get("domain", [0, 1])
    x_axis = Axis(xs, xv, left + xd[0] * width, left + xd[1] * width)
    y_axis = Axis(ys, yv, top + (1 - yd[0]) * height, top + (1 - yd[1]) * height)
    return x_axis, y_axis


def _line(points: list[tuple[float, float]], line: dict[str, Any]) -> str:
    dash = DASH.get(line.get("dash", "solid"), "")
    pts = " ".join(f"{x:.1f},{y:.1f}" for x, y in points)
    return (f'<polyline fill="none" stroke="{escape(line.get("color", "#000"))}" stroke-width="{line.get("width", 1.4)}"'
            + (f' stroke-dasharray="{dash}"' if dash else "") + f' points="{pts}"/>')


def _trace_svg(t: dict[str, Any], x: Axis, y: Axis) -> list[str]:
    pts = [(x.px(a), y.px(b)) for a, b in zip(t["x"], t["y"]) if a is not None and b is not None]
    pts = [(a, b) for a, b in pts if a is not None and b is not None]
    if "markers" not in t.get("mode", "lines"):
        return [_line(pts, t.get("line", {}))] if len(pts) > 1 else []
    colors = (t.get("marker") or {}).get("color") or []
    texts = t.get("text") or []
    out = []
    for i, (a, b) in enumerate(pts):
        color = escape(colors[i] if isinstance(colors, list) and i < len(colors) else "#424242")
        out.append(f'<circle cx="{a:.1f}" cy="{b:.1f}" r="3.5" fill="none" stroke="{color}" stroke-width="1.5"/>')
        if i < len(texts):
            out.append(f'<text x="{a - 4:.1f}" y="{b - 5:.1f}" font-size="9" text-anchor="end" fill="{color}">'
                       f'{escape(str(texts[i]))}</text>')
    return out


def _ref(ref: str, v: float, axes: dict[str, tuple[Axis, Axis]], which: int) -> float | None:
    """A shape's or annotation's coordinate: data of an axis, or a fraction of its domain."""
    name, _, domain = ref.partition(" ")
    axis = axes.get(name[1:])[which] if name[1:] in axes else None
    if axis is None:
        return None
    if domain:
        return axis.p0 + v * (axis.p1 - axis.p0)
    return axis.px(v)


def _shape_svg(s: dict[str, Any], axes: dict[str, tuple[Axis, Axis]]) -> str:
    x0, x1 = _ref(s["xref"], s["x0"], axes, 0), _ref(s["xref"], s["x1"], axes, 0)
    y0, y1 = _ref(s["yref"], s["y0"], axes, 1), _ref(s["yref"], s["y1"], axes, 1)
    if None in (x0, x1, y0, y1):
        return ""
    if s["type"] == "rect":
        return (f'<rect x="{min(x0, x1):.1f}" y="{min(y0, y1):.1f}" width="{abs(x1 - x0):.1f}" '
                f'height="{abs(y1 - y0):.1f}" fill="{escape(s.get("fillcolor", "none"))}"/>')
    return _line([(x0, y0), (x1, y1)], s.get("line", {}))


def _note_svg(n: dict[str, Any], axes: dict[str, tuple[Axis, Axis]]) -> str:
    x, y = _ref(n["xref"], n["x"], axes, 0), _ref(n["yref"], n["y"], axes, 1)
    if x is None or y is None:
        return ""
    x += n.get("xshift", 0)
    anchor = {"left": "start", "right": "end"}.get(n.get("xanchor", "center"), "middle")
    dy = -3 if n.get("yanchor", "bottom") == "bottom" else 11
    color = escape((n.get("font") or {}).get("color", "#222"))
    size = (n.get("font") or {}).get("size", 10)
    return (f'<text x="{x:.1f}" y="{y + dy:.1f}" font-size="{size}" text-anchor="{anchor}" fill="{color}">'
            f'{escape(str(n["text"]))}</text>')


def _axis_svg(x: Axis, y: Axis) -> list[str]:
    out = [f'<rect x="{x.p0:.1f}" y="{y.p1:.1f}" width="{x.p1 - x.p0:.1f}" height="{y.p0 - y.p1:.1f}" '
           'fill="none" stroke="#9e9e9e"/>']
    for v, text in x.ticks():
        p = x.px(v)
        out.append(f'<line x1="{p:.1f}" x2="{p:.1f}" y1="{y.p1:.1f}" y2="{y.p0:.1f}" stroke="#e6e6e6"/>')
        out.append(f'<text x="{p:.1f}" y="{y.p0 + 12:.1f}" font-size="9" text-anchor="middle">{escape(text)}</text>')
    for v, text in y.ticks():
        p = y.px(v)
        out.append(f'<line x1="{x.p0:.1f}" x2="{x.p1:.1f}" y1="{p:.1f}" y2="{p:.1f}" stroke="#e6e6e6"/>')
        out.append(f'<text x="{x.p0 - 4:.1f}" y="{p + 3:.1f}" font-size="9" text-anchor="end">{escape(text)}</text>')
    mid_y = (y.p0 + y.p1) / 2
    out.append(f'<text x="{(x.p0 + x.p1) / 2:.1f}" y="{y.p0 + 26:.1f}" font-size="10" text-anchor="middle">'
               f'{escape(x.title)}</text>')
    out.append(f'<text x="{x.p0 - 40:.1f}" y="{mid_y:.1f}" font-size="10" text-anchor="middle" '
               f'transform="rotate(-90 {x.p0 - 40:.1f} {mid_y:.1f})">{escape(y.title)}</text>')
    return out


def _legend_entries(data: list[dict[str, Any]], width: int) -> list[tuple[float, int, dict[str, Any]]]:
    """(x, row, trace) of each legend entry: the line traces shown in the legend, wrapped to the width."""
    out, x, row = [], 10.0, 0
    for t in data:
        if not t.get("showlegend", True) or "markers" in t.get("mode", ""):
            continue
        step = 36 + 5.6 * len(str(t.get("name", "")))
        if x + step > width - 10 and x > 10:
            x, row = 10.0, row + 1
        out.append((x, row, t))
        x += step
    return out


def _legend_svg(entries: list[tuple[float, int, dict[str, Any]]], height: int) -> list[str]:
    rows = 1 + max((r for _, r, _ in entries), default=0)
    out = []
    for x, row, t in entries:
        y = height - 6 - 13 * (rows - 1 - row)
        out.append(_line([(x, y - 3), (x + 22, y - 3)], t.get("line", {})))
        out.append(f'<text x="{x + 26:.1f}" y="{y:.1f}" font-size="10">{escape(str(t.get("name", "")))}</text>')
    return out


def plain_svg(fig: dict[str, Any], width: int, height: int) -> str:
    """One Plotly {data, layout} of app/figures/build.py as a static SVG (line plots and labelled points)."""
    layout = fig["layout"]
    legend = _legend_entries(fig["data"], width)
    legend_rows = 1 + max((r for _, r, _ in legend), default=0)
    margin = layout.get("margin", {})
    box = (margin.get("l", 64) + 10.0, margin.get("t", 28) + 6.0,
           width - margin.get("l", 64) - margin.get("r", 16) - 14.0,
           height - margin.get("t", 28) - 50.0 - 13 * legend_rows)
    axes = {a: _panel_axes(fig, a, box) for a in _axes_of(layout)}
    body: list[str] = [f'<rect width="{width}" height="{height}" fill="#fff"/>']
    for s in layout.get("shapes", []):
        if s.get("type") == "rect":
            body.append(_shape_svg(s, axes))
    for x, y in axes.values():
        body += _axis_svg(x, y)
    for s in layout.get("shapes", []):
        if s.get("type") != "rect":
            body.append(_shape_svg(s, axes))
    for t in fig["data"]:
        a = t.get("xaxis", "x")[1:]
        if a in axes:
            body += _trace_svg(t, *axes[a])
    body += [_note_svg(n, axes) for n in layout.get("annotations", [])]
    title = (layout.get("title") or {}).get("text")
    if title:
        body.append(f'<text x="10" y="18" font-size="13">{escape(title)}</text>')
    body += _legend_svg(legend, height)
    return (f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" viewBox="0 0 {width} {height}" '
            f'{FONT} role="img">' + "".join(body) + "</svg>")
