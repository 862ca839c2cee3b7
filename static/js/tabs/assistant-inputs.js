// Design assistant tab, its inputs: the Sobol fields with their distributions and N, the optimisation's
// varied fields, objectives and constraints, checked against the schema's field ranges and request
// bounds (reason inline, Run disabled while invalid); the POST /api/studies bodies.

import { $, $$, el, message, option } from '../lib/dom.js';
import { flag, ordered, readNumber, runnable, setValue } from '../lib/inputs.js';
import { field, fieldSymbol, fieldUnit, limit, metricNames, numericFields, reqField } from '../lib/schema.js';
import { S, view } from '../lib/store.js';
import { app, scenarioBody } from '../lib/app.js';
import { defaultAxis } from '../lib/view.js';
import { fmtNum } from '../lib/units.js';
import { targetsBody } from '../ui/targets.js';
import { shownMetric } from './assistant-view.js';

const SENSES = [['maximize', 'maximise'], ['minimize', 'minimise'], ['target', 'bring to a target']];
const BOUNDS = ['>=', '<='];
const sob = () => view().assistant.sobol;
const opt = () => view().assistant.opt;

const fieldSelect = (cls, value, label) => {
  const s = el('select', { class: cls, 'aria-label': label });
  for (const n of numericFields()) s.append(option(n, `${fieldSymbol(n)} · ${n}`, field(n).help));
  s.value = value;
  return s;
};
const metricSelect = (cls, value, label) => {
  const s = el('select', { class: cls, 'aria-label': label });
  for (const m of metricNames()) s.append(option(m, shownMetric(m).label, m));
  s.value = value;
  return s;
};
const numBox = (cls, v, label) => el('input', { type: 'number', step: 'any', class: `${cls} small`, 'aria-label': label, value: fmtNum(v, 6) });
const rmButton = (disabled) => Object.assign(el('button', { type: 'button', class: 'tool rm', text: '×', title: 'remove' }), { disabled });
const row = (i, cells) => el('tr', { 'data-row': String(i) }, ...cells.map((c) => el('td', {}, c)));
const nominal = (name) => el('span', { class: 'nom', 'data-field': name, text: fmtNum(S.state.params[name], 6) });

/** the scenario's values next to the fields (in place: a slider drag rebuilds no row) */
export function updateAssistantNominals() {
  for (const s of $$('#sob-fields .nom, #opt-vary .nom')) s.textContent = fmtNum(S.state.params[s.dataset.field], 6);
}

export function writeAssistantInputs() {
  const s = sob(), o = opt();
  const distValues = reqField('studies_sobol_field', 'dist').values;
  $('#sob-fields tbody').replaceChildren(...s.fields.map((r, i) => {
    const d = el('select', { class: 'dist', 'aria-label': `distribution ${i + 1}` });
    for (const v of distValues) d.append(option(v, v, reqField('studies_sobol_field', v === 'normal' ? 'b' : 'a').help));
    d.value = r.dist;
    return row(i, [fieldSelect('fld', r.field, `sensitivity field ${i + 1}`), d, numBox('a', r.a, `a ${i + 1}`), numBox('b', r.b, `b ${i + 1}`),
      nominal(r.field), fieldUnit(r.field), rmButton(s.fields.length <= 1)]);
  }));
  $('#sob-add').disabled = s.fields.length >= reqField('studies_sobol', 'fields').max_length;
  setValue('#sob-n', s.n);
  setValue('#sob-seed', s.seed);
  const ms = $('#sob-metric');
  if (!ms.options.length) for (const m of metricNames()) ms.append(option(m, shownMetric(m).label, m));
  ms.value = s.metric;
  $('#opt-vary tbody').replaceChildren(...o.vary.map((r, i) => row(i, [fieldSelect('fld', r.field, `varied field ${i + 1}`), numBox('lo', r.min, `vary ${r.field} from`),
    numBox('hi', r.max, `vary ${r.field} to`), nominal(r.field), fieldUnit(r.field), rmButton(o.vary.length <= 1)])));
  $('#opt-vary-add').disabled = o.vary.length >= reqField('studies_optimize', 'vary').max_length;
  $('#opt-objectives tbody').replaceChildren(...o.objectives.slice(0, o.two ? 2 : 1).map((g, i) => {
    const sense = el('select', { class: 'sense', 'aria-label': `objective ${i + 1} sense` });
    for (const [v, t] of SENSES) sense.append(option(v, t));
    sense.value = g.sense;
    const info = shownMetric(g.metric);
    const target = numBox('target', g.target * info.factor, `objective ${i + 1} target`);
    target.disabled = g.sense !== 'target';
    return row(i, [`${i + 1}`, metricSelect('metric', g.metric, `objective ${i + 1} metric`), sense, target, info.unit]);
  }));
  $('#opt-constraints tbody').replaceChildren(...o.constraints.map((c, i) => {
    const sense = el('select', { class: 'sense narrow', 'aria-label': `constraint ${i + 1} sense` });
    for (const v of BOUNDS) sense.append(option(v, v === '>=' ? '≥' : '≤'));
    sense.value = c.sense;
    const info = shownMetric(c.metric);
    return row(i, [`${i + 1}`, metricSelect('metric', c.metric, `constraint ${i + 1} metric`), sense, numBox('limit', c.limit * info.factor, `constraint ${i + 1} limit`), info.unit, rmButton(false)]);
  }));
  $('#opt-two').checked = o.two;
  setValue('#opt-pop', o.popsize);
  setValue('#opt-iter', o.maxiter);
  setValue('#opt-seed', o.seed);
  readAssistant();
}

