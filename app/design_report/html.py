"""The design report as one self-contained HTML page: tables as text, figures as inline SVG, print CSS.

`report_html(data, chromium)` renders app/design_report/content.py's `report_data`; the optional sections
(case A vs B, calibration, measurements, Sobol' indices, optimisation) are in
app/design_report/sections.py. No script: the page reads the same in a browser, printed on A4 or
Letter (a page break before every section) and as the PDF chromium prints from it.
"""

from __future__ import annotations

from html import escape
from pathlib import Path
from typing import Any

from markdown_it import MarkdownIt

from .format import DOF_LABEL, DOFS, Units, dof_unit, fmt_num, para, percent, section, table
from .kpis import kpi_rows
from .sections import optional_sections
from .svg import draw_svgs
from ..figures.specs import figure_spec
from ..figures.build import figure_dict

CSS = (Path(__file__).resolve().parents[2] / "static" / "design-report.css").read_text(encoding="utf-8")
MD = MarkdownIt()


def steady_source(body: dict[str, Any]) -> dict[str, Any]:
    p = body["period"]
    return {"t_s": p["t_s"], "with_impact": p["with_impact"], "without_impact": p["without_impact"]}


def impact_source(body: dict[str, Any]) -> dict[str, Any]:
    p = body["period"]
    return {"t_s": p["t_s"], "Fx_N": p["Fx_N"], "Fy_N": p["Fy_N"], "M1_N_m": p["M1_N_m"]}


def figure_jobs(data: dict[str, Any]) -> list[tuple[str, str, dict[str, Any], dict[str, Any] | None]]:
    """(key, spec id, sources, case A's sources) of every figure the report shows."""
    body = data["solve"]
    steady = steady_source(body)
    jobs = [("campbell", "campbell", {"campbell": body["design_checks"]["campbell"]}, None)]
    jobs += [(fig, fig, {"transient": data["transient"], "steady": steady}, None) for fig in ("fig10", "fig11", "fig13")]
    jobs += [("fig12", "fig12", {"steady": steady}, None), ("fig9", "fig9", {"impact": impact_source(body)}, None),
             ("sweep", "sweep", {"sweep": data["sweep"]}, None)]
    if data.get("case_a"):
        jobs.append(("compare", "period", {"steady": steady}, {"steady": steady_source(data["case_a"]["solve"])}))
    meas = data.get("measurements")
    if meas and meas.get("figures"):
        segments = meas["figures"]["segments"]
        shown = min(max(0, int(meas.get("segment") or 0)), len(segments) - 1)
        jobs += [("orbits", "orbits", {"orbits": segments[shown]["orbits"]}, None),
                 ("orbit_trend", "orbit_trend", {"trend": meas["figures"]["trend"]}, None)]
    return jobs


def draw_figures(data: dict[str, Any], chromium: Path | None) -> tuple[dict[str, str], str]:
    """{key: <figure> markup} and a note on how the figures were drawn."""
    u = Units(data["units"])
    jobs = figure_jobs(data)
    figs = []
    for _, spec_id, sources, compare in jobs:
        spec = figure_spec(spec_id)
        fig = figure_dict(spec, sources, u.figure_units(), compare=compare, title=False)
        figs.append((fig, spec["size"]["width"], spec["size"]["height"]))
    drawn = draw_svgs(figs, chromium)
    out = {}
    for (key, spec_id, _, _), svg in zip(jobs, drawn.svgs):
        spec = figure_spec(spec_id)
        number = f"Fig. {spec['paper_figure']} style — " if spec["paper_figure"] else ""
        out[key] = (f'<figure data-figure="{key}">{svg}<figcaption><b>{escape(number + spec["title"])}.</b> '
                    f'{escape(spec["caption"])}</figcaption></figure>')
    how = "Figures drawn by Plotly (kaleido)." if drawn.how == "kaleido" else \
        f"Figures drawn by {drawn.how} from the same figure definitions ({drawn.reason})."
    return out, how


