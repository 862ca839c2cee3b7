"""The design report's words from elsewhere: the model document's assumptions and the paper summary.

`model_assumptions(scenario)` reads static/docs/model.md (the one list of every reading and choice
beyond the paper) by section — a `#` heading or a paragraph ending in ':' opens one, its bullets are
its items — and marks in each item the model options it names with this design's value.
`reproduction_summary()` counts the verdicts of the paper-reproduction table (app/report/reproduction.py)
per preset; it is deterministic, so it is computed once per process.
"""

from __future__ import annotations

import re
import threading
from pathlib import Path
from typing import Any

from flipflow.core.scenario import OPTION_FIELDS, Scenario, paper_figures, presets

from ..report.reproduction import VERDICTS, figure_row, summary_counts
from ..report.preset_runs import REPORT_PRESETS, preset_run

MODEL_DOC = Path(__file__).resolve().parents[2] / "static" / "docs" / "model.md"
REPRODUCTION_LINK = "/report"
MODEL_LINK = "/model"
RECORDINGS_SECTION = "Recordings"  # model.md's section on measured recordings starts with this word
CODE_NAME = re.compile(r"`([a-z0-9_]+)[`:]")


def doc_sections(text: str) -> list[dict[str, Any]]:
    """[{title, items: [markdown, ...]}] of a Markdown document: a heading opens a section (titled by it),
    so does a lead-in paragraph before a list (titled by its last sentence); each top-level bullet, with
    its indented continuation (code lines too), is an item."""
    sections: list[dict[str, Any]] = []
    title, items, bullet, para, blank, fresh = "", [], None, [], False, False

    def close_bullet() -> None:
        nonlocal bullet
        if bullet is not None:
            items.append(" ".join(bullet))
            bullet = None

    def open_section(new_title: str) -> None:
        nonlocal title, items
        close_bullet()
        if items:
            sections.append({"title": title, "items": items})
        title, items = new_title, []

    for line in text.splitlines():
        stripped = line.strip()
        if stripped.startswith("#"):
            open_section(stripped.lstrip("#").strip())
            para, fresh = [], True
        elif line.startswith("- "):
            close_bullet()
            if para and not fresh:
                open_section(lead_in_title(" ".join(para)))
            para, fresh, bullet = [], False, [stripped[2:]]
        elif not stripped:
            blank = True
            continue
        elif bullet is not None and (line[:1].isspace() or not blank):
            bullet.append(stripped)
        else:
            close_bullet()
            para = [stripped] if blank else para + [stripped]
        blank = False
    open_section("")
    return sections


def lead_in_title(paragraph: str) -> str:
    """A section's title from its lead-in paragraph: its last sentence."""
    return re.split(r"(?<=[.;])\s+", paragraph.strip())[-1].rstrip(":")


def preset_item_of_other(item: str, preset: str) -> bool:
    """An item about another preset (it starts with that preset's name)."""
    names = [n for n in presets() if n != preset]
    return any(item.startswith(f"`{n}`") for n in names)


def model_assumptions(scenario: Scenario, preset: str, text: str | None = None,
                      measured: bool = False) -> list[dict[str, Any]]:
    """The model document's sections with the items that bear on this design (not those about another
    preset; the recordings' section only for a design with a measurement), each with the model options
    it names and this design's value of them ({option: value})."""
    values = scenario.model_dump()
    out = []
    for section in doc_sections(text if text is not None else MODEL_DOC.read_text(encoding="utf-8")):
        if not measured and section["title"].startswith(RECORDINGS_SECTION):
            continue
        items = []
        for item in section["items"]:
            if preset_item_of_other(item, preset):
                continue
            named = [n for n in CODE_NAME.findall(item) if n in OPTION_FIELDS]
            items.append({"markdown": item, "options": {n: values[n] for n in dict.fromkeys(named)}})
        if items:
            out.append({"title": section["title"] or "The model", "items": items})
    return out


_LOCK = threading.Lock()
_SUMMARY: dict[str, Any] | None = None


def reproduction_summary() -> dict[str, Any]:
    """{"figures": N, "presets": {name: {verdict: count}}, "verdicts", "link"} of the reproduction table."""
    global _SUMMARY
    with _LOCK:
        if _SUMMARY is None:
            runs = {name: preset_run(name, False) for name in REPORT_PRESETS}
            table = [figure_row(fig, runs) for fig in paper_figures()]
            _SUMMARY = {"figures": len(table), "verdicts": list(VERDICTS), "link": REPRODUCTION_LINK,
                        "presets": {name: summary_counts(table, name) for name in REPORT_PRESETS}}
        return _SUMMARY
