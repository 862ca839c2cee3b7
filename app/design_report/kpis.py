"""The verdict row of the design report: the six key figures of POST /api/solve's design_checks.kpis
printed as the dashboard's verdict row prints them (static/js/ui/kpis.js)."""

from __future__ import annotations

from typing import Any

from .format import Units, band_text, fmt_num, kpi_shown, kpi_value_text
from ..api.serialize import kpis_doc


def kpi_rows(kpis: dict[str, Any], body: dict[str, Any], u: Units) -> list[list[Any]]:
    """The verdict row as table rows: figure, value, unit, pass band, warn band, status, why."""
    rows = []
    for k in kpis_doc():
        v = kpis.get(k["name"])
        if v is None:
            continue
        unit, factor = kpi_shown(v, k["unit"], k["name"], u)
        rows.append([k["label"], (kpi_value_text(v["value"], factor), {"data-kpi": k["name"]}), unit or "—",
                     band_text(v["pass"], factor), band_text(v["warn"], factor),
                     (v["status"], {"data-status": v["status"], "class": f"st-{v['status']}"}),
                     kpi_reason(k["name"], v, body, u)])
    return rows


def kpi_reason(name: str, v: dict[str, Any], body: dict[str, Any], u: Units) -> str:
    """The verdict row's note of a key figure (static/js/ui/kpis.js: why)."""
    if name == "foundation_force":
        return f"{fmt_num(v['force_kN'], 4)} kN on the {v['side']} side, of P/2"
    if name == "resonance_margin":
        return f"mode {v['mode']} ({v['dominant_dof']}) vs {v['harmonic']}× n: {'above' if v['signed'] >= 0 else 'below'}"
    notes = {"main_stroke": "p-p along the excitation line", "floating_stroke": "p-p of x₂ (relative)",
             "floating_accel": "peak, relative to the main frame"}
    if name in notes:
        return notes[name]
    amp = u.fmt_disp("x1", u.disp("x1", body["design_checks"]["machine_index"]["amplitude_mm"]))
    return f"0-pk A along the excitation line = {amp} {u.len_label}"
