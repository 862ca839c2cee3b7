"""The whole validation report as one JSON-ready dict: table, live checks, observations, Figs 9-16.

`build_report()` is deterministic (about 5 s) and is what GET /api/report serves and
`flipflow paper` prints; its parts come from app/report_reproduction.py (the table),
app/report_checks.py (independent checks) and app/report_figures.py (the figure data).
"""

from __future__ import annotations

from typing import Any

from flipflow.core.scenario import default_preset_name, paper_figures, presets
from flipflow.core.study import PAPER_STUDIES

from .report_checks import live_checks
from .report_figures import compute_figures, figures_json
from .report_reproduction import TOLERANCE_WHY, TOLERANCES, data_issues, figure_row, summary_counts
from .report_runs import (REPORT_PRESETS, SPRING_A_M, SPRING_B_M, SPRING_E_PA, SPRING_G_PA, SPRING_H_M,
                          SPRING_SHORE_HS, TWO_PI, PresetRun, floating_peaks, preset_run)
from .serialize import ensure_finite


def _observations(runs: dict[str, PresetRun]) -> dict[str, list[str]]:
    out = {}
    for name, run in runs.items():
        notes = list(run.solve.warnings)
        nat = ", ".join(f"{w / TWO_PI:.3f}" for w in run.solve.modal.natural_frequencies_rad_s)
        notes.append(f"natural frequencies [Hz]: {nat}; operating speed {run.solve.omega / TWO_PI:.3f} Hz")
        peaks = floating_peaks(run)
        notes.append("floating-frame amplitude peaks with impact (1-30 Hz): "
                     + "; ".join(f"{d}: {', '.join(f'{p:g}' for p in v) or 'none'} Hz" for d, v in peaks.items()))
        out[name] = notes
    return out


def build_report(figure_preset: str | None = None) -> dict[str, Any]:
    """The whole validation report as a JSON-ready dict (no NaN)."""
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
        "observations": _observations(runs),
        "data_issues": data_issues(table, runs),
        "figures": figures_json(compute_figures(figure_preset)),
    }
    return ensure_finite(report)
