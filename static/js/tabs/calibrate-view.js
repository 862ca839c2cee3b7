// Calibrate tab, what it shows: the preview table (SI values, first-harmonic conversions, the bad row),
// the fitted fields ± standard errors, the warnings in words, the rows measured vs model before and
// after, and the plots (measured vs model against speed; the correlation heatmap).

import { el, esc } from '../lib/dom.js';
import { fieldSymbol, fieldUnit } from '../lib/schema.js';
import { fmtNum } from '../lib/units.js';
import { AXIS, FAMILY, baseLayout, drawPlot, emptyNote, title } from '../plots/kit.js';

const num = (v, sig = 5) => (v === null || v === undefined ? '—' : esc(fmtNum(v, sig)));
const raw = (v) => (v === null || v === undefined ? '' : String(v));

/** one problem of a refused preview: its row and column, or its field */
const problem = (d) => (d.row ? `row ${esc(d.row)}, column “${esc(d.column)}”: ${esc(d.reason)}`
  : `${d.field && d.field !== 'request' ? `${esc(d.field)}: ` : ''}${d.column ? `column “${esc(d.column)}”: ` : ''}${esc(d.reason)}`);

/** the parsed rows in SI before fitting, or every problem of a refused preview (bad: the API's detail
 * list, the first bad rows; more: how many the API counted beyond them) */
export function renderPreview(root, pv, bad, more = 0) {
  if (!pv) {
    const list = bad || [];
    root.innerHTML = list.length ? `<ul class="f-err pad cal-problems" data-problems="${list.length}" data-more="${more}">${list.map((d) => `<li>${problem(d)}</li>`).join('')}`
      + `${more > 0 ? `<li class="cal-more">and ${more} more bad rows</li>` : ''}</ul>` : '';
    return;
  }
  const head = '<tr><th>row</th><th>speed [rpm]</th><th>quantity</th><th>condition</th><th>value</th><th>unit</th><th>σ</th><th>value (SI)</th><th>SI unit</th><th></th></tr>';
  const body = pv.rows.map((r) => `<tr data-row="${r.row}"${r.first_harmonic ? ' class="flag"' : ''}><td>${r.row}</td><td>${num(r.speed_rpm)}</td><td>${esc(r.quantity)}</td><td>${esc(r.condition)}</td>`
    + `<td>${num(r.value)}</td><td>${esc(r.unit)}</td><td>${num(r.sigma, 3)}</td><td data-raw="${raw(r.value_si)}">${num(r.value_si)}</td><td>${esc(r.unit_si)}</td>`
    + `<td>${r.first_harmonic ? '<span class="badge b-assumed" title="velocity or acceleration converted at the row\'s speed by ω or ω² (first-harmonic approximation)">1st harmonic</span>' : ''}</td></tr>`).join('');
  const notes = (pv.notes || []).map((n) => `<div class="tnote">${esc(n)}</div>`).join('');
  root.innerHTML = `<table class="grid" id="cal-preview-table" data-rows="${pv.rows.length}"><thead>${head}</thead><tbody>${body}</tbody></table>`
    + `<div class="tnote">“${esc(pv.name)}”: ${pv.rows.length} rows, parsed.</div>${notes}`;
}

/** the fitted fields: start, value ± standard error, bounds, at a bound */
export function renderFitted(root, res) {
  if (!res) { root.innerHTML = ''; return; }
  const rows = Object.entries(res.fitted).map(([name, f]) => `<tr data-field="${esc(name)}"><th scope="row" title="${esc(name)}">${esc(fieldSymbol(name))}</th><td>${num(f.start, 6)}</td>`
    + `<td class="fitted" data-raw="${raw(f.value)}"><b>${num(f.value, 6)}</b></td><td data-raw="${raw(f.stderr)}">± ${num(f.stderr, 3)}</td>`
    + `<td>${f.value && f.stderr !== null ? esc((100 * Math.abs(f.stderr / f.value)).toFixed(2)) + ' %' : '—'}</td><td>${num(f.min, 4)} … ${num(f.max, 4)}</td>`
    + `<td>${esc(fieldUnit(name))}</td><td>${f.at_bound ? '<span class="bad-text">at a bound</span>' : ''}</td></tr>`).join('');
  root.innerHTML = '<table class="grid" id="cal-fitted"><thead><tr><th>field</th><th>start</th><th>fitted</th><th>standard error</th><th>relative</th><th>bounds</th><th>unit</th><th></th></tr></thead>'
    + `<tbody>${rows}</tbody></table>`;
}

