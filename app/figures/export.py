"""Figures to files: PNG rendered by kaleido in a local Chromium, else one self-contained HTML page.

kaleido (v1) drives a Chromium through choreographer; it is pointed at an explicit executable (the
setting `chromium_path`, FLIPFLOW_CHROMIUM_PATH, Debian's /usr/bin/chromium by default) and renders
with the plotly.js bundled in the plotly package, MathJax off: nothing is fetched from a network.
Where that Chromium does not exist or does not start, the figures are written as one HTML page with
plotly.js inlined (opens offline in any browser) and the result says why.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import plotly.graph_objects as go
import plotly.io as pio
from choreographer.errors import BrowserClosedError, BrowserFailedError, ChromeNotFoundError

HTML_NAME = "figures.html"
RENDER_TIMEOUT_S = 120


@dataclass(frozen=True)
class ExportedFigure:
    """One figure to write: `stem` names the PNG file; width and height in px."""

    stem: str
    figure: go.Figure
    width: int
    height: int


@dataclass(frozen=True)
class ExportResult:
    paths: list[Path]
    format: str  # "png" | "html"
    reason: str  # why HTML was written instead of PNG ("" for PNG)


def chromium_problem(chromium: Path) -> str:
    """Why `chromium` cannot render ("" when it is an executable file)."""
    if not chromium.is_file():
        return f"no Chromium at {chromium}"
    if not os.access(chromium, os.X_OK):
        return f"{chromium} is not executable"
    return ""


def write_png(figures: list[ExportedFigure], out_dir: Path, chromium: Path) -> list[Path]:
    """Every figure as out_dir/<stem>.png, rendered by kaleido in one Chromium session."""
    paths = [out_dir / f"{f.stem}.png" for f in figures]
    jobs = [{"fig": f.figure, "path": path, "opts": {"format": "png", "width": f.width, "height": f.height}}
            for f, path in zip(figures, paths)]
    import kaleido  # here: the browser driver loads when a figure is written

    kaleido.write_fig_from_object_sync(jobs, kopts={"path": str(chromium), "mathjax": False,
                                                    "timeout": RENDER_TIMEOUT_S})
    return paths


def write_html(figures: list[ExportedFigure], out_dir: Path) -> Path:
    """All figures on one page, plotly.js inlined once (self-contained, no network)."""
    parts = [pio.to_html(f.figure, include_plotlyjs=(i == 0), full_html=False, default_width=f"{f.width}px",
                         default_height=f"{f.height}px", div_id=f.stem) for i, f in enumerate(figures)]
    page = ("<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>flipflow figures</title>"
            "</head><body>\n" + "\n".join(parts) + "\n</body></html>\n")
    path = out_dir / HTML_NAME
    path.write_text(page, encoding="utf-8")
    return path


def export_figures(figures: list[ExportedFigure], directory: str | Path, chromium: Path) -> ExportResult:
    """PNG files when `chromium` renders, else the HTML page (the result's `reason` says why)."""
    out_dir = Path(directory)
    out_dir.mkdir(parents=True, exist_ok=True)
    reason = chromium_problem(chromium)
    if not reason:
        try:
            return ExportResult(write_png(figures, out_dir, chromium), "png", "")
        except (ChromeNotFoundError, BrowserFailedError, BrowserClosedError) as exc:
            reason = f"Chromium at {chromium} did not start ({exc})"
    return ExportResult([write_html(figures, out_dir)], "html", reason)
