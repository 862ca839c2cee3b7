"""The design report's sections that appear only where their data is linked to the design:
case A vs B, the calibration, the measurements (orbits), the Sobol' indices and the optimisation.

Each takes the stored result as the API answers it (POST /api/solve for case A, GET
/api/calibrations/<id>, GET /api/studies/<id>) and prints it; none computes anything again.
"""

from __future__ import annotations

from html import escape
from typing import Any

from flipflow.core.fields import FIELDS
from flipflow.core.metrics import METRIC_UNITS

from .format import DOFS, Units, dof_unit, fmt_num, para, section, table
from .kpis import kpi_rows


def _value(v: Any) -> str:
    return fmt_num(v, 6) if isinstance(v, (int, float)) and not isinstance(v, bool) else str(v)


def _unit(name: str) -> str:
    return FIELDS[name].unit if name in FIELDS else ""


def compare_section(data: dict[str, Any], u: Units, figs: dict[str, str]) -> str:
    """Case A (pinned) against case B (this design): the verdicts first, then the inputs and the steady period."""
    a = data["case_a"]
    b_body, a_body = data["solve"], a["solve"]
    b_kpis = {r[0]: r for r in kpi_rows(b_body["design_checks"]["kpis"], b_body, u)}
    rows = []
    for r in kpi_rows(a_body["design_checks"]["kpis"], a_body, u):
        b = b_kpis[r[0]]
        rows.append([r[0], r[2], (r[1][0], {"data-case": "A"}), r[5][0], (b[1][0], {"data-case": "B"}), b[5][0]])
    verdicts = table("Key figures of case A and case B (B is this design)", ["key figure", "unit", "A", "A status",
                                                                             "B", "B status"], rows, "compare-kpis")
    a_params, b_params = a_body["params"], b_body["params"]
    inputs = table("Inputs where A and B differ", ["field", "unit", "A", "B"],
                   [[k, _unit(k), _value(a_params[k]), _value(b_params[k])] for k in a["differs"]], "compare-inputs") \
        if a["differs"] else para("A and B have the same inputs.")
    A = u.amp_short
    amp = {d: f"amplitude_{dof_unit(d)}" for d in DOFS}
    amps = table(f"Amplitudes {A} with impact (x, y in {u.len_label}, φ in rad)", ["DOF", "A", "B", "B − A"],
                 [[d, u.fmt_disp(d, u.ampl(d, a_body["with_impact"][d][amp[d]])),
                   u.fmt_disp(d, u.ampl(d, b_body["with_impact"][d][amp[d]])),
                   u.fmt_disp(d, u.ampl(d, b_body["with_impact"][d][amp[d]] - a_body["with_impact"][d][amp[d]]))]
                  for d in DOFS], "compare-amps")
    return section("compare", "Case A vs case B", para(f"Case A: preset {a['preset']}, pinned; case B: this design."),
                   verdicts, inputs, amps, figs.get("compare", ""))


def calibration_section(cal: dict[str, Any]) -> str:
    """Fitted values ± standard error, their correlations, χ², measured against model per row."""
    res = cal["result"]
    names = list(res["fitted"])
    fitted = table("Fitted fields (± standard error, covariance scaled by the reduced χ²; units as named)",
                   ["field", "unit", "start", "fitted", "± σ", "bounds", "at a bound"],
                   [[n, _unit(n), _value(f["start"]), (_value(f["value"]), {"data-fitted": n}),
                     "—" if f["stderr"] is None else fmt_num(f["stderr"], 3), f"{_value(f['min'])} – {_value(f['max'])}",
                     "yes" if f["at_bound"] else "no"] for n, f in res["fitted"].items()], "fitted")
    corr = table("Correlations of the fitted fields", [""] + names,
                 [[a] + [fmt_num(res["correlation"][a][b], 3) for b in names] for a in names], "correlation")
    rows = table("Measured against the model (units per row)", ["speed [rpm]", "quantity", "condition", "measured",
                                                                 "model", "unit", "σ", "residual [σ]"],
                 [[_value(r["speed_rpm"]), r["quantity"], r["condition"], _value(r["value"]), _value(r["model"]),
                   r["unit"], _value(r["sigma"]), fmt_num(r["residual"], 3)] for r in res["rows"]], "cal-rows")
    summary = para(f"Calibration {cal['id']} to the data set “{res['dataset']}”: χ² {fmt_num(res['start_chi_square'], 5)} "
                   f"→ {fmt_num(res['chi_square'], 5)}, reduced {fmt_num(res['reduced_chi_square'], 4)} "
                   f"({res['degrees_of_freedom']} degrees of freedom).")
    warnings = "<ul>" + "".join(f"<li>{escape(w)}</li>" for w in res["warnings"]) + "</ul>" if res["warnings"] else ""
    return section("calibration", "Calibration", summary, fitted, corr, rows, warnings)