/** a Sobol row's a, b; false when invalid (marked) */
function readSobolRow(tr, r) {
  const name = tr.querySelector('.fld').value;
  r.dist = tr.querySelector('.dist').value;
  if (name !== r.field) { const ax = defaultAxis(name, S.state.params[name]); Object.assign(r, { field: name, a: ax.min, b: ax.max }); return true; }
  const f = field(name);
  const a = readNumber(tr.querySelector('.a'), r.dist === 'normal' ? f : { ...f, ...(r.dist === 'loguniform' ? { min: 0, exclusive_min: true } : {}) });
  const b = readNumber(tr.querySelector('.b'), r.dist === 'normal' ? { min: 0, exclusive_min: true } : f);
  if (a === null || b === null) return false;
  if (r.dist !== 'normal' && !ordered(a, b, tr.querySelector('.b'), 'must be above a')) return false;
  r.a = a; r.b = b;
  return true;
}

function readSobol() {
  const s = sob();
  let ok = $$('#sob-fields tbody tr').map((tr) => readSobolRow(tr, s.fields[Number(tr.dataset.row)])).every(Boolean);
  const used = s.fields.map((r) => r.field);
  if (new Set(used).size !== used.length) { ok = false; message('#sob-error', 'a field is listed twice'); }
  const n = readNumber('#sob-n', reqField('studies_sobol', 'n'), { integer: true });
  if (n !== null && (n & (n - 1)) !== 0) flag('#sob-n', `must be a power of 2 (e.g. ${2 ** Math.round(Math.log2(n))})`);
  else if (n !== null) s.n = n;
  const nOk = n !== null && (n & (n - 1)) === 0;
  const seed = readNumber('#sob-seed', reqField('studies_sobol', 'seed'), { integer: true });
  if (seed !== null) s.seed = seed;
  s.metric = $('#sob-metric').value || s.metric;
  const runs = s.n * (s.fields.length + 2);
  const tooMany = runs > limit('sobol_runs');
  $('#sob-total').textContent = `N·(D + 2) = ${runs} model runs${tooMany ? ` — above the limit of ${limit('sobol_runs')}` : ''}`;
  $('#sob-total').classList.toggle('bad-text', tooMany);
  ok = ok && nOk && seed !== null && !tooMany;
  runnable('#sob-run', ok);
  return ok;
}

