"""`flipflow design-report`: one design's report as HTML or PDF (the format from the file's suffix)."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path
from typing import Any

from flipflow.core.scenario import default_preset_name

from .common import BadInput, add_scenario_args, scenario_from_args
from ..design_report.content import UNIT_CHOICES, Design, ReportRefused
from ..design_report.build import AMPLITUDE_NAMES, LinkNotFound, build_report, design_from_link, display_units
from ..design_report.pdf import PAPER_SIZES, PdfUnavailable
from ..api.errors import ApiError
from ..api.settings import Settings
from ..api.store import ScenarioStore

CLI_TIME_LIMIT_S = 600.0


def report_format(out: str) -> str:
    suffix = Path(out).suffix.lower()
    if suffix not in (".html", ".htm", ".pdf"):
        raise BadInput(f"--out: {out!r} must end in .html or .pdf (the report's format)")
    return "pdf" if suffix == ".pdf" else "html"


def design_of(args: argparse.Namespace) -> Design:
    """The scenario of --preset/--set, or the stored link --link ID in --data-dir."""
    if not args.link:
        return Design(scenario_from_args(args), args.preset or default_preset_name())
    if args.preset or args.set:
        raise BadInput("--link: give either --link or --preset/--set (a link carries its own scenario)")
    data_dir = Path(args.data_dir) if args.data_dir else Settings().data_dir
    database = data_dir / "scenarios.sqlite3"
    if not database.is_file():
        raise BadInput(f"--data-dir: no scenario store at {database}")
    try:
        return design_from_link(ScenarioStore(database), args.link)
    except LinkNotFound as exc:
        raise BadInput(f"--link: {exc} in {database}") from None


def cmd_design_report(args: argparse.Namespace) -> int:
    fmt = report_format(args.out)
    chromium = Path(args.chromium) if args.chromium else Settings().chromium_path
    try:
        design = design_of(args)
        units = display_units(args.units, args.freq, args.amplitude, design.view)
        body = build_report(design, units, fmt, chromium, CLI_TIME_LIMIT_S, args.paper)
    except ReportRefused as exc:
        raise BadInput(str(exc)) from None
    except PdfUnavailable as exc:
        raise BadInput(f"no PDF: {exc}") from None
    except ApiError as exc:  # the model cannot solve this valid scenario (the API's 422)
        raise BadInput(exc.message) from None
    Path(args.out).write_bytes(body)
    print(f"flipflow: wrote the design report ({fmt.upper()}, {len(body)} bytes) to {args.out}", file=sys.stderr)
    return 0


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Register `flipflow design-report` on the subparsers of app.cli.commands.build_parser."""
    p = subparsers.add_parser("design-report", help="one design's report for a design review (HTML or PDF)")
    add_scenario_args(p)
    p.add_argument("--link", metavar="ID", default=None, help="a stored share link's id (/s/ID) instead of --preset")
    p.add_argument("--data-dir", metavar="DIR", default=None, help="the server's data directory holding --link "
                                                                   "(default FLIPFLOW_DATA_DIR)")
    p.add_argument("--units", choices=UNIT_CHOICES["len"], default=None, help="lengths (default: the link's, else mm)")
    p.add_argument("--freq", choices=UNIT_CHOICES["freq"], default=None, help="frequencies (default: the link's, else Hz)")
    p.add_argument("--amplitude", choices=tuple(AMPLITUDE_NAMES), default=None,
                   help="amplitudes 0-peak or peak-to-peak (default: the link's, else 0-pk)")
    p.add_argument("--paper", choices=PAPER_SIZES, default="A4", help="the PDF's page size (HTML: the printer's)")
    p.add_argument("--chromium", metavar="PATH", default=None,
                   help="the Chromium for the figures and the PDF (default FLIPFLOW_CHROMIUM_PATH or /usr/bin/chromium)")
    p.add_argument("--out", metavar="FILE", required=True, help="FILE.html or FILE.pdf")
    p.set_defaults(func=cmd_design_report)
    return p
