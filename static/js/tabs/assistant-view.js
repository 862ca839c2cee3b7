// Design assistant tab, what it shows: Sobol S1/ST bars with their confidence intervals, the tornado,
// the best design as a diff against the current one, the constraints with their margins, and for two
// objectives the Pareto front (a point's click loads it).

import { esc } from '../lib/dom.js';
import { fieldSymbol, fieldUnit, schema } from '../lib/schema.js';
import { units } from '../lib/store.js';
import { fmtNum } from '../lib/units.js';
import { metricInfo } from '../ui/studies.js';
import { AXIS, FAMILY, baseLayout, drawPlot, emptyNote, title } from '../plots/kit.js';

/** a metric as shown: label, display unit and the factor from its SI value (the schema's unit when the page has no display rule) */
export function shownMetric(name) {
  const info = metricInfo(name, units());
  if (info.kind !== 'other') return info;
  const m = schema().metrics.find((x) => x.name === name);
  return { ...info, label: m && m.help ? `${name} — ${m.help}` : name, unit: m && m.unit !== '-' ? m.unit : '–', factor: 1 };
}

const empty = (div, text) => drawPlot(div, [], baseLayout({ xaxis: { ...AXIS, visible: false }, yaxis: { ...AXIS, visible: false }, annotations: [emptyNote(text)] }));
const num = (v, sig = 5) => (v === null || v === undefined ? '—' : esc(fmtNum(v, sig)));

/** S1 and ST of one metric per field, with their bootstrap confidence intervals as error bars */
export function plotSobol(div, sobol, metric) {
  const m = sobol && sobol.metrics[metric];
  if (!m) return empty(div, sobol ? `no indices for ${metric}` : 'Sobol indices, once the sensitivity study has run');
  const fields = Object.keys(m.S1);
  const x = fields.map(fieldSymbol);
  const bar = (key, color) => ({ type: 'bar', x, y: fields.map((f) => m[key][f]), name: key, uid: `sobol-${key}`, marker: { color }, customdata: fields,
    error_y: { type: 'data', array: fields.map((f) => m[`${key}_conf`][f]), visible: true, color: '#424242', thickness: 1 },
    hovertemplate: `%{customdata}: ${key} = %{y:.3f} ± %{error_y.array:.3f}<extra></extra>` });
  const zero = fields.every((f) => m.S1[f] === null);
  const noise = negativeS1(m).map(({ field, s1 }) => ({ text: `S1 = ${fmtNum(s1, 2)}: ≈ 0, sampling noise; raise N`, x: fieldSymbol(field), y: 0,
    xref: 'x', yref: 'y', yanchor: 'bottom', yshift: 4, showarrow: false, font: { size: 10, color: '#7a4f00' }, bgcolor: 'rgba(255,250,235,0.9)' }));
  return drawPlot(div, [bar('S1', FAMILY[0]), bar('ST', FAMILY[1])], baseLayout({ barmode: 'group', hovermode: 'closest',
    xaxis: { ...AXIS, title: title('field') }, yaxis: { ...AXIS, title: title(`Sobol index of ${shownMetric(metric).short} (first-order S1, total ST)`) },
    annotations: zero ? [emptyNote('the metric does not vary over these samples: no indices')] : noise }));
}

/** the fields whose first-order index came out below zero: S1 is ≥ 0, a negative estimate is the estimator's noise */
export const negativeS1 = (m) => Object.keys(m.S1).filter((f) => m.S1[f] !== null && m.S1[f] < 0).map((f) => ({ field: f, s1: m.S1[f] }));

/** the summary's note on negative S1 estimates ('' when there are none) */
export function negativeS1Note(sobol, metric) {
  const m = sobol && sobol.metrics[metric];
  const neg = m ? negativeS1(m) : [];
  return neg.length ? ` S1 of ${neg.map(({ field, s1 }) => `${fieldSymbol(field)} = ${fmtNum(s1, 2)}`).join(', ')} is below 0: ≈ 0, sampling noise; raise N.` : '';
}

/** the one-at-a-time tornado of one metric: the change from the base value with each field at its low and high value */
export function plotTornado(div, tornado, metric) {
  const m = tornado && tornado.metrics[metric];
  if (!m) return empty(div, tornado ? `no tornado for ${metric}` : 'the tornado, once the sensitivity study has run');
  const info = shownMetric(metric);
  const fields = Object.keys(m.bars).sort((a, b) => span(m.bars[a]) - span(m.bars[b]));
  const y = fields.map(fieldSymbol);
  const side = (key, color) => ({ type: 'bar', orientation: 'h', y, x: fields.map((f) => (m.bars[f][key] === null ? null : (m.bars[f][key] - m.base) * info.factor)),
    name: `field at its ${key} value`, uid: `tornado-${key}`, marker: { color }, customdata: fields.map((f) => `${f} = ${fmtNum(tornado.fields[f][key], 5)}`),
    hovertemplate: `%{customdata}: Δ = %{x:.4g} ${info.unit}<extra></extra>` });
  // grouped, not overlaid: a field whose low and high values move the metric the same way keeps both bars
  return drawPlot(div, [side('low', FAMILY[0]), side('high', FAMILY[1])], baseLayout({ barmode: 'group', bargap: 0.3, bargroupgap: 0.08, hovermode: 'closest',
    xaxis: { ...AXIS, title: title(`change of ${info.short} from ${fmtNum(m.base * info.factor, 5)} ${info.unit}`) }, yaxis: { ...AXIS } }));
}
const span = (b) => Math.abs((b.high ?? 0) - (b.low ?? 0));