function readOpt() {
  const o = opt();
  let ok = true;
  for (const tr of $$('#opt-vary tbody tr')) {
    const r = o.vary[Number(tr.dataset.row)];
    const name = tr.querySelector('.fld').value;
    if (name !== r.field) { const ax = defaultAxis(name, S.state.params[name]); Object.assign(r, { field: name, min: ax.min, max: ax.max }); continue; }
    const lo = readNumber(tr.querySelector('.lo'), field(name)), hi = readNumber(tr.querySelector('.hi'), field(name));
    if (ordered(lo, hi, tr.querySelector('.hi'))) { r.min = lo; r.max = hi; } else ok = false;
  }
  const used = o.vary.map((r) => r.field);
  if (new Set(used).size !== used.length) ok = false;
  o.two = $('#opt-two').checked;
  for (const tr of $$('#opt-objectives tbody tr')) {
    const g = o.objectives[Number(tr.dataset.row)];
    const metric = tr.querySelector('.metric').value;
    g.sense = tr.querySelector('.sense').value;
    if (metric !== g.metric) { g.metric = metric; continue; }
    if (g.sense !== 'target') { flag(tr.querySelector('.target'), null); continue; }
    const t = readNumber(tr.querySelector('.target'), null);
    if (t !== null) g.target = t / shownMetric(g.metric).factor; else ok = false;
  }
  if (o.two && o.objectives[0].metric === o.objectives[1].metric) { ok = false; flag($$('#opt-objectives .metric')[1], 'must differ from objective 1'); }
  for (const tr of $$('#opt-constraints tbody tr')) {
    const c = o.constraints[Number(tr.dataset.row)];
    const metric = tr.querySelector('.metric').value;
    c.sense = tr.querySelector('.sense').value;
    if (metric !== c.metric) { c.metric = metric; continue; }
    const L = readNumber(tr.querySelector('.limit'), null);
    if (L !== null) c.limit = L / shownMetric(c.metric).factor; else ok = false;
  }
  for (const [id, key] of [['#opt-pop', 'popsize'], ['#opt-iter', 'maxiter'], ['#opt-seed', 'seed']]) {
    const v = readNumber(id, reqField('studies_optimize', key), { integer: true });
    if (v !== null) o[key] = v; else ok = false;
  }
  runnable('#opt-run', ok);
  return ok;
}

/** both forms into the view; {sobol, opt}: whether each is valid */
export function readAssistant() {
  message('#sob-error', '');
  const r = { sobol: readSobol(), opt: readOpt() };
  app.syncURL();
  return r;
}

/** the inputs changed: read them, and redraw the rows when a field or metric changed (its defaults and unit) */
export function onAssistantInput() {
  const before = JSON.stringify(view().assistant);
  readAssistant();
  if (JSON.stringify(view().assistant) !== before) writeAssistantInputs();
}

/** + field / + constraint / × remove */
export function editRows(kind, index = null) {
  const s = sob(), o = opt();
  const unused = (rows) => numericFields().find((f) => !rows.some((r) => r.field === f));
  const add = (rows, make) => { const f = unused(rows); if (f) rows.push(make(f, defaultAxis(f, S.state.params[f]))); };
  if (kind === 'sobol') index === null ? add(s.fields, (f, ax) => ({ field: f, dist: 'uniform', a: ax.min, b: ax.max })) : s.fields.splice(index, 1);
  if (kind === 'vary') index === null ? add(o.vary, (f, ax) => ({ field: f, min: ax.min, max: ax.max })) : o.vary.splice(index, 1);
  if (kind === 'constraint') {
    if (index !== null) o.constraints.splice(index, 1);
    else o.constraints.push({ metric: metricNames()[0], sense: '<=', limit: 0 });
  }
  writeAssistantInputs();
}

const title = (what) => `${what} · ${S.state.preset}`;

export function sobolBody() {
  const s = sob();
  return { ...scenarioBody(), kind: 'sobol', title: title(`Sobol ${s.fields.map((r) => r.field).join(', ')}`),
    sobol: { n: s.n, seed: s.seed, fields: s.fields.map((r) => ({ field: r.field, dist: r.dist, a: r.a, b: r.b })) } };
}

/** the optimisation's request; meetTargets adds every design target's pass band (the page's targets) to the constraints */
export function optimizeBody(meetTargets = false) {
  const o = opt();
  const objectives = o.objectives.slice(0, o.two ? 2 : 1).map((g) => ({ metric: g.metric, sense: g.sense, ...(g.sense === 'target' ? { target: g.target } : {}) }));
  return { ...scenarioBody(), kind: 'optimize', title: title(`optimise ${objectives.map((g) => g.metric).join(', ')}`),
    optimize: { vary: o.vary.map((r) => ({ field: r.field, min: r.min, max: r.max })), objectives,
      constraints: o.constraints.map((c) => ({ metric: c.metric, sense: c.sense, limit: c.limit })), seed: o.seed, popsize: o.popsize, maxiter: o.maxiter,
      ...(meetTargets ? { meet_targets: true, ...targetsBody() } : {}) } };
}
