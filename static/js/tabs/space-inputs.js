// Design-space tab, its inputs: grid axes or Monte Carlo fields, the metric and its limit, checked
// against the schema's field ranges and study limits; the POST /api/studies body.

import { $, $$, option } from '../lib/dom.js';
import { ordered, readNumber, runnable } from '../lib/inputs.js';
import { field, fieldSymbol, fieldUnit, limit, metricNames, numericFields, reqField } from '../lib/schema.js';
import { S, units, view } from '../lib/store.js';
import { app, scenarioBody } from '../lib/app.js';
import { defaultAxis } from '../lib/view.js';
import { fmtNum } from '../lib/units.js';
import { defaultLimit, gridAxes, gridTotal, mcFields, metricInfo, toDisplay } from '../ui/studies.js';

const schemaField = field;

export function fillSpaceSelects() {
  const u = units();
  const metric = $('#space-metric');
  metric.textContent = '';
  for (const m of metricNames()) metric.append(option(m, metricInfo(m, u).label, m));
  for (const sel of $$('.space-hist')) {
    sel.textContent = '';
    sel.append(option('', '—'));
    for (const m of metricNames()) sel.append(option(m, metricInfo(m, u).label, m));
  }
  for (const sel of $$('#space-axes .ax-field')) {
    sel.textContent = '';
    for (const f of numericFields()) sel.append(option(f, `${fieldSymbol(f)} · ${f}`, field(f).help));
  }
}

export function renderMcRows() {
  const sp = view().space;
  const tb = $('#space-mc tbody');
  tb.textContent = '';
  sp.mc.fields.forEach((r, i) => {
    const tr = document.createElement('tr');
    tr.dataset.row = String(i);
    const f = document.createElement('select');
    f.className = 'mc-field';
    f.setAttribute('aria-label', `Monte Carlo field ${i + 1}`);
    for (const name of numericFields()) f.append(option(name, `${fieldSymbol(name)} · ${name}`, field(name).help));
    f.value = r.field;
    const d = document.createElement('select');
    d.className = 'mc-dist';
    d.setAttribute('aria-label', `distribution ${i + 1}`);
    for (const [v, t] of [['normal', 'normal (± = 1 σ)'], ['uniform', 'uniform (± = half-width)']]) d.append(option(v, t));
    d.value = r.dist;
    const p = document.createElement('input');
    p.type = 'number'; p.className = 'mc-pct tiny'; p.min = '0.001'; p.max = '100'; p.step = 'any'; p.value = fmtNum(r.pct, 6);
    p.setAttribute('aria-label', `spread ${i + 1} in percent`);
    const rm = document.createElement('button');
    rm.type = 'button'; rm.className = 'tool mc-rm'; rm.textContent = '×'; rm.title = 'remove this field'; rm.disabled = sp.mc.fields.length <= 1;
    const cells = [f, d, [p, ' %'], fmtNum(S.state.params[r.field], 6), fieldUnit(r.field), rm];
    cells.forEach((c, k) => {
      const td = document.createElement('td');
      if (k === 4) td.className = 'u';
      if (k === 3) td.className = 'nom';
      if (Array.isArray(c)) td.append(...c); else td.append(c);
      tr.append(td);
    });
    tb.append(tr);
  });
  $('#space-mc-add').disabled = sp.mc.fields.length >= limit('mc_fields');
}

export function writeSpaceInputs() {
  const sp = view().space;
  const u = units();
  for (const b of $$('#space-kind button')) b.classList.toggle('on', b.dataset.v === sp.kind);
  for (const e of $$('.space-inputs, .space-out')) e.hidden = e.dataset.kind !== sp.kind;
  $('#space-png-map').hidden = sp.kind !== 'grid';
  $('#space-png-hist').hidden = sp.kind !== 'monte_carlo';
  gridAxes({ ...sp, use3: true }).forEach((a, i) => {
    const row = $(`#space-axes tr[data-axis="${i}"]`);
    row.querySelector('.ax-field').value = a.field;
    row.querySelector('.ax-min').value = fmtNum(a.min, 6);
    row.querySelector('.ax-max').value = fmtNum(a.max, 6);
    row.querySelector('.ax-n').value = a.n;
    row.querySelector('.ax-unit').textContent = fieldUnit(a.field);
    row.querySelector('.ax-nom').textContent = fmtNum(S.state.params[a.field], 6);
    row.classList.toggle('off', i === 2 && !sp.use3);
    for (const e of row.querySelectorAll('select, input:not(#space-use3)')) e.disabled = i === 2 && !sp.use3;
  });
  $('#space-use3').checked = sp.use3;
  $('#space-metric').value = sp.metric;
  $('#space-limit-on').checked = sp.limit_on;
  $('#space-limit-op').value = sp.limit_op;
  const info = metricInfo(sp.metric, u);
  $('#space-limit').value = fmtNum(toDisplay(info, sp.limit_si), 6);
  $('#space-limit-unit').textContent = info.unit;
  $('#space-limit').disabled = $('#space-limit-op').disabled = !sp.limit_on;
  $('#space-mc-n').value = sp.mc.n;
  $('#space-mc-seed').value = sp.mc.seed;
  for (const sel of $$('.space-hist')) sel.value = sp.hist[Number(sel.dataset.i)] || '';
  renderMcRows();
  updateSpaceTotal();
}

/** the nominal (current) values next to the study inputs */
export function updateSpaceNominals() {
  const sp = view().space;
  gridAxes({ ...sp, use3: true }).forEach((a, i) => { $(`#space-axes tr[data-axis="${i}"] .ax-nom`).textContent = fmtNum(S.state.params[a.field], 6); });
  for (const tr of $$('#space-mc tbody tr')) {
    const r = sp.mc.fields[Number(tr.dataset.row)];
    if (r) tr.querySelector('td.nom').textContent = fmtNum(S.state.params[r.field], 6);
  }
}

