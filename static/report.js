// The /report page: reproduction table, live checks and Figs 9-16 from GET /api/report.
// Plotly.js is loaded before this module by a classic script tag (/vendor/plotly.min.js).

const VERDICT_CLASS = {
  "reproduced": "reproduced",
  "not reproduced": "not-reproduced",
  "contradicts the model": "contradicts",
  "not computable": "not-computable",
};
const DOF_UNIT = { x1: "mm", y1: "mm", x2: "mm", y2: "mm", phi: "rad" };
const COLORS = { without: "#1f77b4", with: "#d62728" };
const STUDY_LABEL = {
  material_mass: (v) => `m = ${v} kg`,
  binding_coefficient: (v) => `η = ${v}`,
  material_acceleration: (v) => `T = ${v} g`,
};
const STUDY_COLORS = ["#1f77b4", "#ff7f0e", "#2ca02c"];

function el(tag, attrs = {}, ...children) {
  const node = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === "class") node.className = v;
    else if (k === "text") node.textContent = v;
    else node.setAttribute(k, v);
  }
  for (const c of children) {
    if (c === null || c === undefined) continue;
    node.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return node;
}

export function fmt(x) {
  if (x === null || x === undefined) return "—";
  const v = Number(x);
  if (v === 0) return "0";
  const a = Math.abs(v);
  if (a >= 1e5 || a < 1e-3) return v.toExponential(3).replace(/\.?0+e/, "e");
  return String(parseFloat(v.toPrecision(4)));
}

function fmtPrecise(x) {
  if (x === null || x === undefined) return "—";
  const v = Number(x);
  if (v === 0) return "0";
  const a = Math.abs(v);
  if (a >= 1e7 || a < 1e-4) return v.toExponential(6).replace(/\.?0+e/, "e");
  return String(parseFloat(v.toPrecision(7)));
}

function verdictBadge(verdict) {
  return el("span", { class: `verdict v-${VERDICT_CLASS[verdict]}`, text: verdict });
}

function renderSummary(report) {
  const presets = Object.keys(report.presets);
  const verdicts = Object.keys(VERDICT_CLASS);
  const table = el("table", { class: "summary-table" });
  table.append(el("tr", {}, el("th", { text: "preset" }), ...verdicts.map((v) => el("th", {}, verdictBadge(v)))));
  for (const p of presets) {
    table.append(el("tr", {}, el("th", { text: `${p}` }),
      ...verdicts.map((v) => el("td", { text: String(report.summary[p][v]) }))));
  }
  const box = document.getElementById("summary");
  box.replaceChildren(table, el("p", { class: "muted", text: Object.entries(report.presets)
    .map(([n, t]) => `${n}: ${t}`).join(" · ") }));
  const tol = document.getElementById("tolerances");
  const list = el("ul");
  for (const [unit, t] of Object.entries(report.tolerances)) list.append(el("li", {}, el("b", { text: unit }), `: ${t.rule}`));
  tol.replaceChildren(el("p", { text: `Tolerances. ${report.tolerance_rationale}` }), list);
}

function renderTable(report) {
  const presets = Object.keys(report.presets);
  const table = document.getElementById("repro-table");
  const head = el("tr", {}, el("th", { text: "#" }), el("th", { text: "section" }), el("th", { text: "quantity" }),
    el("th", { text: "unit" }), el("th", { text: "paper" }));
  for (const p of presets) {
    head.append(el("th", { text: `${p}` }), el("th", { text: "Δ" }), el("th", { text: "verdict" }));
  }
  head.append(el("th", { text: "notes" }));
  const thead = el("thead", {}, head);
  const tbody = el("tbody");
  report.table.forEach((row, i) => {
    const tr = el("tr", { "data-verdicts": presets.map((p) => row.results[p].verdict).join("|") });
    tr.append(el("td", { class: "num", text: String(i + 1) }), el("td", { text: row.section }),
      el("td", { text: row.quantity }), el("td", { text: row.unit }), el("td", { class: "num", text: String(row.paper_value) }));
    const notes = el("td", { class: "note" });
    for (const p of presets) {
      const r = row.results[p];
      const cls = `cell-${VERDICT_CLASS[r.verdict]}`;
      tr.append(el("td", { class: `num ${cls}`, text: fmt(r.value) }), el("td", { class: `num ${cls}`, text: fmt(r.difference) }),
        el("td", { class: cls }, verdictBadge(r.verdict)));
      notes.append(el("p", {}, el("b", { text: `${p}: ` }), r.detail));
    }
    notes.append(el("p", {}, el("i", { text: "data note: " }), row.note));
    tr.append(notes);
    tbody.append(tr);
  });
  table.replaceChildren(thead, tbody);
  const filter = document.getElementById("verdict-filter");
  filter.addEventListener("change", () => {
    for (const tr of tbody.children) {
      const vs = tr.getAttribute("data-verdicts").split("|");
      tr.hidden = !(filter.value === "all" || vs.includes(filter.value));
    }
  });
}

