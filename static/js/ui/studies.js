// Design-space studies (/api/studies): metric names and display units, grid axes, the study
// request from the view, client-side percentiles while a study streams, the percentile table and CSV.

import { esc } from '../lib/dom.js';
import { col } from '../lib/export.js';
import { field, fieldUnit, metricNames, reqDefault } from '../lib/schema.js';
import { DOF_LABEL, fmtExp, isLength, mToMm, toPercent } from '../lib/units.js';

export const PCTS = ['p1', 'p5', 'p50', 'p95', 'p99'];

/**
 * how a metric is shown: label, unit and the factor from the API's SI value (m, rad, fraction);
 * amplitudes follow the length and 0-pk / p-p toggles, changes and margins are shown in %
 */
export function metricInfo(name, u) {
  const m = /^amplitude_(with|without)_(\w+?)_(m|rad)$/.exec(name);
  if (m) {
    const d = m[2];
    const lin = isLength(d);
    return { name, kind: 'amplitude', dof: d, label: `${DOF_LABEL[d]} amplitude ${m[1] === 'with' ? 'with' : 'without'} impact`,
      short: `${DOF_LABEL[d]}${m[1] === 'with' ? '' : ' w/o'}`,
      unit: `${u.dispUnit(d)} ${u.ampShort}`, factor: (lin ? mToMm(1) * u.lenFactor : 1) * u.ampFactor,
      digits: lin ? (u.len === 'um' ? 1 : 3) : null };
  }
  const c = /^change_(\w+)$/.exec(name);
  if (c) return { name, kind: 'change', dof: c[1], label: `${DOF_LABEL[c[1]]} amplitude change by the impact`, short: `Δ${DOF_LABEL[c[1]]}`, unit: '%', factor: toPercent(1), digits: 2 };
  if (name === 'resonance_margin_min') return { name, kind: 'margin', label: 'smallest resonance margin (f_n vs n, 2n, 3n)', short: 'margin', unit: '%', factor: toPercent(1), digits: 2 };
  const f = /^(F[xy])_max_over_P$/.exec(name);
  if (f) return { name, kind: 'ratio', label: `max |${f[1]}| of the impact / P`, short: `${f[1]}/P`, unit: '–', factor: 1, digits: 4 };
  return { name, kind: 'other', label: name, short: name, unit: '', factor: 1, digits: 4 };
}

/** an SI metric value in display units (null stays null) */
export const toDisplay = (info, v) => (v === null || v === undefined || !Number.isFinite(v) ? null : v * info.factor);

export function fmtMetric(info, v) {
  const x = toDisplay(info, v);
  if (x === null) return '—';
  if (info.digits === null) return fmtExp(x, 3);
  return x.toFixed(info.digits);
}

/** a sensible default limit (SI) for a metric kind */
export function defaultLimit(name) {
  const kind = metricInfo(name, { lenLabel: 'mm', ampShort: '0-pk', lenFactor: 1, ampFactor: 1, len: 'mm' }).kind;
  if (kind === 'amplitude') return { op: 'le', si: name.endsWith('_rad') ? 0.005 : 0.001 };
  if (kind === 'change') return { op: 'le', si: 0.5 };
  if (kind === 'margin') return { op: 'ge', si: reqDefault('checks', 'resonance_margin') };
  return { op: 'le', si: 1 };
}

/** numpy.linspace(lo, hi, n) as the server builds a grid axis */
export function linspace(lo, hi, n) {
  if (n === 1) return [lo];
  const step = (hi - lo) / (n - 1);
  const out = [];
  for (let i = 0; i < n; i++) out.push(lo + i * step);
  out[n - 1] = hi;
  return out;
}

/** the grid axes of a view (2, or 3 with the slice axis) */
export const gridAxes = (sp) => (sp.use3 ? [...sp.axes, sp.axis3] : [...sp.axes]);

/** the number of samples of a grid */
export const gridTotal = (axes) => axes.reduce((a, x) => a * x.n, 1);

/** the index of grid sample (i0, i1, i2): the first field varies slowest */
export const gridIndex = (ns, i0, i1, i2 = 0) => (ns.length === 3 ? (i0 * ns[1] + i1) * ns[2] + i2 : i0 * ns[1] + i1);

