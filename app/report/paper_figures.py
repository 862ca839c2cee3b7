"""The data of the paper's Figs 9-16 for the report, and their files.

`compute_figures` gathers the full-resolution data for one preset (SI); `figures_json` is the
report's "figures" block (mm, rad, kN, kN·m, s, Hz; transients as min/max envelopes).
`report_sources` maps that block to the API-shaped sources of a figure spec (app/figures/specs.py) —
static/report.js does the same mapping for the page — so the page and `flipflow paper --figures`
draw the same figures from the same definitions and data.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from flipflow.core.matrices import DOFS
from flipflow.core.scenario import default_preset_name
from flipflow.core.study import PAPER_STUDIES
from flipflow.core.transient import from_rest

from ..figures.export import ExportedFigure, ExportResult, export_figures
from ..figures.specs import SERIES_KEY, figure_specs
from ..figures.build import build_figure
from .preset_runs import MM, TWO_PI, dof_scale, preset_run

TRANSIENT_DURATION_S = 20.0  # the slowest modes decay with 1/(ζ ω_n) ≈ 6 s: 20 s leaves ~3 %
TRANSIENT_SAMPLES_PER_PERIOD = 64
FIG9_PERIODS = 2
WEB_TRANSIENT_BUCKETS = 700  # min/max envelope buckets per transient series in the JSON
WEB_PERIOD_POINTS = 256
STEADY_SAMPLES_PER_PERIOD = 512

@dataclass
class FigureData:
    """Full-resolution data of Figs 9-16 for one preset (SI)."""

    preset: str
    fig9: dict[str, np.ndarray]  # t, Fx, Fy, M1 over FIG9_PERIODS periods
    transient: dict[str, Any]  # t, with (5, n), without (5, n)
    steady: dict[str, Any]  # t, with (5, n), without (5, n) over 3 periods
    studies: dict[str, dict[str, Any]]  # f_hz, values, with [(5, n)], baseline_without (5, n)
    operating_frequency_hz: float


def compute_figures(preset: str | None = None) -> FigureData:
    name = preset or default_preset_name()
    run = preset_run(name, True)
    st = run.solve.steady
    f = st.impact.forces
    period = TWO_PI / st.omega
    reps = FIG9_PERIODS
    t9 = np.concatenate([st.impact.t + k * period for k in range(reps)])
    fig9 = {"t": t9, "Fx": np.tile(f.Fx, reps), "Fy": np.tile(f.Fy, reps), "M1": np.tile(f.M1, reps)}
    tr_with = from_rest(run.model.matrices, st.with_impact, TRANSIENT_DURATION_S, TRANSIENT_SAMPLES_PER_PERIOD)
    tr_without = from_rest(run.model.matrices, st.without_impact, TRANSIENT_DURATION_S,
                           TRANSIENT_SAMPLES_PER_PERIOD)
    transient = {"t": tr_with.t, "with": tr_with.q, "without": tr_without.q}
    n_per = STEADY_SAMPLES_PER_PERIOD
    _, q_with = st.with_impact.waveform(max(n_per, 2 * st.with_impact.harmonics.shape[0]))
    step = q_with.shape[1] // n_per
    q_with = q_with[:, ::step]
    _, q_without = st.without_impact.waveform(n_per)
    t_per = np.arange(3 * n_per) * period / n_per
    steady = {"t": t_per, "with": np.tile(q_with, 3), "without": np.tile(q_without, 3)}
    studies = {}
    for study, members in run.studies.items():
        field = PAPER_STUDIES[study][0]
        base_value = getattr(run.scenario, field)
        base = [m for m in members if math.isclose(m.value, base_value, rel_tol=1e-9)][0]
        studies[study] = {"field": field, "f_hz": run.study_grids[study],
                          "values": [m.value for m in members],
                          "with": [m.sweep.amplitude_with for m in members],
                          "baseline_value": base_value, "baseline_without": base.sweep.amplitude_without}
    return FigureData(name, fig9, transient, steady, studies, st.omega / TWO_PI)


def _sig(a: np.ndarray, digits: int = 5) -> list[float]:
    """Round an array to `digits` significant digits of its largest magnitude (smaller JSON)."""
    a = np.asarray(a, dtype=float)
    peak = float(np.max(np.abs(a))) if a.size else 0.0
    if peak == 0 or not math.isfinite(peak):
        return a.tolist()
    decimals = max(0, digits - 1 - int(math.floor(math.log10(peak))))
    return np.round(a, decimals).tolist()


def envelope_indices(y: np.ndarray, buckets: int) -> np.ndarray:
    """Indices that keep the min and the max of each of `buckets` equal slices, in time order."""
    n = y.shape[-1]
    if n <= 2 * buckets:
        return np.arange(n)
    edges = np.linspace(0, n, buckets + 1).astype(int)
    idx = []
    for a, b in zip(edges[:-1], edges[1:]):
        seg = y[a:b]
        i, j = a + int(np.argmin(seg)), a + int(np.argmax(seg))
        idx += sorted({i, j})
    return np.array(idx)


def _dof_json(q: np.ndarray, dofs: tuple[str, ...] = DOFS) -> dict[str, list[float]]:
    """{dof: values in mm (rad for φ)} for the rows of q (SI) in DOF order."""
    return {dof: _sig(q[i] * dof_scale(dof)) for i, dof in enumerate(dofs)}


def figures_json(fd: FigureData) -> dict[str, Any]:
    """Figs 9-16 for the web page: mm, rad, kN, kN·m, s, Hz; transients as min/max envelopes."""
    step9 = max(1, fd.fig9["t"].shape[0] // (FIG9_PERIODS * WEB_PERIOD_POINTS))
    t = fd.transient["t"]
    transient = {"with": {}, "without": {}}
    for case in ("with", "without"):
        for i, dof in enumerate(DOFS):
            y = fd.transient[case][i]
            idx = envelope_indices(y, WEB_TRANSIENT_BUCKETS)
            transient[case][dof] = {"t_s": _sig(t[idx]), "value": _sig(y[idx] * dof_scale(dof))}
    sst = fd.steady
    step = max(1, sst["t"].shape[0] // (3 * WEB_PERIOD_POINTS))
    studies = {}
    for study, d in fd.studies.items():
        studies[study] = {
            "field": d["field"], "values": d["values"], "baseline_value": d["baseline_value"],
            "f_hz": _sig(d["f_hz"], 7),
            # Figs 14-16 show x1, y1, x2, y2 only
            "with_impact": [_dof_json(a[:4], DOFS[:4]) for a in d["with"]],
            "baseline_without_impact": _dof_json(d["baseline_without"][:4], DOFS[:4]),
        }
    q_with, q_without = sst["with"][:, ::step], sst["without"][:, ::step]
    return {
        "preset": fd.preset,
        "operating_frequency_hz": fd.operating_frequency_hz,
        "fig9": {"t_s": _sig(fd.fig9["t"][::step9]), "Fx_kN": _sig(fd.fig9["Fx"][::step9] / 1e3),
                 "Fy_kN": _sig(fd.fig9["Fy"][::step9] / 1e3), "M1_kN_m": _sig(fd.fig9["M1"][::step9] / 1e3)},
        "transient": {"duration_s": TRANSIENT_DURATION_S, **transient},
        "steady": {"t_s": _sig(sst["t"][::step]), "with": _dof_json(q_with), "without": _dof_json(q_without)},
        "fig12": {
            "main_with": {"x_mm": _sig(q_with[0] * MM), "y_mm": _sig(q_with[1] * MM)},
            "floating_with": {"x_mm": _sig((q_with[0] + q_with[2]) * MM), "y_mm": _sig((q_with[1] + q_with[3]) * MM)},
            "main_without": {"x_mm": _sig(q_without[0] * MM), "y_mm": _sig(q_without[1] * MM)},
            "floating_without": {"x_mm": _sig((q_without[0] + q_without[2]) * MM),
                                 "y_mm": _sig((q_without[1] + q_without[3]) * MM)},
        },
        "studies": studies,
    }


# --------------------------------------------------------------------------- figure sources and files

def _dof_block(values_by_dof: dict[str, Any]) -> dict[str, Any]:
    """{x1: v, ...} -> {x1_mm: v, ..., phi_rad: v} (the API's series keys)."""
    return {SERIES_KEY[dof]: v for dof, v in values_by_dof.items()}


def _study_source(study: dict[str, Any], operating_hz: float) -> dict[str, Any]:
    f_hz = study["f_hz"]
    return {"members": [{"value": v, "sweep": {"f_hz": f_hz, "with_impact": _dof_block(curves)}}
                        for v, curves in zip(study["values"], study["with_impact"])],
            "baseline": {"value": study["baseline_value"],
                         "sweep": {"f_hz": f_hz, "without_impact": _dof_block(study["baseline_without_impact"])}},
            "operating_frequency_hz": operating_hz}


def report_sources(figures: dict[str, Any], spec: dict[str, Any]) -> dict[str, Any]:
    """The sources a figure spec reads, from the report's "figures" block (static/report.js: reportSources)."""
    fig9, steady, transient = figures["fig9"], figures["steady"], figures["transient"]
    sources: dict[str, Any] = {
        "impact": {"t_s": fig9["t_s"], "Fx_N": [v * 1e3 for v in fig9["Fx_kN"]],
                   "Fy_N": [v * 1e3 for v in fig9["Fy_kN"]], "M1_N_m": [v * 1e3 for v in fig9["M1_kN_m"]]},
        "steady": {"t_s": steady["t_s"], "with_impact": _dof_block(steady["with"]),
                   "without_impact": _dof_block(steady["without"])},
        "transient": {case: {SERIES_KEY[dof]: {"x": tr["t_s"], "y": tr["value"]}
                             for dof, tr in transient[case.split("_")[0]].items()}
                      for case in ("with_impact", "without_impact")},
    }
    if spec["study"]:
        sources["study"] = _study_source(figures["studies"][spec["study"]["name"]], figures["operating_frequency_hz"])
    return {name: sources[name] for name in spec["sources"] if name in sources}


FIGURE_FILES = {
    "fig9": "fig09_impact_force.png",
    "fig10": "fig10_main_frame.png",
    "fig11": "fig11_floating_frame.png",
    "fig12": "fig12_centroid_trajectories.png",
    "fig13": "fig13_rotation.png",
    "fig14": "fig14_material_mass.png",
    "fig15": "fig15_binding_coefficient.png",
    "fig16": "fig16_material_acceleration.png",
}


def paper_figures_to_export(figures: dict[str, Any]) -> list[ExportedFigure]:
    """Figs 9-16 built from their specs and the report's figure data."""
    out = []
    for spec in figure_specs():
        if spec["id"] in FIGURE_FILES:
            fig = build_figure(spec["id"], report_sources(figures, spec))
            fig.update_layout(title_text=f"{fig.layout.title.text} (flipflow, preset {figures['preset']})")
            out.append(ExportedFigure(Path(FIGURE_FILES[spec["id"]]).stem, fig, spec["size"]["width"],
                                      spec["size"]["height"]))
    return out


def write_figures(directory: str | Path, figures: dict[str, Any], chromium: Path) -> ExportResult:
    """Figs 9-16 of the report's figure data as PNG files in `directory` (HTML without Chromium)."""
    return export_figures(paper_figures_to_export(figures), directory, chromium)