def measurements_section(meas: dict[str, Any], u: Units, figs: dict[str, str]) -> str:
    """A stored measurement (GET /api/measurements/<id>): per steady segment each sensor's orbit measured
    against the model at its point, the orbits of the view's segment and the trend over the segments."""
    L = u.len_label
    rec = meas.get("recording") or {}
    parts = [para(f"Measurement {meas.get('id', '')} of the recording “{rec.get('name', '')}”: "
                  f"{len(meas['segments'])} steady segments; strokes peak-to-peak in {L}, angles from the screen's "
                  "+x toward +y in degrees.")]
    for i, seg in enumerate(meas["segments"]):
        rows = []
        for name, o in seg["sensors"].items():
            model = o.get("model") or {}
            rows.append([name, u.fmt_disp("x1", o["stroke_mm"] * u.len_factor),
                         u.fmt_disp("x1", model["stroke_mm"] * u.len_factor) if model else "—",
                         fmt_num(o["angle_deg"], 4), fmt_num(model["angle_deg"], 4) if model else "—",
                         fmt_num(o["peak_accel_g"], 4), fmt_num(o.get("snr_db"), 3)])
        parts.append(table(f"Segment {i + 1}: {fmt_num(seg['speed_rpm'], 5)} rpm, {fmt_num(seg['start_s'], 4)}–"
                           f"{fmt_num(seg['end_s'], 4)} s", ["sensor", f"stroke measured [{L}]", f"stroke model [{L}]",
                                                              "angle measured [°]", "angle model [°]",
                                                              "peak acceleration [g]", "SNR [dB]"], rows, "orbits"))
    warnings = "<ul>" + "".join(f"<li>{escape(w)}</li>" for w in meas.get("warnings", [])) + "</ul>" \
        if meas.get("warnings") else ""
    return section("measurements", "Measurements", *parts, warnings, figs.get("orbits", ""), figs.get("orbit_trend", ""))


def sobol_section(study: dict[str, Any]) -> str:
    """First-order and total Sobol' indices with their 95 % intervals, for every metric that varies."""
    s = study["sobol"]
    fields = s["fields"]
    head = ["metric", "unit"] + [f"{f} S1 / ST" for f in fields]
    rows = []
    for metric, ind in s["metrics"].items():
        if all(ind["ST"][f] is None for f in fields):
            continue
        rows.append([metric, METRIC_UNITS.get(metric, "")] + [
            f"{fmt_num(ind['S1'][f], 3)} ± {fmt_num(ind['S1_conf'][f], 2)} / {fmt_num(ind['ST'][f], 3)} ± "
            f"{fmt_num(ind['ST_conf'][f], 2)}" for f in fields])
    dists = table("Varied fields (units as named)", ["field", "distribution", "a", "b"],
                  [[d["field"], d["dist"], _value(d["a"]), _value(d["b"])] for d in study["spec"]["sobol"]["fields"]],
                  "sobol-fields")
    note = para(f"Study {study['id']}: N = {s['n_base']}, {s['valid']} of {s['n_samples']} runs valid; indices are "
                "fractions of the metric's variance (bootstrap 95 % intervals).")
    return section("sobol", "Sensitivity: Sobol' indices", note, dists,
                   table("Sobol' indices per metric (S1 first order, ST total)", head, rows, "sobol"))


def optimize_section(study: dict[str, Any], u: Units) -> str:
    """The objectives, the constraints checked on the re-solved design, the design's inputs and its link."""
    o = study["optimize"]
    objectives = table("Objectives (SI units as named)", ["metric", "unit", "sense", "start", "optimised"],
                       [[ob["metric"], ob["unit"], ob["sense"], _value(ob["start_value"]), _value(ob["value"])]
                        for ob in o["objectives"]], "objectives")
    cons = table("Constraints, checked again on the re-solved design (SI units as named)",
                 ["metric", "unit", "constraint", "value", "met"],
                 [[c["metric"], METRIC_UNITS.get(c["metric"], ""), f"{c['sense']} {_value(c['limit'])}", _value(c["value"]),
                   ("yes" if c["ok"] else "no", {"data-constraint": c["metric"]})] for c in o["constraints"]], "constraints")
    vary = table("Decision fields and the optimised values (units as named)", ["field", "unit", "bounds", "optimised"],
                 [[v["field"], _unit(v["field"]), f"{_value(v['min'])} – {_value(v['max'])}",
                   _value((o["decisions"] or {}).get(v["field"], "—"))] for v in study["spec"]["optimize"]["vary"]], "vary")
    link = para(f"The re-solved design: {o['url']}") if o.get("url") else ""
    verdict = para(f"Study {study['id']}. {'Feasible' if o['feasible'] else 'Not feasible'}: {o['message']} "
                   f"({o['evaluations']} designs evaluated, seed {o['seed']}).")
    return section("optimize", "Optimisation", verdict, objectives, cons, vary, link)


def optional_sections(data: dict[str, Any], u: Units, figs: dict[str, str]) -> list[str]:
    """The sections whose data is present, in the report's order."""
    out = []
    if data.get("case_a"):
        out.append(compare_section(data, u, figs))
    if data.get("calibration"):
        out.append(calibration_section(data["calibration"]))
    if data.get("measurements"):
        out.append(measurements_section(data["measurements"], u, figs))
    if data.get("sobol"):
        out.append(sobol_section(data["sobol"]))
    if data.get("optimize"):
        out.append(optimize_section(data["optimize"], u))
    return out