function renderChecks(report) {
  const table = document.getElementById("checks-table");
  const head = el("tr", {}, el("th", { text: "group" }), el("th", { text: "check" }), el("th", { text: "quantity" }),
    el("th", { text: "flipflow" }), el("th", { text: "reference" }), el("th", { text: "difference" }),
    el("th", { text: "tolerance" }), el("th", { text: "result" }));
  const tbody = el("tbody");
  for (const c of report.checks) {
    c.labels.forEach((label, j) => {
      const tr = el("tr");
      if (j === 0) {
        const span = String(c.labels.length);
        tr.append(el("td", { rowspan: span, text: c.group }),
          el("td", { rowspan: span, title: c.detail }, c.name, el("br"), el("span", { class: "muted", text: c.detail })));
      }
      tr.append(el("td", { text: label }), el("td", { class: "num", text: fmtPrecise(c.flipflow[j]) }),
        el("td", { class: "num", text: fmtPrecise(c.reference[j]) }), el("td", { class: "num", text: fmt(c.difference[j]) }),
        el("td", { class: "num", text: `±${fmt(c.tolerance[j])}` }));
      if (j === 0) {
        tr.append(el("td", { rowspan: String(c.labels.length), class: c.passed ? "pass" : "fail", text: c.passed ? "pass" : "FAIL" }));
      }
      tbody.append(tr);
    });
  }
  table.replaceChildren(el("thead", {}, head), tbody);
  const passed = report.checks.filter((c) => c.passed).length;
  const status = document.getElementById("checks-status");
  status.className = report.checks_passed ? "pass" : "fail";
  status.textContent = `${passed} of ${report.checks.length} checks pass.`;
}

function renderIssues(report) {
  const issues = document.getElementById("issues");
  issues.replaceChildren(...report.data_issues.map((d) => el("li", {}, el("b", { text: "data issue: " }), d)));
  const obs = document.getElementById("observations");
  const items = [];
  for (const [preset, list] of Object.entries(report.observations)) {
    for (const o of list) items.push(el("li", {}, el("b", { text: `${preset}: ` }), o));
  }
  obs.replaceChildren(...items);
}

// ---------------------------------------------------------------- Plotly figures

function axisId(i) { return i === 0 ? "" : String(i + 1); }

/** A grid of panels (row-major): {traces, title, xtitle, ytitle, ylog, equal}. */
function gridPlot(id, rows, cols, panels, widths = null) {
  const data = [];
  const layout = {
    grid: { rows, columns: cols, pattern: "independent", xgap: 0.08, ygap: 0.3 },
    margin: { t: 36, l: 64, r: 16, b: 48 }, annotations: [], legend: { orientation: "h", y: -0.08 },
    font: { size: 11 },
  };
  panels.forEach((p, i) => {
    const a = axisId(i);
    for (const tr of p.traces) data.push({ type: "scatter", mode: "lines", ...tr, xaxis: `x${a}`, yaxis: `y${a}` });
    layout[`xaxis${a}`] = { title: { text: p.xtitle || "" }, automargin: true };
    layout[`yaxis${a}`] = { title: { text: p.ytitle || "" }, type: p.ylog ? "log" : "linear", automargin: true };
    if (p.ylog) layout[`yaxis${a}`].dtick = 1;
    if (p.equal) layout[`yaxis${a}`].scaleanchor = `x${a}`;
    if (widths) {
      const col = i % cols;
      const total = widths.reduce((s, w) => s + w, 0);
      const gap = 0.06;
      const usable = 1 - gap * (cols - 1);
      let start = 0;
      for (let c = 0; c < col; c++) start += (widths[c] / total) * usable + gap;
      layout[`xaxis${a}`].domain = [start, start + (widths[col] / total) * usable];
    }
    layout.annotations.push({ text: p.title, xref: `x${a} domain`, yref: `y${a} domain`, x: 0.5, y: 1.0,
      yanchor: "bottom", showarrow: false, font: { size: 12 } });
  });
  window.Plotly.newPlot(id, data, layout, { responsive: true, displaylogo: false });
}

function line(x, y, name, color, extra = {}) {
  return { x, y, name, line: { color, width: 1.2 }, legendgroup: name, ...extra };
}

function fig9(f) {
  const d = f.fig9;
  gridPlot("fig9", 3, 1, [
    { title: "(A) impact force F_x", ytitle: "F_x [kN]", traces: [line(d.t_s, d.Fx_kN, "F_x", "#1f77b4")] },
    { title: "(B) impact force F_y", ytitle: "F_y [kN]", traces: [line(d.t_s, d.Fy_kN, "F_y", "#ff7f0e")] },
    { title: "(C) impact moment M_1", ytitle: "M_1 [kN·m]", xtitle: "t [s]", traces: [line(d.t_s, d.M1_kN_m, "M_1", "#2ca02c")] },
  ]);
}

