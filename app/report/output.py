"""The report as text for a terminal (`flipflow paper`) and as Markdown (`flipflow paper --markdown`)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from .reproduction import VERDICTS

VERDICT_SHORT = {"reproduced": "ok", "not reproduced": "OFF", "contradicts the model": "contra",
                 "not computable": "n/c"}


def _cell(x: float | None) -> str:
    return "—" if x is None else f"{x:.4g}"


def report_table(report: dict[str, Any]) -> str:
    """The reproduction table and the checks for a terminal."""
    names = list(report["presets"])
    short = {"paper-calibrated": "calibrated", "paper-printed": "printed"}
    head = f"{'#':>2} {'sec':<4} {'quantity':<58} {'unit':<5} {'paper':>9}"
    for n in names:
        head += f" | {short.get(n, n)[:10]:>10} {'Δ':>9} {'verdict':<6}"
    lines = [report["title"], head, "-" * len(head)]
    for i, row in enumerate(report["table"], 1):
        q = row["quantity"]
        q = q if len(q) <= 58 else q[:57] + "…"
        line = f"{i:>2} {row['section']:<4} {q:<58} {row['unit']:<5} {row['paper_value']:>9g}"
        for n in names:
            r = row["results"][n]
            line += f" | {_cell(r['value']):>10} {_cell(r['difference']):>9} {VERDICT_SHORT[r['verdict']]:<6}"
        lines.append(line)
    lines.append("verdicts: ok = reproduced, OFF = not reproduced, contra = contradicts the model, "
                 "n/c = not computable")
    lines.append("tolerances: " + "; ".join(f"{u}: {t['rule']}" for u, t in report["tolerances"].items()))
    for n in names:
        c = report["summary"][n]
        lines.append(f"{n}: " + ", ".join(f"{c[v]} {v}" for v in VERDICTS))
    lines += ["", "live checks:"]
    for c in report["checks"]:
        vals = ", ".join(f"{lab} {a:.6g} vs {b:.6g} (Δ {d:.2g}, tol {t:.2g})"
                         for lab, a, b, d, t in zip(c["labels"], c["flipflow"], c["reference"],
                                                    c["difference"], c["tolerance"]))
        lines.append(f"  [{'PASS' if c['passed'] else 'FAIL'}] {c['name']}: {vals}")
    lines.append(f"all checks passed: {'yes' if report['checks_passed'] else 'NO'}")
    if report["data_issues"]:
        lines += ["", "data issues in core/data/presets.json:"] + [f"  - {d}" for d in report["data_issues"]]
    lines += [""] + [f"{n}: {o}" for n, obs in report["observations"].items() for o in obs]
    return "\n".join(lines)


def _md_escape(text: str) -> str:
    return text.replace("|", "\\|")


def report_markdown(report: dict[str, Any], figure_paths: list[str] | None = None) -> str:
    """The report as Markdown (tables, notes, checks; image links when `figure_paths` is given)."""
    names = list(report["presets"])
    out = [f"# {report['title']}", "",
           "Presets: " + "; ".join(f"`{n}` ({t})" for n, t in report["presets"].items()) + ".", "",
           "## Tolerances", "", report["tolerance_rationale"], ""]
    out += [f"- **{u}**: {t['rule']}" for u, t in report["tolerances"].items()]
    out += ["", "## Summary", "", "| preset | " + " | ".join(VERDICTS) + " |",
            "|---|" + "---|" * len(VERDICTS)]
    for n in names:
        out.append(f"| {n} | " + " | ".join(str(report["summary"][n][v]) for v in VERDICTS) + " |")
    head = "| # | section | quantity | unit | paper | " + " | ".join(
        f"{n} | Δ | verdict" for n in names) + " |"
    out += ["", "## Reproduction table", "", head, "|" + "---|" * (5 + 3 * len(names))]
    for i, row in enumerate(report["table"], 1):
        cells = [str(i), row["section"], _md_escape(row["quantity"]), row["unit"], f"{row['paper_value']:g}"]
        for n in names:
            r = row["results"][n]
            cells += [_cell(r["value"]), _cell(r["difference"]), r["verdict"]]
        out.append("| " + " | ".join(cells) + " |")
    out += ["", "### Notes", ""]
    for i, row in enumerate(report["table"], 1):
        details = "; ".join(f"{n}: {row['results'][n]['detail']}" for n in names)
        out.append(f"{i}. **{_md_escape(row['quantity'])}** — {_md_escape(details)}")
    out += ["", "## Live checks", "", "| check | values (flipflow vs reference) | tolerance | result |",
            "|---|---|---|---|"]
    for c in report["checks"]:
        vals = "; ".join(f"{lab}: {a:.6g} vs {b:.6g} (Δ {d:.2g})" for lab, a, b, d in
                         zip(c["labels"], c["flipflow"], c["reference"], c["difference"]))
        tol = ", ".join(f"{t:.2g}" for t in c["tolerance"])
        out.append(f"| {_md_escape(c['name'])} | {_md_escape(vals)} | {tol} {c['unit']} | "
                   f"{'pass' if c['passed'] else '**FAIL**'} |")
    if report["data_issues"]:
        out += ["", "## Data issues", ""] + [f"- {_md_escape(d)}" for d in report["data_issues"]]
    out += ["", "## Observations", ""]
    out += [f"- `{n}`: {o}" for n, obs in report["observations"].items() for o in obs]
    if figure_paths:
        out += ["", "## Figures", ""] + [f"![{Path(p).stem}]({p})" for p in figure_paths]
    return "\n".join(out) + "\n"