/** every row measured vs the model before and after the fit, and its normalised residual */
export function renderRows(root, res) {
  if (!res) { root.innerHTML = ''; return; }
  const rows = res.rows.map((r) => `<tr data-row="${r.row}"><td>${r.row}</td><td>${num(r.speed_rpm)}</td><td>${esc(r.quantity)}</td><td>${esc(r.condition)}</td><td>${num(r.value)}</td>`
    + `<td>${num(r.model_start)}</td><td data-raw="${raw(r.model)}">${num(r.model)}</td><td>${esc(r.unit)}</td><td${Math.abs(r.residual) > 3 ? ' class="bad-text"' : ''}>${num(r.residual, 3)}</td></tr>`).join('');
  root.innerHTML = '<table class="grid" id="cal-rows-table"><thead><tr><th>row</th><th>speed [rpm]</th><th>quantity</th><th>condition</th><th>measured</th><th>model before</th><th>model after</th><th>unit</th><th>(measured − model)/σ</th></tr></thead>'
    + `<tbody>${rows}</tbody></table>`;
}

/** the fit's warnings, in words */
export function warningsList(ul, warnings) {
  ul.textContent = '';
  for (const w of warnings || []) ul.append(el('li', { text: typeof w === 'string' ? w : w.message || JSON.stringify(w) }));
}

/** measured (± σ) and the model before (dashed) and after the fit, per quantity and condition, against speed */
export function plotFit(div, res) {
  if (!res) return drawPlot(div, [], baseLayout({ xaxis: { ...AXIS, visible: false }, yaxis: { ...AXIS, visible: false }, annotations: [emptyNote('measured vs model, once fitted')] }));
  const groups = {};
  for (const r of res.rows) (groups[`${r.quantity} · ${r.condition} [${r.unit}]`] = groups[`${r.quantity} · ${r.condition} [${r.unit}]`] || []).push(r);
  const traces = [];
  Object.entries(groups).forEach(([name, rows], i) => {
    rows.sort((a, b) => a.speed_rpm - b.speed_rpm);
    const color = FAMILY[i % FAMILY.length];
    const x = rows.map((r) => r.speed_rpm);
    traces.push({ type: 'scatter', mode: 'markers', x, y: rows.map((r) => r.value), name, legendgroup: name, uid: `cal-meas-${i}`,
      marker: { color, size: 7 }, error_y: { type: 'data', array: rows.map((r) => r.sigma), color, thickness: 1 } });
    traces.push({ type: 'scatter', mode: 'lines+markers', x, y: rows.map((r) => r.model_start), name: `${name} before`, legendgroup: name, showlegend: false,
      uid: `cal-before-${i}`, line: { color, dash: 'dot', width: 1 }, marker: { symbol: 'x', size: 6, color } });
    traces.push({ type: 'scatter', mode: 'lines+markers', x, y: rows.map((r) => r.model), name: `${name} fitted`, legendgroup: name, showlegend: false,
      uid: `cal-after-${i}`, line: { color, width: 1.6 }, marker: { symbol: 'diamond-open', size: 8, color } });
  });
  return drawPlot(div, traces, baseLayout({ hovermode: 'closest', xaxis: { ...AXIS, title: title('speed n [rpm]') },
    yaxis: { ...AXIS, title: title('measured ● · model before ✕ (dotted) · fitted ◇') }, margin: { l: 58, r: 12, t: 46, b: 36 } }));
}

/** the correlation matrix of the fitted fields */
export function plotCorrelation(div, res) {
  const names = res ? Object.keys(res.fitted) : [];
  if (!res || names.length < 2) {
    const note = res ? 'one fitted field: no correlations' : 'correlations of the fitted fields, once fitted';
    return drawPlot(div, [], baseLayout({ xaxis: { ...AXIS, visible: false }, yaxis: { ...AXIS, visible: false }, annotations: [emptyNote(note)] }));
  }
  const labels = names.map(fieldSymbol);
  const z = names.map((a) => names.map((b) => (res.correlation[a] && res.correlation[a][b] !== undefined ? res.correlation[a][b] : null)));
  const trace = { type: 'heatmap', x: labels, y: labels, z, zmin: -1, zmax: 1, uid: 'cal-corr', colorscale: 'RdBu', reversescale: true,
    text: z.map((r) => r.map((v) => (v === null ? '' : v.toFixed(2)))), texttemplate: '%{text}', hovertemplate: '%{y} · %{x}: r = %{z:.3f}<extra></extra>',
    colorbar: { thickness: 12, len: 0.9, outlinewidth: 0, tickfont: { size: 9 } } };
  return drawPlot(div, [trace], baseLayout({ hovermode: 'closest', xaxis: { ...AXIS, title: title('correlation of the fitted fields') }, yaxis: { ...AXIS, autorange: 'reversed' } }));
}