export function updateSpaceTotal() {
  const sp = view().space;
  const el = $('#space-total');
  if (sp.kind === 'grid') {
    const axes = gridAxes(sp);
    const n = gridTotal(axes);
    el.textContent = `${axes.map((a) => a.n).join(' × ')} = ${n} samples${n > limit('study_samples') ? ` — above the limit of ${limit('study_samples')}` : ''}`;
    el.classList.toggle('bad-text', n > limit('study_samples'));
  } else {
    el.textContent = `${sp.mc.n} samples, ${sp.mc.fields.length} field${sp.mc.fields.length > 1 ? 's' : ''}`;
    el.classList.remove('bad-text');
  }
}

/** read the study inputs into the view; false when one is invalid (it is marked) */
export function readSpaceSettings() {
  const sp = view().space;
  const u = units();
  let ok = true;
  const axes = [...sp.axes, sp.axis3];
  for (let i = 0; i < 3; i++) {
    const row = $(`#space-axes tr[data-axis="${i}"]`);
    const field = row.querySelector('.ax-field').value;
    if (field !== axes[i].field) { // a new field: its own default range
      Object.assign(axes[i], defaultAxis(field, S.state.params[field], axes[i].n));
      continue;
    }
    const mi = row.querySelector('.ax-min'), ma = row.querySelector('.ax-max'), nn = row.querySelector('.ax-n');
    const a = readNumber(mi, schemaField(field)), b = readNumber(ma, schemaField(field));
    const good = a !== null && b !== null && ordered(a, b, ma, 'must be above “from”');
    if (good) { axes[i].min = a; axes[i].max = b; } else if (i < 2 || sp.use3) ok = false;
    const n = readNumber(nn, reqField('studies_grid_axis', 'n'), { integer: true });
    if (n !== null) axes[i].n = n; else if (i < 2 || sp.use3) ok = false;
  }
  sp.use3 = $('#space-use3').checked;
  const used = gridAxes(sp).map((a) => a.field);
  const dup = new Set(used).size !== used.length;
  for (const sel of $$('#space-axes .ax-field')) sel.classList.toggle('bad', dup && used.filter((f) => f === sel.value).length > 1);
  if (dup && sp.kind === 'grid') ok = false;
  const metric = $('#space-metric').value;
  if (metric !== sp.metric) { // another metric: a default limit when its kind or unit differs
    const before = sp.metric;
    sp.metric = metric;
    if (metricInfo(metric, u).kind !== metricInfo(before, u).kind || /_phi(_rad)?$/.test(metric) !== /_phi(_rad)?$/.test(before)) {
      const d = defaultLimit(metric); sp.limit_op = d.op; sp.limit_si = d.si;
    }
  } else {
    const info = metricInfo(sp.metric, u);
    const L = readNumber('#space-limit', null);
    if (L !== null) sp.limit_si = L / info.factor;
    sp.limit_op = $('#space-limit-op').value === 'ge' ? 'ge' : 'le';
  }
  sp.limit_on = $('#space-limit-on').checked;
  for (const tr of $$('#space-mc tbody tr')) {
    const r = sp.mc.fields[Number(tr.dataset.row)];
    const field = tr.querySelector('.mc-field').value;
    r.dist = tr.querySelector('.mc-dist').value === 'uniform' ? 'uniform' : 'normal';
    const p = readNumber(tr.querySelector('.mc-pct'), { min: 0, max: 100, exclusive_min: true });
    if (p !== null) r.pct = p; else if (sp.kind === 'monte_carlo') ok = false;
    r.field = field;
  }
  const mcUsed = sp.mc.fields.map((r) => r.field);
  if (new Set(mcUsed).size !== mcUsed.length && sp.kind === 'monte_carlo') ok = false;
  for (const sel of $$('#space-mc .mc-field')) sel.classList.toggle('bad', mcUsed.filter((f) => f === sel.value).length > 1);
  const n = readNumber('#space-mc-n', reqField('studies_monte_carlo', 'n'), { integer: true });
  if (n !== null) sp.mc.n = n; else if (sp.kind === 'monte_carlo') ok = false;
  const seed = readNumber('#space-mc-seed', reqField('studies_monte_carlo', 'seed'), { integer: true });
  if (seed !== null) sp.mc.seed = seed; else if (sp.kind === 'monte_carlo') ok = false;
  sp.hist = $$('.space-hist').map((sel) => sel.value);
  if (sp.kind === 'grid' && gridTotal(gridAxes(sp)) > limit('study_samples')) ok = false;
  runnable('#space-run', ok);
  app.syncURL();
  return ok;
}

/** the POST /api/studies body of the view around the current scenario */
export function spaceBody() {
  const sp = view().space;
  const base = scenarioBody();
  const n = Object.keys(base.params).length;
  if (sp.kind === 'grid') {
    const axes = gridAxes(sp);
    return { ...base, kind: 'grid', grid: axes.map((a) => ({ field: a.field, min: a.min, max: a.max, n: a.n })),
      title: `${axes.map((a) => a.field).join(' × ')} · ${S.state.preset}${n ? ` + ${n}` : ''}` };
  }
  return { ...base, kind: 'monte_carlo', monte_carlo: { n: sp.mc.n, seed: sp.mc.seed, fields: mcFields(sp.mc.fields, S.state.params) },
    title: `Monte Carlo ${sp.mc.fields.map((r) => r.field).join(', ')} · ${S.state.preset}${n ? ` + ${n}` : ''}` };
}

