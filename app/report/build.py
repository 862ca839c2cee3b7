"""The whole validation report as one JSON-ready dict: table, live checks, observations, Figs 9-16.

`build_report()` is deterministic (about 5 s) and is what GET /api/report serves and
`flipflow paper` prints; its parts come from app/report/reproduction.py (the table),
app/report/checks.py (independent checks) and app/report/paper_figures.py (the figure data).
"""

from __future__ import annotations

from typing import Any

from flipflow.core.checks import CheckLimits, run_design_checks
from flipflow.core.model import design_warnings
from flipflow.core.scenario import default_preset_name, paper_figures, presets
from flipflow.core.study import PAPER_STUDIES
from flipflow.core.targets import DEFAULT_TARGETS, Targets

from .checks import live_checks
from .paper_figures import compute_figures, figures_json
from .reproduction import TOLERANCE_WHY, TOLERANCES, data_issues, figure_row, summary_counts
from .preset_runs import (REPORT_PRESETS, SPRING_A_M, SPRING_B_M, SPRING_E_PA, SPRING_G_PA, SPRING_H_M, SPRING_SHORE_HS,
                          TWO_PI, PresetRun, floating_peaks, preset_run)
from ..api.serialize import ensure_finite, kpis_json
from ..api.targets_request import targets_json


def verdict_note(run: PresetRun, targets: Targets) -> tuple[str, dict[str, Any]]:
    """One line of the preset's key figures judged under `targets`, and their JSON (design_checks.kpis)."""
    limits = CheckLimits.of(targets)
    kpis = kpis_json(run_design_checks(run.model, limits, run.solve), targets)
    text = "key figures under the design targets: " + "; ".join(
        f"{name} {v['value']:.4g}{'' if v['unit'] == '-' else ' ' + v['unit']} {v['status']}" for name, v in kpis.items())
    return text, kpis


def _observations(runs: dict[str, PresetRun], targets: Targets) -> dict[str, list[str]]:
    out = {}
    for name, run in runs.items():
        modal = run.solve.modal
        notes = design_warnings(modal, run.solve.omega, run.solve.impact, targets.resonance_flag_margin)
        notes.append(verdict_note(run, targets)[0])
        nat = ", ".join(f"{w / TWO_PI:.3f}" for w in run.solve.modal.natural_frequencies_rad_s)
        notes.append(f"natural frequencies [Hz]: {nat}; operating speed {run.solve.omega / TWO_PI:.3f} Hz")
        peaks = floating_peaks(run)
        notes.append("floating-frame amplitude peaks with impact (1-30 Hz): "
                     + "; ".join(f"{d}: {', '.join(f'{p:g}' for p in v) or 'none'} Hz" for d, v in peaks.items()))
        out[name] = notes
    return out


def reproduction_summary(report: dict[str, Any] | None = None) -> dict[str, Any]:
    """The reproduction table's verdict counts for the default preset (the report's "summary"), from a
    built report or from the table alone (the presets' solves and studies, without the figures)."""
    name = default_preset_name()
    if report is None:
        runs = {p: preset_run(p, p == name) for p in REPORT_PRESETS}  # as build_report runs them
        table = [figure_row(fig, runs) for fig in paper_figures()]
        counts = summary_counts(table, name)
    else:
        counts = report["summary"][name]
    return {"preset": name, "figures": sum(counts.values()), "counts": counts, "section": "summary-section"}


def build_report(figure_preset: str | None = None, targets: Targets = DEFAULT_TARGETS) -> dict[str, Any]:
    """The whole validation report as a JSON-ready dict (no NaN); the presets' key figures and
    resonance warnings are judged under `targets`."""
    figure_preset = figure_preset or default_preset_name()
    runs = {name: preset_run(name, name == figure_preset) for name in REPORT_PRESETS}
    table = [figure_row(fig, runs) for fig in paper_figures()]
    checks = live_checks(runs)
    report = {
        "title": "flipflow — reproduction of the paper's figures",
        "presets": {name: presets()[name].title for name in REPORT_PRESETS},
        "default_preset": default_preset_name(),
        "tolerances": {u: {"relative": t.relative, "absolute": t.absolute, "printed_digits": t.printed_digits,
                           "rule": t.rule} for u, t in TOLERANCES.items()},
        "tolerance_rationale": TOLERANCE_WHY,
        "inputs": {"rubber_spring_mm": [SPRING_A_M * 1e3, SPRING_B_M * 1e3, SPRING_H_M * 1e3],
                   "rubber_E_G_MPa": [SPRING_E_PA / 1e6, SPRING_G_PA / 1e6], "shore_hs": SPRING_SHORE_HS,
                   "studies": {k: [float(v) for v in vals(runs[figure_preset].scenario)]
                               for k, (_, vals) in PAPER_STUDIES.items()}},
        "table": table,
        "summary": {name: summary_counts(table, name) for name in REPORT_PRESETS},
        "checks": checks,
        "checks_passed": all(c["passed"] for c in checks),
        "observations": _observations(runs, targets),
        "targets": targets_json(targets),
        "verdicts": {name: verdict_note(run, targets)[1] for name, run in runs.items()},
        "data_issues": data_issues(table, runs),
        "figures": figures_json(compute_figures(figure_preset)),
    }
    return ensure_finite(report)
