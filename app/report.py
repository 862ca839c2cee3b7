"""The validation report's public names: `build_report`, the HTTP `report_router` and `flipflow paper`.

The report itself lives by concern: app/report_runs.py (per-preset computation),
app/report_reproduction.py (the paper's figures vs flipflow's, verdicts), app/report_checks.py
(independent live checks), app/report_figures.py (Figs 9-16 data and files, drawn from the
definitions in app/figures.py), app/report_output.py (text, Markdown), app/report_build.py (the
assembly), app/report_cli.py (`flipflow paper`) and app/routes/report.py (GET /report, /api/report,
/api/figures).
"""

from __future__ import annotations

from .report_build import build_report
from .report_cli import add_paper_command
from .routes.report import report_router

__all__ = ["build_report", "add_paper_command", "report_router"]
