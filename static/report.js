// The /report page: reproduction table, live checks and Figs 9-16 from GET /api/report.
// Plotly.js is loaded before this module by a classic script tag (/vendor/plotly.min.js); the figures
// are drawn from the server's figure definitions (GET /api/figures) by static/js/figures.js.

import { buildFigure } from "./js/figures.js";
import { linkCitations } from "./js/lib/citations.js";

const VERDICT_CLASS = {
  "reproduced": "reproduced",
  "not reproduced": "not-reproduced",
  "contradicts the model": "contradicts",
  "not computable": "not-computable",
};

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

// ---------------------------------------------------------------- Figs 9-16 (app/figures/build.py's definitions)

const SERIES_KEY = { x1: "x1_mm", y1: "y1_mm", x2: "x2_mm", y2: "y2_mm", phi: "phi_rad" };
const dofBlock = (byDof) => Object.fromEntries(Object.entries(byDof).map(([dof, v]) => [SERIES_KEY[dof], v]));
const newtons = (kilo) => kilo.map((v) => v * 1e3);

/** the sources a figure spec reads, from the report's "figures" block (Python: app/report/paper_figures.py, report_sources) */
export function reportSources(figures, spec) {
  const { fig9, steady, transient } = figures;
  const envelopes = (byDof) => Object.fromEntries(Object.entries(byDof).map(([dof, tr]) => [SERIES_KEY[dof], { x: tr.t_s, y: tr.value }]));
  const sources = {
    impact: { t_s: fig9.t_s, Fx_N: newtons(fig9.Fx_kN), Fy_N: newtons(fig9.Fy_kN), M1_N_m: newtons(fig9.M1_kN_m) },
    steady: { t_s: steady.t_s, with_impact: dofBlock(steady.with), without_impact: dofBlock(steady.without) },
    transient: { with_impact: envelopes(transient.with), without_impact: envelopes(transient.without) },
  };
  if (spec.study) {
    const st = figures.studies[spec.study.name];
    sources.study = {
      members: st.values.map((value, j) => ({ value, sweep: { f_hz: st.f_hz, with_impact: dofBlock(st.with_impact[j]) } })),
      baseline: { value: st.baseline_value, sweep: { f_hz: st.f_hz, without_impact: dofBlock(st.baseline_without_impact) } },
      operating_frequency_hz: figures.operating_frequency_hz,
    };
  }
  return Object.fromEntries(spec.sources.filter((name) => name in sources).map((name) => [name, sources[name]]));
}

function renderFigures(report, specs) {
  const f = report.figures;
  document.getElementById("figures-preset").textContent = `(preset ${f.preset})`;
  if (!window.Plotly) {
    document.getElementById("fig9").textContent = "Plotly.js did not load (/vendor/plotly.min.js).";
    return;
  }
  for (const spec of specs.filter((s) => s.paper_figure)) {
    const div = document.getElementById(spec.id);
    div.before(el("h3", { text: `Fig. ${spec.paper_figure} — ${spec.title}` }));
    div.after(el("p", { class: "muted caption", text: spec.caption }));
    const fig = buildFigure(spec, reportSources(f, spec), spec.default_units, { title: false });
    window.Plotly.newPlot(div, fig.data, fig.layout, { responsive: true, displaylogo: false });
  }
}

async function main() {
  const status = document.getElementById("status");
  let report, specs;
  try {
    const [r, s] = await Promise.all([fetch("api/report"), fetch("api/figures")]);
    if (!r.ok) throw new Error(`GET /api/report answered ${r.status}`);
    if (!s.ok) throw new Error(`GET /api/figures answered ${s.status}`);
    [report, specs] = await Promise.all([r.json(), s.json()]);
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
  linkCitations(document.querySelector("main") || document.body); // "MODEL.md s.9" opens /model#s9
  const s = report.summary[report.default_preset];
  status.textContent = `${report.table.length} figures of the paper; default preset ${report.default_preset}: `
    + `${s["reproduced"]} reproduced, ${s["not reproduced"]} not reproduced, `
    + `${s["contradicts the model"]} contradict the model, ${s["not computable"]} not computable. `
    + `Live checks: ${report.checks_passed ? "all pass" : "SOME FAIL"}.`;
  document.body.setAttribute("data-report-ready", "true");
  renderFigures(report, specs);
  document.body.setAttribute("data-figures-ready", "true");
}

main();
