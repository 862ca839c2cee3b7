"""`flipflow paper`: the report as a table (default), JSON or Markdown; --figures DIR writes Figs 9-16."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

from ..report import build as report_build
from ..report.paper_figures import write_figures
from ..report.output import report_markdown, report_table
from ..api.settings import Settings


def cmd_paper(args: argparse.Namespace) -> int:
    """Print the report; with --figures also write the figures. Exit status 1 when a live check fails."""
    report = report_build.build_report()
    paths: list[str] = []
    if args.figures:
        chromium = Path(args.chromium) if args.chromium else Settings().chromium_path
        result = write_figures(args.figures, report["figures"], chromium)
        if result.format == "png":
            paths = [str(p) for p in result.paths]
            print(f"flipflow: wrote {len(paths)} figures to {args.figures}", file=sys.stderr)
        else:
            print(f"flipflow: {result.reason}, so no PNG: wrote the figures as self-contained HTML to "
                  f"{result.paths[0]} (give a Chromium with --chromium PATH or FLIPFLOW_CHROMIUM_PATH)",
                  file=sys.stderr)
    if args.json:
        print(json.dumps(report, allow_nan=False))
    elif args.markdown:
        print(report_markdown(report, paths or None))
    else:
        print(report_table(report))
    return 0 if report["checks_passed"] else 1


def add_paper_command(subparsers: Any) -> argparse.ArgumentParser:
    """Register `flipflow paper` on the subparsers of app.cli.commands.build_parser."""
    p = subparsers.add_parser("paper", help="reproduce the paper's figures; live validation checks")
    fmt = p.add_mutually_exclusive_group()
    fmt.add_argument("--json", action="store_true", help="print the report as JSON (GET /api/report)")
    fmt.add_argument("--markdown", action="store_true", help="print the report as Markdown")
    p.add_argument("--figures", metavar="DIR", default=None,
                   help="write Figs 9-16 as PNG files into DIR (self-contained HTML where no Chromium runs)")
    p.add_argument("--chromium", metavar="PATH", default=None,
                   help="the Chromium that renders the PNGs (default: FLIPFLOW_CHROMIUM_PATH or /usr/bin/chromium)")
    p.set_defaults(func=cmd_paper)
    return p