def title_block(data: dict[str, Any], u: Units) -> str:
    link = data["link"]
    link_html = f'<a href="{escape(link)}">{escape(link)}</a>' if link else "not saved (no share link)"
    meta = table("The design", ["", ""], [
        ["design", data["title"]], ["date", data["date"]], ["flipflow version", data["version"]],
        ["preset", f"{data['preset']} — {data['preset_title']}"], ["share link", ("html", link_html)],
        ["operating speed", f"{fmt_num(data['solve']['params']['speed_rpm'], 6)} rpm "
                            f"({u.fmt_freq(data['solve']['operating_frequency_hz'])} {u.freq_label})"],
        ["display units", u.describe()]], "meta")
    rows = [[r["name"], r["label"], r["unit"], fmt_num(r["preset_value"], 6) if isinstance(r["preset_value"], float)
             else str(r["preset_value"]), fmt_num(r["value"], 6) if isinstance(r["value"], float) else str(r["value"]),
             (r["provenance"], {"data-provenance": r["name"]})] for r in data["inputs"]]
    changed = table("Inputs that differ from the preset (field, unit as named; provenance paper / assumed / "
                    "calibrated / user)", ["field", "what", "unit", "preset value", "this design", "provenance"],
                    rows, "inputs") if rows else para("Every input is the preset's.")
    return (f'<header data-section="title"><h1>Design report: {escape(data["title"])}</h1>'
            f'<p class="sub">flipflow — vibrating flip-flow screen, 5-DOF model with material impact</p>'
            f"{meta}{changed}</header>")


def verdicts_section(data: dict[str, Any], u: Units) -> str:
    body = data["solve"]
    dc = body["design_checks"]
    kpis = table("Key figures with impact over one steady period: value, band and status (units per row)",
                 ["key figure", "value", "unit", "pass", "warn", "status", "why"], kpi_rows(dc["kpis"], body, u), "kpis")
    warnings = list(body["warnings"])  # merged as the dashboard merges them (static/js/ui/checks.js)
    warnings += [w for w in dc["warnings"] if not any(s == w or s.startswith(w) for s in warnings)]
    return section("verdicts", "Verdicts", kpis, "<h3>Warnings</h3>" + ("<ul>" + "".join(
        f"<li>{escape(w)}</li>" for w in warnings) + "</ul>" if warnings else para("none")))


def checks_section(data: dict[str, Any], u: Units) -> str:
    dc = data["solve"]["design_checks"]
    mi, lim, ss = dc["machine_index"], dc["limits"], dc["spring_strain"]
    tf = dc["transmitted_force"]
    L = u.len_label
    rows = [["machine index K = A·ω²/g", fmt_num(mi["K"], 4), "—"],
            ["A: 0-peak along the excitation line", u.fmt_disp("x1", u.disp("x1", mi["amplitude_mm"])), L],
            ["panel acceleration T", fmt_num(mi["panel_accel_g"], 4), "g"],
            ["main-frame stroke (p-p)", u.fmt_disp("x1", u.disp("x1", dc["main_stroke_mm"])), L],
            ["floating-frame stroke x₂ (p-p)", u.fmt_disp("x2", u.disp("x2", dc["relative_stroke"]["x2_pp_mm"])), L],
            ["floating-frame stroke y₂ (p-p)", u.fmt_disp("y2", u.disp("y2", dc["relative_stroke"]["y2_pp_mm"])), L],
            ["floating-frame acceleration (peak)", fmt_num(dc["floating_accel_g"], 4), "g"],
            ["rubber shear strain x₂/h", f"{fmt_num(ss['shear'], 4)} (limit {fmt_num(lim['allowed_shear_strain'], 4)}: "
                                         f"{'ok' if ss['shear_ok'] else 'exceeded'})", "—"],
            ["rubber compression strain y₂/h", f"{fmt_num(ss['compression'], 4)} (limit "
             f"{fmt_num(lim['allowed_compression_strain'], 4)}: {'ok' if ss['compression_ok'] else 'exceeded'})", "—"],
            ["rubber height h", fmt_num(lim["rubber_height_m"] * 1000 * u.len_factor, 4), L],
            ["isolation ratio max|F_tr − mean|/P", fmt_num(tf["isolation_ratio"], 4), "—"],
            ["foundation force (larger side, dynamic)", fmt_num(tf["foundation_force_N"] / 1e3, 4), "kN"],
            ["foundation force / (P/2)", fmt_num(tf["foundation_force_ratio"], 4), "—"]]
    checks = table("Design checks (with impact, one steady period)", ["check", "value", "unit"], rows, "checks")
    sides = table("Force on the foundation per side [kN]", ["side", "horizontal amplitude", "horizontal mean",
                                                            "vertical amplitude", "vertical mean", "isolation ratio"],
                  [[s["side"], fmt_num(s["horizontal_amplitude_N"] / 1e3, 4), fmt_num(s["horizontal_mean_N"] / 1e3, 4),
                    fmt_num(s["vertical_amplitude_N"] / 1e3, 4), fmt_num(s["vertical_mean_N"] / 1e3, 4),
                    fmt_num(s["isolation_ratio"], 4)] for s in tf["sides"]], "sides")
    return section("checks", "Design checks", checks, sides)