function timeFigure(id, f, dofs) {
  const panels = [];
  dofs.forEach((dof, r) => {
    const unit = `${dof} [${DOF_UNIT[dof]}]`;
    const first = r === 0;
    for (const [case_, label] of [["without", "without impact"], ["with", "with impact"]]) {
      const tr = f.transient[case_][dof];
      panels.push({ title: `${dof}, ${label}, from rest`, ytitle: unit, xtitle: "t [s]",
        traces: [line(tr.t_s, tr.value, `from rest, ${label}`, COLORS[case_], { showlegend: first, line: { color: COLORS[case_], width: 0.7 } })] });
    }
    panels.push({ title: `${dof}, steady state`, xtitle: "t [s]", traces: [
      line(f.steady.t_s, f.steady.without[dof], "steady, without impact", COLORS.without, { showlegend: first, line: { color: COLORS.without, dash: "dot" } }),
      line(f.steady.t_s, f.steady.with[dof], "steady, with impact", COLORS.with, { showlegend: first, line: { color: COLORS.with, dash: "dot" } }),
    ] });
  });
  gridPlot(id, dofs.length, 3, panels, [2, 2, 1.2]);
}

function fig12(f) {
  const d = f.fig12;
  gridPlot("fig12", 1, 2, [
    { title: "(A) floating frame (x1 + x2, y1 + y2)", xtitle: "x [mm]", ytitle: "y [mm]", equal: true, traces: [
      line(d.floating_with.x_mm, d.floating_with.y_mm, "with impact", COLORS.with),
      line(d.floating_without.x_mm, d.floating_without.y_mm, "without impact", COLORS.without, { line: { color: COLORS.without, dash: "dash" } }),
    ] },
    { title: "(B) main frame (x1, y1)", xtitle: "x [mm]", ytitle: "y [mm]", equal: true, traces: [
      line(d.main_with.x_mm, d.main_with.y_mm, "with impact", COLORS.with, { showlegend: false }),
      line(d.main_without.x_mm, d.main_without.y_mm, "without impact", COLORS.without, { showlegend: false, line: { color: COLORS.without, dash: "dash" } }),
    ] },
  ]);
}

function studyFigure(id, key, study) {
  const label = STUDY_LABEL[key];
  const panels = ["x1", "y1", "x2", "y2"].map((dof, k) => ({
    title: `(${"ABCD"[k]}) ${dof}`, xtitle: "f [Hz]", ytitle: `amplitude ${dof} [mm]`, ylog: true,
    traces: [
      ...study.with_impact.map((curve, j) => line(study.f_hz, curve[dof], `with impact, ${label(fmt(study.values[j]))}`,
        STUDY_COLORS[j], { showlegend: k === 0 })),
      line(study.f_hz, study.baseline_without_impact[dof], "without impact (baseline)", "#000",
        { showlegend: k === 0, line: { color: "#000", dash: "dash", width: 1 } }),
    ],
  }));
  gridPlot(id, 2, 2, panels);
}

function renderFigures(report) {
  const f = report.figures;
  document.getElementById("figures-preset").textContent = `(preset ${f.preset})`;
  if (!window.Plotly) {
    document.getElementById("fig9").textContent = "Plotly.js did not load (/vendor/plotly.min.js).";
    return;
  }
  fig9(f);
  timeFigure("fig10", f, ["x1", "y1"]);
  timeFigure("fig11", f, ["x2", "y2"]);
  fig12(f);
  timeFigure("fig13", f, ["phi"]);
  studyFigure("fig14", "material_mass", f.studies.material_mass);
  studyFigure("fig15", "binding_coefficient", f.studies.binding_coefficient);
  studyFigure("fig16", "material_acceleration", f.studies.material_acceleration);
}

async function main() {
  const status = document.getElementById("status");
  let report;
  try {
    const r = await fetch("/api/report");
    if (!r.ok) throw new Error(`GET /api/report answered ${r.status}`);
    report = await r.json();
  } catch (err) {
    status.textContent = `The report could not be loaded: ${err.message}`;
    status.classList.add("error");
    return;
  }
  for (const id of ["summary-section", "table-section", "checks-section", "issues-section", "figures-section"]) {
    document.getElementById(id).hidden = false;
  }
  renderSummary(report);
  renderTable(report);
  renderChecks(report);
  renderIssues(report);
  const s = report.summary[report.default_preset];
  status.textContent = `${report.table.length} figures of the paper; default preset ${report.default_preset}: `
    + `${s["reproduced"]} reproduced, ${s["not reproduced"]} not reproduced, `
    + `${s["contradicts the model"]} contradict the model, ${s["not computable"]} not computable. `
    + `Live checks: ${report.checks_passed ? "all pass" : "SOME FAIL"}.`;
  document.body.setAttribute("data-report-ready", "true");
  renderFigures(report);
  document.body.setAttribute("data-figures-ready", "true");
}

main();
