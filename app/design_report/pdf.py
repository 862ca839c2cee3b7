"""The design report as PDF: the HTML page printed by the headless Chromium the PNG export uses.

Debian's /usr/bin/chromium (the setting `chromium_path`, FLIPFLOW_CHROMIUM_PATH) is run once per
report with `--headless --print-to-pdf` on the self-contained HTML file, in a fresh profile
directory and with a time limit (the page has no script). That needs no new dependency (kaleido's
choreographer drives the same browser through its devtools protocol for the figures, but has no
print call of its own); the page's print CSS (app/design_report/html.py) sets the page breaks and
`paper` its size. Without a Chromium, `PdfUnavailable` says why and the HTML report still works.
"""

from __future__ import annotations

import os
import subprocess
import tempfile
from pathlib import Path

from ..figures.export import chromium_problem

PDF_TIMEOUT_S = 120
PAPER_SIZES = ("A4", "Letter")


class PdfUnavailable(RuntimeError):
    """No PDF: no Chromium, or it failed or timed out (the message says which, and what to do)."""


def chromium_command(chromium: Path, html: Path, pdf: Path, profile: Path) -> list[str]:
    flags = ["--headless", "--disable-gpu", "--no-first-run", "--disable-extensions", "--no-pdf-header-footer",
             f"--user-data-dir={profile}", f"--print-to-pdf={pdf}"]  # (scriptEnabled=false stops the print)
    if hasattr(os, "geteuid") and os.geteuid() == 0:  # Chromium refuses its sandbox to root
        flags.append("--no-sandbox")
    return [str(chromium), *flags, html.resolve().as_uri()]


def require_chromium(chromium: Path | None) -> Path:
    """`chromium` when it is an executable file, else PdfUnavailable saying so."""
    problem = "no Chromium given" if chromium is None else chromium_problem(chromium)
    if problem:
        raise PdfUnavailable(f"{problem}: a PDF needs a Chromium (FLIPFLOW_CHROMIUM_PATH or --chromium PATH); "
                             "the HTML report works without one")
    return chromium


def html_to_pdf(html: str, chromium: Path, timeout_s: float = PDF_TIMEOUT_S) -> bytes:
    """The PDF of one self-contained HTML page, printed by `chromium` (PdfUnavailable otherwise)."""
    require_chromium(chromium)
    with tempfile.TemporaryDirectory(prefix="flipflow-report-") as tmp:
        page, pdf = Path(tmp) / "report.html", Path(tmp) / "report.pdf"
        page.write_text(html, encoding="utf-8")
        try:
            run = subprocess.run(chromium_command(chromium, page, pdf, Path(tmp) / "profile"), capture_output=True,
                                 timeout=timeout_s, check=False)
        except subprocess.TimeoutExpired:
            raise PdfUnavailable(f"Chromium at {chromium} did not print the PDF within {timeout_s:g} s") from None
        except OSError as exc:
            raise PdfUnavailable(f"Chromium at {chromium} did not start ({exc})") from None
        if not pdf.is_file() or pdf.stat().st_size == 0:
            tail = run.stderr.decode(errors="replace").strip().splitlines()[-1:] or [f"exit status {run.returncode}"]
            raise PdfUnavailable(f"Chromium at {chromium} printed no PDF ({tail[0]})")
        return pdf.read_bytes()