/** the best design against the current scenario: the fields that differ */
export function renderDiff(root, res, current) {
  if (!res) { root.innerHTML = ''; return; }
  const names = Object.keys(res.params).filter((k) => res.params[k] !== current[k]);
  const rows = names.map((k) => {
    const a = current[k], b = res.params[k];
    const rel = typeof a === 'number' && a ? `${((b / a - 1) * 100).toFixed(2)} %` : '';
    return `<tr data-field="${esc(k)}"><th scope="row" title="${esc(k)}">${esc(fieldSymbol(k))}</th><td>${num(a, 6)}</td><td data-raw="${esc(String(b))}"><b>${num(b, 6)}</b></td><td>${rel}</td><td>${esc(fieldUnit(k))}</td></tr>`;
  }).join('');
  const obj = (res.objectives || [res.objective]).map((g) => {
    const info = shownMetric(g.metric);
    return `<tr data-metric="${esc(g.metric)}"><th scope="row">${esc(g.sense)} ${esc(info.short)}</th><td>${num(g.start_value * info.factor)}</td><td data-raw="${g.value}"><b>${num(g.value * info.factor)}</b></td><td></td><td>${esc(info.unit)}</td></tr>`;
  }).join('');
  root.innerHTML = '<div class="sub-title">Best design against the current one</div><table class="grid" id="opt-diff-table"><thead><tr><th></th><th>current</th><th>best</th><th>change</th><th>unit</th></tr></thead>'
    + `<tbody>${rows || '<tr><td colspan="5" class="muted">the same as the current design</td></tr>'}${obj}</tbody></table>`;
}

/** the constraints at the best design: value, limit, margin (positive: met) */
export function renderConstraints(root, res) {
  if (!res || !res.constraints.length) { root.innerHTML = ''; return; }
  const rows = res.constraints.map((c) => {
    const info = shownMetric(c.metric);
    const margin = c.sense === '>=' ? c.value - c.limit : c.limit - c.value;
    return `<tr data-metric="${esc(c.metric)}" class="${c.ok ? '' : 'bad-text'}"><th scope="row" title="${esc(c.metric)}">${esc(info.short)}</th><td data-raw="${c.value}">${num(c.value * info.factor)}</td>`
      + `<td>${c.sense === '>=' ? '≥' : '≤'} ${num(c.limit * info.factor)}</td><td>${num(margin * info.factor)}</td><td>${esc(info.unit)}</td><td>${c.ok ? 'met' : 'missed'}</td></tr>`;
  }).join('');
  root.innerHTML = '<div class="sub-title">Constraints at the best design</div><table class="grid" id="opt-cons-table"><thead><tr><th>metric</th><th>value</th><th>limit</th><th>margin</th><th>unit</th><th></th></tr></thead>'
    + `<tbody>${rows}</tbody></table>`;
}

/** the Pareto front of two objectives (display units); its points' index in customdata */
/** the search's best-so-far: the best feasible first objective (in its shown unit) after each batch of designs,
 * and the least total constraint violation while none was feasible */
export function plotHistory(div, res) {
  const h = res && res.history;
  if (!h || !h.length) return empty(div, 'the best design so far, batch by batch, once the search has run');
  const m = shownMetric(res.objective.metric);
  const x = h.map((p) => p.evaluations);
  const best = { type: 'scatter', mode: 'lines+markers', uid: 'opt-history', x, y: h.map((p) => (p.best_objective === null ? null : p.best_objective * m.factor)),
    name: `best feasible ${m.short}`, line: { shape: 'hv', color: FAMILY[0] }, marker: { size: 4 }, hovertemplate: '%{y:.5g} after %{x} designs<extra></extra>' };
  const viol = { type: 'scatter', mode: 'lines', x, y: h.map((p) => p.least_violation), yaxis: 'y2', name: 'least total violation',
    line: { shape: 'hv', color: FAMILY[2], dash: 'dot' }, hovertemplate: '%{y:.3g} after %{x} designs<extra></extra>' };
  return drawPlot(div, [best, viol], baseLayout({ hovermode: 'closest', legend: { orientation: 'h', y: 1.15 },
    xaxis: { ...AXIS, title: title(`designs evaluated (${res.generations} generations)`) },
    yaxis: { ...AXIS, title: title(`${m.short} [${m.unit}]`) },
    yaxis2: { ...AXIS, overlaying: 'y', side: 'right', title: title('violation'), rangemode: 'tozero', showgrid: false } }));
}

export function plotFront(div, res) {
  const front = res && res.front;
  if (!front || !front.length) return empty(div, res ? 'one objective: no front (the best design is in the table)' : 'two objectives: the Pareto front');
  const [a, b] = res.objectives.map((g) => shownMetric(g.metric));
  const trace = { type: 'scatter', mode: 'markers', uid: 'opt-front', x: front.map((p) => p.objective_values[0] * a.factor), y: front.map((p) => p.objective_values[1] * b.factor),
    customdata: front.map((_, i) => i), marker: { size: 9, color: FAMILY[3] }, name: 'Pareto front', hovertemplate: '%{x:.4g}, %{y:.4g}<extra>click: load this design</extra>' };
  return drawPlot(div, [trace], baseLayout({ hovermode: 'closest', showlegend: false,
    xaxis: { ...AXIS, title: title(`${a.short} [${a.unit}]`) }, yaxis: { ...AXIS, title: title(`${b.short} [${b.unit}]`) } }));
}