def resonance_section(data: dict[str, Any], u: Units, figs: dict[str, str]) -> str:
    dc = data["solve"]["design_checks"]
    F = u.freq_label
    rows = [[r["mode"], DOF_LABEL.get(r["dominant_dof"], r["dominant_dof"]), u.fmt_freq(r["natural_frequency_hz"]),
             f"{r['harmonic']}×", u.fmt_freq(r["excitation_frequency_hz"]), percent(r["relative_distance"]),
             ("flagged" if r["flagged"] else "clear", {"data-flagged": str(r["flagged"]).lower()})]
            for r in dc["resonance_margins"]]
    margins = table(f"Resonance margins: every natural frequency against 1×, 2×, 3× the speed, flagged within "
                    f"±{fmt_num(100 * dc['limits']['resonance_margin'], 4)} % (frequencies in {F})",
                    ["mode", "dominant DOF", f"f_n [{F}]", "k", f"k·n [{F}]", "distance (f_n − k·n)/(k·n)", "verdict"],
                    rows, "margins")
    return section("resonance", "Resonance margins and Campbell diagram", margins, figs["campbell"])


def headline_rows(body: dict[str, Any], u: Units) -> list[list[Any]]:
    rows = []
    for dof in DOFS:
        unit = dof_unit(dof)
        w, wo = body["with_impact"][dof], body["without_impact"][dof]
        ch = body["amplitude_change"][dof]

        def cell(stats: dict[str, float], stat: str, case: str, amplitude: bool = False) -> tuple[str, dict[str, str]]:
            v = stats[f"{stat}_{unit}"]
            shown = u.ampl(dof, v) if amplitude else u.disp(dof, v)
            return u.fmt_disp(dof, shown), {"data-dof": dof, "data-case": case, "data-stat": stat}
        rows.append([DOF_LABEL[dof], u.disp_unit(dof), cell(wo, "amplitude", "without_impact", True),
                     cell(w, "amplitude", "with_impact", True), percent(ch, 2), cell(w, "offset", "with_impact"),
                     cell(w, "max", "with_impact"), cell(w, "min", "with_impact")])
    return rows


def steady_section(data: dict[str, Any], u: Units, figs: dict[str, str]) -> str:
    body = data["solve"]
    A = u.amp_short
    head = table(f"Steady state at the operating speed, one period (amplitude {A}; offset = mean; x, y in "
                 f"{u.len_label}, φ in rad)", ["DOF", "unit", f"amplitude {A} without impact", f"amplitude {A} with impact",
                                              "change", "offset with", "max with", "min with"],
                 headline_rows(body, u), "headline")
    nat = table(f"Operating point and natural frequencies ({u.freq_label})", ["quantity", "value", "unit"],
                [["operating frequency", u.fmt_freq(body["operating_frequency_hz"]), u.freq_label],
                 ["excitation force P", fmt_num(body["excitation_force_N"] / 1e3, 5), "kN"]]
                + [[f"natural frequency f{i + 1} ({DOF_LABEL[m['dominant_dof']]})", u.fmt_freq(m["frequency_hz"]),
                    u.freq_label] for i, m in enumerate(body["modes"])], "point")
    f = body["impact_force"]
    impact = table("Impact force over one period", ["quantity", "value", "unit"], [
        ["max|F_x| / P", fmt_num(f["Fx_max_over_P"], 4), "—"], ["max|F_y| / P", fmt_num(f["Fy_max_over_P"], 4), "—"],
        ["F_x min … max", f"{fmt_num(f['Fx_min_N'] / 1e3, 4)} … {fmt_num(f['Fx_max_N'] / 1e3, 4)}", "kN"],
        ["F_y min … max", f"{fmt_num(f['Fy_min_N'] / 1e3, 4)} … {fmt_num(f['Fy_max_N'] / 1e3, 4)}", "kN"],
        ["M_1 min … max", f"{fmt_num(f['M1_min_N_m'] / 1e3, 4)} … {fmt_num(f['M1_max_N_m'] / 1e3, 4)}", "kN·m"],
        ["mean flying fraction", fmt_num(f["mean_flying_fraction"], 4), "—"]], "impact")
    t = data["time"]
    note = para(f"From rest over {fmt_num(t['duration_s'], 4)} s ({t['samples_per_period']} samples per period, "
                "drawn as min/max envelopes), and the steady state, with and without impact.")
    return section("steady", "Steady state with and without impact", head, nat, impact, note,
                   figs["fig10"], figs["fig11"], figs["fig13"], figs["fig12"])