/** Monte Carlo fields of the view as the API takes them, around the nominal (base) values */
export function mcFields(rows, base) {
  return rows.map((r) => {
    const nom = base[r.field];
    const { min: lo, max: hi } = field(r.field);
    const clamp = (v) => Math.min(hi, Math.max(lo, v));
    const half = Math.abs(nom) * r.pct / 100;
    if (r.dist === 'normal') return { field: r.field, dist: 'normal', mean: nom, std: half, low: clamp(nom - 4 * half), high: clamp(nom + 4 * half) };
    return { field: r.field, dist: 'uniform', low: clamp(nom - half), high: clamp(nom + half) };
  });
}

/** the view's rows back from a stored spec's Monte Carlo fields (the spread relative to the nominal value) */
export function rowsOfSpec(fields) {
  return fields.map((f) => {
    if (f.dist === 'normal') return { field: f.field, dist: 'normal', pct: Number((100 * f.std / Math.abs(f.mean || 1)).toPrecision(6)) };
    const mid = (f.low + f.high) / 2;
    return { field: f.field, dist: 'uniform', pct: Number((100 * (f.high - f.low) / 2 / Math.abs(mid || 1)).toPrecision(6)) };
  });
}

/** percentiles as numpy.percentile (linear interpolation), over the finite values */
export function percentilesOf(values) {
  const v = values.filter((x) => x !== null && Number.isFinite(x)).sort((a, b) => a - b);
  const out = {};
  for (const p of PCTS) {
    const q = Number(p.slice(1));
    if (!v.length) { out[p] = null; continue; }
    const pos = (q / 100) * (v.length - 1);
    const lo = Math.floor(pos);
    const hi = Math.min(lo + 1, v.length - 1);
    out[p] = v[lo] + (v[hi] - v[lo]) * (pos - lo);
  }
  return out;
}

/** does an SI value meet the limit? null when unknown */
export function meets(v, limit) {
  if (v === null || v === undefined || !Number.isFinite(v)) return null;
  return limit.op === 'ge' ? v >= limit.si : v <= limit.si;
}

/** the percentile table of every metric; data-raw holds the API's SI values */
export function renderPercentiles(root, percentiles, u, { provisional = false, valid = null, total = null } = {}) {
  if (!percentiles) { root.innerHTML = ''; return; }
  let html = `<table class="grid pct" id="space-pct-table" data-provisional="${provisional}"><thead><tr><th>metric</th><th>unit</th>` +
    PCTS.map((p) => `<th>${p.replace('p', 'P')}</th>`).join('') + '</tr></thead><tbody>';
  let group = '';
  for (const name of metricNames()) {
    const info = metricInfo(name, u);
    const g = info.kind === 'amplitude' ? (name.includes('without') ? 'without' : 'with') : info.kind;
    const p = percentiles[name] || {};
    html += `<tr data-metric="${name}"${g !== group ? ' class="first"' : ''}><th scope="row" title="${esc(name)}">${esc(info.label)}</th><td class="u">${esc(info.unit)}</td>` +
      PCTS.map((k) => `<td data-p="${k}" data-raw="${p[k] ?? ''}">${fmtMetric(info, p[k])}</td>`).join('') + '</tr>';
    group = g;
  }
  html += '</tbody></table>';
  const n = valid !== null ? `${valid} valid of ${total} samples` : '';
  html += `<div class="tnote">${provisional ? 'provisional, from the samples received so far; ' : ''}${n}${n ? '; ' : ''}percentiles as numpy.percentile (linear), over the valid samples. Amplitudes at the operating speed, steady state; changes = with / without − 1.</div>`;
  root.innerHTML = html;
}

/** a finished study as exported: its samples (fields in their units) and metrics, then the percentiles, in the units shown */
export function studyTables(study, u) {
  const fields = study.samples.length ? Object.keys(study.samples[0]) : [];
  const infos = metricNames().map((m) => metricInfo(m, u));
  const samples = { title: `study ${study.id}: ${study.spec.kind === 'grid' ? 'grid' : 'Monte Carlo'} around preset ${study.spec.preset}; invalid samples blank`,
    columns: [...fields.map((f) => col(f, fieldUnit(f))), ...infos.map((i) => col(i.label, i.unit))],
    rows: study.samples.map((s, k) => [...fields.map((f) => s[f]), ...infos.map((i) => toDisplay(i, study.metrics[i.name][k]))]) };
  const pct = study.percentiles && study.spec.kind === 'monte_carlo' && { title: 'percentiles over the valid samples (numpy.percentile, linear)',
    columns: [col('metric'), col('unit'), ...PCTS.map((p) => col(p.replace('p', 'P')))],
    rows: infos.map((i) => [i.label, i.unit, ...PCTS.map((p) => toDisplay(i, (study.percentiles[i.name] || {})[p]))]) };
  return pct ? [samples, pct] : [samples];
}

