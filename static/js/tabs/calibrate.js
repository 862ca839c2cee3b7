// Calibrate tab (/api/calibrations): measurements pasted, uploaded or dropped (or a built-in data set),
// previewed in SI with the bad row named, the fields to fit with their bounds, the fit streamed (χ² per
// start) and cancellable; the result (measured vs model, ± standard errors, correlations, warnings) and
// "Apply", which sets the fitted fields with their calibrated provenance.

import { $, busy, dispatch, el, errText, message, option, progress } from '../lib/dom.js';
import { flag, readNumber, runnable, setValue } from '../lib/inputs.js';
import { Channel, postJSON } from '../lib/request.js';
import { field, fieldSymbol, fieldUnit, limit, numericFields, reqField, schema } from '../lib/schema.js';
import { S, view } from '../lib/store.js';
import { app, scenarioBody } from '../lib/app.js';
import { fmtNum } from '../lib/units.js';
import { CALIBRATE_HTML } from './calibrate-html.js';
import { plotCorrelation, plotFit, renderFitted, renderPreview, renderRows, warningsList } from './calibrate-view.js';

const ch = new Channel('calibrate');
const cal = { preview: null, previewKey: null, refusedKey: null, run: null, result: null, name: null };

/** the measurements part of a request: the built-in data set or the text as a file */
function dataPart() {
  const c = view().calibrate;
  if (c.dataset) return { dataset: c.dataset };
  const text = $('#cal-text').value;
  return { measurements: { name: c.name || 'measurements', format: /^\s*[[{]/.test(text) ? 'json' : 'csv', text } };
}

/** the default bounds of a fitted field (shown as the placeholders), as the server narrows the field's range:
 * ÷w … ×w around the start (w the schema's calibration.default_widening), the whole range around 0 */
function defaultBounds(name) {
  const start = S.state.params[name];
  const f = field(name);
  const w = schema().calibration.default_widening;
  if (start === 0) return { min: f.min, max: f.max };
  const [a, b] = start > 0 ? [start / w, start * w] : [start * w, start / w];
  return { min: Math.max(f.min, a), max: Math.min(f.max, b) };
}

function renderFitRows() {
  const c = view().calibrate;
  const tb = $('#cal-fit tbody');
  tb.textContent = '';
  c.fit.forEach((r, i) => {
    const sel = el('select', { class: 'fit-field', 'aria-label': `fitted field ${i + 1}` });
    for (const name of numericFields()) sel.append(option(name, `${fieldSymbol(name)} · ${name}`, field(name).help));
    sel.value = r.field;
    const d = defaultBounds(r.field);
    const lo = el('input', { type: 'number', step: 'any', class: 'fit-min small', 'aria-label': `fit ${r.field} from`, placeholder: fmtNum(d.min, 4) });
    const hi = el('input', { type: 'number', step: 'any', class: 'fit-max small', 'aria-label': `fit ${r.field} to`, placeholder: fmtNum(d.max, 4) });
    lo.value = r.min === null ? '' : fmtNum(r.min, 6);
    hi.value = r.max === null ? '' : fmtNum(r.max, 6);
    const rm = el('button', { type: 'button', class: 'tool fit-rm', text: '×', title: 'do not fit this field' });
    rm.disabled = c.fit.length <= 1;
    const cells = [sel, el('span', { class: 'nom', text: fmtNum(S.state.params[r.field], 6) }), lo, hi, fieldUnit(r.field), rm];
    tb.append(el('tr', { 'data-row': String(i), 'data-field': r.field }, ...cells.map((x) => el('td', {}, x))));
  });
  $('#cal-fit-add').disabled = c.fit.length >= limit('calibration_fields');
}

/** the start values and the default bounds they give, in place (a slider drag rebuilds no row) */
function updateFitNominals() {
  for (const tr of $('#cal-fit tbody').querySelectorAll('tr')) {
    const name = tr.dataset.field, d = defaultBounds(name);
    tr.querySelector('.nom').textContent = fmtNum(S.state.params[name], 6);
    tr.querySelector('.fit-min').placeholder = fmtNum(d.min, 4);
    tr.querySelector('.fit-max').placeholder = fmtNum(d.max, 4);
  }
}

function writeInputs() {
  const c = view().calibrate;
  $('#cal-source').value = c.dataset || 'file';
  setValue('#cal-name', c.name);
  setValue('#cal-starts', c.starts);
  setValue('#cal-seed', c.seed);
  for (const e of [$('#cal-text'), $('#cal-file'), $('#cal-name')]) e.disabled = !!c.dataset;
  renderFitRows();
}

/** the fit inputs into the view; false when one is invalid (marked inline, Fit disabled) */
function read() {
  const c = view().calibrate;
  let ok = true;
  for (const tr of $('#cal-fit tbody').querySelectorAll('tr')) {
    const r = c.fit[Number(tr.dataset.row)];
    const name = tr.querySelector('.fit-field').value;
    if (name !== r.field) { Object.assign(r, { field: name, min: null, max: null }); continue; }
    const box = (cls) => tr.querySelector(cls);
    const num = (cls) => (box(cls).value.trim() === '' ? (flag(box(cls), null), undefined) : readNumber(box(cls), field(name)));
    const lo = num('.fit-min'), hi = num('.fit-max');
    if (lo === null || hi === null) { ok = false; continue; }
    const d = defaultBounds(name);
    if ((hi ?? d.max) <= (lo ?? d.min)) { flag(box('.fit-max'), `must be above “from” (${fmtNum(lo ?? d.min, 6)})`); ok = false; continue; }
    r.min = lo ?? null; r.max = hi ?? null;
  }
  const used = c.fit.map((r) => r.field);
  if (new Set(used).size !== used.length) { ok = false; message('#cal-error', 'a field is listed twice'); }
  const starts = readNumber('#cal-starts', reqField('calibrations', 'starts'), { integer: true });
  if (starts !== null) c.starts = starts; else ok = false;
  const seed = readNumber('#cal-seed', reqField('calibrations', 'seed'), { integer: true });
  if (seed !== null) c.seed = seed; else ok = false;
  c.name = $('#cal-name').value.trim() || 'measurements';
  const hasData = !!c.dataset || $('#cal-text').value.trim() !== '';
  const refused = cal.refusedKey !== null && cal.refusedKey === JSON.stringify(dataPart());
  runnable('#cal-run', ok && hasData && !refused, !hasData ? 'give measurements first'
    : refused ? 'the preview found errors in the measurements: fix them first' : 'fix the marked inputs first');
  app.syncURL();
  return ok && hasData;
}

async function preview() {
  const body = dataPart();
  const key = JSON.stringify(body);
  if (cal.previewKey === key && cal.preview) return true;
  message('#cal-error', '');
  try {
    cal.preview = await postJSON('/api/calibrations/preview', body);
    cal.previewKey = key;
    cal.refusedKey = null;
    renderPreview($('#cal-preview-out'), cal.preview, null);
    read(); // Fit follows a clean preview
    return true;
  } catch (err) {
    cal.preview = null; cal.previewKey = null;
    cal.refusedKey = key; // no Fit until these measurements preview clean
    message('#cal-error', err.message); // the API's own words (e.g. the missing column)
    renderPreview($('#cal-preview-out'), null, err.detail || [], err.more || 0);
    read();
    return false;
  }
}

function setRunning(on) {
  $('#cal-cancel').disabled = !on;
  $('#cal-run').disabled = on;
  $('#calibrate-panel').dataset.runState = on ? 'running' : (cal.run && cal.run.status) || '';
}

async function runFit() {
  if (!read()) return;
  if (S.invalid) { message('#cal-error', 'The scenario has an invalid input (see the parameter panel); the fit starts from a valid scenario.'); return; }
  if (!(await preview())) return;
  const c = view().calibrate;
  const body = { ...scenarioBody(), ...dataPart(), fit: c.fit.map((r) => ({ field: r.field, ...(r.min !== null ? { min: r.min } : {}), ...(r.max !== null ? { max: r.max } : {}) })),
    starts: c.starts, seed: c.seed };
  cal.result = null;
  cal.name = c.dataset || cal.preview.name || c.name;
  drawResult();
  busy('#cal-progress', 'starting…');
  setRunning(true);
  try {
    const r = await ch.run('/api/calibrations', { body, retryAfter: true, onWait: (ms) => busy('#cal-progress', `server busy, retrying in ${(ms / 1000).toFixed(0)} s…`) });
    if (r === undefined) return;
    cal.run = { id: r.id, status: 'running', best: {} };
    await follow(cal.run, c.starts);
  } catch (err) {
    progress('#cal-progress', null, 'failed');
    message('#cal-error', `fit: ${errText(err)}`);
    if (cal.run) cal.run.status = 'failed';
  } finally {
    setRunning(false);
  }
}

/** the fit's NDJSON stream: the best χ² per start so far; the stored result once done */
async function follow(run, starts) {
  let last = null;
  const ok = await ch.run(`/api/calibrations/${encodeURIComponent(run.id)}/stream`, { onLine: (line) => {
    last = line;
    if (line.kind !== 'progress') return;
    const prev = run.best[line.start];
    run.best[line.start] = prev === undefined ? line.chi_square : Math.min(prev, line.chi_square);
    progress('#cal-progress', Math.min(1, line.start / starts), `start ${line.start + 1} / ${starts}, iteration ${line.iteration}`);
    $('#cal-starts-out').textContent = `χ² per start: ${Object.entries(run.best).map(([k, v]) => `#${Number(k) + 1}: ${fmtNum(v, 4)}`).join(' · ')}`;
  } });
  if (ok === undefined) return;
  run.status = last ? last.kind : 'failed';
  if (run.status !== 'done') {
    progress('#cal-progress', null, run.status);
    if (run.status === 'failed') message('#cal-error', `fit failed: ${(last && (last.error || last.message)) || 'the stream ended early'}`);
    return;
  }
  const got = await ch.run(`/api/calibrations/${encodeURIComponent(run.id)}`);
  if (got === undefined) return;
  cal.result = got.result;
  progress('#cal-progress', 1, `done: χ² ${fmtNum(got.result.chi_square, 4)}`);
  drawResult();
  dispatch('ff:calibrated', { id: run.id });
}

async function cancelFit() {
  if (!cal.run || cal.run.status !== 'running') return;
  $('#cal-cancel').disabled = true;
  try { await postJSON(`/api/calibrations/${encodeURIComponent(cal.run.id)}/cancel`, {}); } catch (err) { message('#cal-error', `cancel: ${errText(err)}`); }
}

/** the fitted fields into the scenario, each marked "calibrated: to <data set> (value ± stderr)" */
function apply() {
  const res = cal.result;
  if (!res) return;
  const values = {};
  for (const [name, f] of Object.entries(res.fitted)) {
    values[name] = f.value;
    const unit = fieldUnit(name) && fieldUnit(name) !== '-' ? ` ${fieldUnit(name)}` : '';
    // the calibration's id: its stored record holds the data set, so a share link carries both
    view().provenance[name] = { value: f.value, calibration: cal.run.id,
      text: `calibrated: to ${cal.name} (${fmtNum(f.value, 6)} ± ${f.stderr === null ? '—' : fmtNum(f.stderr, 3)}${unit})` };
  }
  app.setParams(values);
  $('#cal-apply').textContent = 'Applied';
}

function drawResult() {
  const res = cal.result;
  $('#cal-apply').disabled = !res;
  $('#cal-apply').textContent = 'Apply';
  $('#cal-summary').innerHTML = res ? `χ² ${fmtNum(res.start_chi_square, 5)} → <b>${fmtNum(res.chi_square, 5)}</b>, reduced ${fmtNum(res.reduced_chi_square, 4)} (${res.degrees_of_freedom} degrees of freedom), data set “${cal.name}”`
    : '<span class="muted">Preview the measurements, choose the fields, then fit.</span>';
  warningsList($('#cal-warnings'), res ? res.warnings : []);
  renderFitted($('#cal-params'), res);
  renderRows($('#cal-rows'), res);
  return Promise.all([plotFit($('#plot-cal-fit'), res), plotCorrelation($('#plot-cal-corr'), res)]);
}

async function loadFile(file) {
  if (file.size > limit('upload_bytes')) { message('#cal-error', `${file.name}: ${file.size} bytes, above the upload limit of ${limit('upload_bytes')} bytes`); return; }
  $('#cal-text').value = await file.text();
  view().calibrate.name = file.name.replace(/\.(csv|json)$/i, '');
  setValue('#cal-name', view().calibrate.name);
  read();
  await preview();
}

function init() {
  $('#calibrate-panel').innerHTML = CALIBRATE_HTML;
  const meas = schema().measurements;
  for (const name of meas.builtin_datasets) $('#cal-source').append(option(name, `built-in: ${name}`));
  $('#cal-columns').textContent = `columns ${meas.columns.required.join(', ')} (optional ${meas.columns.optional.join(', ')}); conditions ${meas.conditions.join(', ')}`;
  $('#cal-text').placeholder = `${meas.columns.required.join(',')},sigma\n…  (paste CSV or JSON rows, or drop a file here)`;
  $('#cal-source').addEventListener('change', (e) => { view().calibrate.dataset = e.target.value === 'file' ? '' : e.target.value; writeInputs(); read(); preview(); });
  $('#cal-file').addEventListener('change', (e) => { if (e.target.files[0]) loadFile(e.target.files[0]); });
  const text = $('#cal-text');
  text.addEventListener('dragover', (e) => { e.preventDefault(); text.classList.add('drop'); });
  text.addEventListener('dragleave', () => text.classList.remove('drop'));
  text.addEventListener('drop', (e) => { e.preventDefault(); text.classList.remove('drop'); if (e.dataTransfer.files[0]) loadFile(e.dataTransfer.files[0]); });
  text.addEventListener('input', read);
  $('#cal-preview').addEventListener('click', () => { read(); preview(); });
  for (const id of ['#cal-starts', '#cal-seed', '#cal-name']) $(id).addEventListener('change', read);
  $('#cal-fit tbody').addEventListener('change', () => { read(); renderFitRows(); });
  $('#cal-fit tbody').addEventListener('click', (e) => {
    if (!e.target.closest('.fit-rm')) return;
    view().calibrate.fit.splice(Number(e.target.closest('tr').dataset.row), 1);
    renderFitRows(); read();
  });
  $('#cal-fit-add').addEventListener('click', () => {
    const c = view().calibrate;
    const next = numericFields().find((f) => !c.fit.some((r) => r.field === f));
    if (next && c.fit.length < limit('calibration_fields')) c.fit.push({ field: next, min: null, max: null });
    renderFitRows(); read();
  });
  $('#cal-run').addEventListener('click', runFit);
  $('#cal-cancel').addEventListener('click', cancelFit);
  $('#cal-apply').addEventListener('click', apply);
}

export default {
  id: 'calibrate',
  init,
  writeInputs,
  onParams: updateFitNominals,
  onSolved() { return false; },
  onShow() { read(); app.invalidate('calibrate'); },
  draw: drawResult,
};