def window_section(data: dict[str, Any], u: Units) -> str:
    w = data["window"]
    f, inside = w["f_hz"], w["inside"]
    runs, start = [], None
    for i, ok in enumerate(inside + [False]):
        if ok and start is None:
            start = i
        if not ok and start is not None:
            runs.append((f[start], f[i - 1]))
            start = None
    lim = w["limits"]
    L, F = u.len_label, u.freq_label
    def length(mm: float) -> str:
        return fmt_num(mm * u.len_factor, 4)
    rows = [["main-frame amplitude band (0-pk, with impact)",
             f"{length(lim['main_amplitude_min_mm'])} – {length(lim['main_amplitude_max_mm'])}", L],
            ["floating-frame amplitude limit (0-pk)", f"≤ {length(lim['relative_amplitude_max_mm'])}", L],
            ["resonance margin", f"≥ {fmt_num(100 * lim['resonance_margin'], 4)}", "%"],
            ["speeds scanned", f"{u.fmt_freq(f[0])} – {u.fmt_freq(f[-1])} ({len(f)} speeds)", F],
            ["admissible speeds", "; ".join(f"{u.fmt_freq(a)} – {u.fmt_freq(b)}" for a, b in runs) or "none", F],
            ["recommended speed (centre of the widest run)", "—" if w["recommended_hz"] is None else
             u.fmt_freq(w["recommended_hz"]), F]]
    if w.get("recommended_refusal"):
        rows.append(["recommended speed refused", w["recommended_refusal"], ""])
    return section("window", "Operating window", table("Operating window (POST /api/window)", ["", "value", "unit"],
                                                       rows, "window"))


def assumptions_section(data: dict[str, Any]) -> str:
    parts = []
    for sec in data["assumptions"]:
        items = "".join(f"<li>{MD.renderInline(i['markdown'])}" + ("".join(
            f' <span class="this">this design: {escape(k)} = {escape(str(v))}</span>' for k, v in i["options"].items()))
            + "</li>" for i in sec["items"])
        parts.append(f"<h3>{MD.renderInline(sec['title'])}</h3><ul>{items}</ul>")
    assumed = table("Inputs of this design assumed beyond the paper", ["field", "what", "value", "unit", "provenance"],
                    [[r["name"], r["label"], fmt_num(r["value"], 6) if isinstance(r["value"], float) else r["value"],
                      r["unit"], r["provenance"]] for r in data["assumed_inputs"]], "assumed")
    rep = data["reproduction"]
    counts = table(f"Reproduction of the paper's {rep['figures']} figures (number of figures per verdict)",
                   ["preset"] + rep["verdicts"], [[name] + [c[v] for v in rep["verdicts"]]
                                                  for name, c in rep["presets"].items()], "reproduction")
    link = para(f"The whole table, its tolerances and the live checks: {rep['link']} (flipflow paper).")
    return section("assumptions", "Assumptions and the paper", para("From the model document (/model), by section:"),
                   *parts, assumed, "<h3>The paper's figures</h3>", counts, link)


def report_html(data: dict[str, Any], chromium: Path | None = None, paper: str | None = None) -> str:
    """The whole report; `paper` ("A4" | "Letter") fixes the page size (the PDF), else the printer's."""
    u = Units(data["units"])
    figs, how = draw_figures(data, chromium)
    sweep = section("sweep", "Amplitude–frequency curves", para(
        f"With and without impact, {u.describe()}; the natural frequencies and the operating speed n are marked."),
        figs["sweep"])
    body = [title_block(data, u), verdicts_section(data, u), checks_section(data, u), resonance_section(data, u, figs),
            steady_section(data, u, figs), section("fig9", "Impact force (Fig. 9)", figs["fig9"]), sweep,
            window_section(data, u), *optional_sections(data, u, figs), assumptions_section(data)]
    size = f"@page {{ size: {paper}; }}" if paper else ""
    return ("<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            f"<title>Design report: {escape(data['title'])}</title><style>{CSS}{size}</style></head><body>"
            + "".join(body) + f'<footer><p class="muted">{escape(how)}</p></footer></body></html>\n')
