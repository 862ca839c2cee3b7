// Design assistant tab (/api/studies, kinds "sobol" and "optimize"): which inputs drive a metric (Sobol
// indices with intervals, tornado) and which design meets the targets (best design, constraints, Apply,
// share link; for two objectives the Pareto front, whose click loads a point).

import { $, busy, dispatch, errText, message, progress } from '../lib/dom.js';
import { Channel, postJSON } from '../lib/request.js';
import { appURL } from '../lib/url.js';
import { S, view } from '../lib/store.js';
import { app } from '../lib/app.js';
import { ASSISTANT_HTML } from './assistant-html.js';
import { editRows, onAssistantInput, optimizeBody, readAssistant, sobolBody, updateAssistantNominals, writeAssistantInputs } from './assistant-inputs.js';
import { negativeS1Note, plotFront, plotHistory, plotSobol, plotTornado, renderConstraints, renderDiff } from './assistant-view.js';

/** one study kind's run: its channel, element ids and the result shown */
const RUNS = {
  sobol: { ch: new Channel('sobol'), pre: 'sob', id: null, status: '', result: null },
  optimize: { ch: new Channel('optimize'), pre: 'opt', id: null, status: '', result: null },
};

function setStatus(run, status) {
  run.status = status;
  $(`#${run.pre}-cancel`).disabled = status !== 'running';
  $('#assistant-panel').dataset[`${run.pre}Status`] = status;
}

/** start a study of the kind, follow its progress, then fetch its stored result */
async function runStudy(kind, meetTargets = false) {
  const valid = readAssistant();
  if (!valid[kind === 'sobol' ? 'sobol' : 'opt']) return;
  const run = RUNS[kind];
  const err = `#${run.pre}-error`;
  if (S.invalid) { message(err, 'The scenario has an invalid input (see the parameter panel); the study runs around a valid scenario.'); return; }
  message(err, '');
  run.result = null;
  draw();
  busy(`#${run.pre}-progress`, 'starting…');
  $(`#${run.pre}-run`).disabled = true;
  if (kind === 'optimize') $('#opt-meet').disabled = true;
  try {
    const r = await run.ch.run('/api/studies', { body: kind === 'sobol' ? sobolBody() : optimizeBody(meetTargets), retryAfter: true,
      onWait: (ms) => busy(`#${run.pre}-progress`, `two studies are running on the server; retrying in ${(ms / 1000).toFixed(0)} s…`) });
    if (r === undefined) return;
    run.id = r.id;
    setStatus(run, 'running');
    await follow(run, r.total);
  } catch (e) {
    progress(`#${run.pre}-progress`, null, 'failed');
    message(err, `${kind}: ${errText(e)}`);
    setStatus(run, 'failed');
  } finally {
    $(`#${run.pre}-run`).disabled = false;
    if (kind === 'optimize') $('#opt-meet').disabled = false;
    readAssistant();
  }
}

async function follow(run, total) {
  let last = null;
  const ok = await run.ch.run(`/api/studies/${encodeURIComponent(run.id)}/stream`, { onLine: (line) => {
    if (line.kind !== 'progress') return;
    last = line;
    progress(`#${run.pre}-progress`, line.status === 'running' ? line.done / (line.total || total) : 1, `${line.done} / ${line.total || total} model runs`);
  } });
  if (ok === undefined) return;
  const got = await run.ch.run(`/api/studies/${encodeURIComponent(run.id)}`);
  if (got === undefined) return;
  setStatus(run, got.status);
  if (got.status !== 'done') {
    progress(`#${run.pre}-progress`, null, got.status);
    if (got.status === 'failed') message(`#${run.pre}-error`, `study failed: ${got.error || (last && last.error) || 'the stream ended early'}`);
    return;
  }
  run.result = got;
  progress(`#${run.pre}-progress`, 1, `${got.done} model runs`);
  draw();
  dispatch('ff:assistant', { kind: run === RUNS.sobol ? 'sobol' : 'optimize', id: run.id });
}

async function cancel(run) {
  if (run.status !== 'running') return;
  $(`#${run.pre}-cancel`).disabled = true;
  try { await postJSON(`/api/studies/${encodeURIComponent(run.id)}/cancel`, {}); } catch (e) { message(`#${run.pre}-error`, `cancel: ${errText(e)}`); }
}

/** the fields of a suggested design that differ from the current scenario (speed moved as the same machine by the server) */
function load(params) {
  const changed = Object.fromEntries(Object.entries(params).filter(([k, v]) => k in S.state.params && S.state.params[k] !== v));
  if (Object.keys(changed).length) app.setParams(changed);
}

function drawSobol() {
  const res = RUNS.sobol.result;
  const metric = view().assistant.sobol.metric;
  const s = res && res.sobol;
  $('#sob-summary').textContent = s ? `N = ${s.n_base}: ${s.valid} of ${s.n_samples} runs valid${s.blocks_dropped ? `, ${s.blocks_dropped} sample blocks with a refused run dropped` : ''}`
    + `${s.refused && s.refused.length ? `; refused: ${s.refused.length}` : ''}. Bars: S1 and ST, whiskers: bootstrap confidence intervals.${negativeS1Note(s, metric)}` : '';
  return Promise.all([plotSobol($('#plot-sobol'), s, metric), plotTornado($('#plot-tornado'), res && res.tornado, metric)]);
}

function drawOpt() {
  const res = RUNS.optimize.result && RUNS.optimize.result.optimize;
  $('#opt-message').innerHTML = '';
  $('#opt-message').append(res ? `${res.feasible ? 'Feasible' : 'Not feasible'}: ${res.message}` : 'Choose the fields to vary, the objective and the constraints, then optimise.');
  $('#opt-message').classList.toggle('bad-text', !!res && !res.feasible);
  const link = $('#opt-link');
  link.hidden = !(res && res.url);
  if (res && res.url) { link.href = appURL(res.url); link.textContent = `share link ${appURL(res.url)}`; }
  const differs = res && Object.entries(res.params).some(([k, v]) => k in S.state.params && S.state.params[k] !== v);
  $('#opt-apply').disabled = !differs;
  $('#opt-apply').textContent = res && !differs ? 'Applied' : 'Apply';
  renderDiff($('#opt-diff'), res, S.state.params);
  renderConstraints($('#opt-cons-out'), res);
  return Promise.all([plotFront($('#plot-front'), res), plotHistory($('#plot-opt-history'), res)]);
}

function draw() { return Promise.all([drawSobol(), drawOpt()]); }

function init() {
  $('#assistant-panel').innerHTML = ASSISTANT_HTML;
  const panel = $('#assistant-panel');
  panel.addEventListener('change', (e) => {
    if (e.target.id === 'sob-metric') { view().assistant.sobol.metric = e.target.value; app.syncURL(); drawSobol(); return; }
    if (e.target.matches('input, select')) onAssistantInput();
  });
  $('#sob-fields tbody').addEventListener('click', (e) => { if (e.target.closest('.rm')) editRows('sobol', Number(e.target.closest('tr').dataset.row)); });
  $('#opt-vary tbody').addEventListener('click', (e) => { if (e.target.closest('.rm')) editRows('vary', Number(e.target.closest('tr').dataset.row)); });
  $('#opt-constraints tbody').addEventListener('click', (e) => { if (e.target.closest('.rm')) editRows('constraint', Number(e.target.closest('tr').dataset.row)); });
  $('#sob-add').addEventListener('click', () => editRows('sobol'));
  $('#opt-vary-add').addEventListener('click', () => editRows('vary'));
  $('#opt-con-add').addEventListener('click', () => editRows('constraint'));
  $('#sob-run').addEventListener('click', () => runStudy('sobol'));
  $('#opt-run').addEventListener('click', () => runStudy('optimize'));
  $('#opt-meet').addEventListener('click', () => runStudy('optimize', true));
  $('#sob-cancel').addEventListener('click', () => cancel(RUNS.sobol));
  $('#opt-cancel').addEventListener('click', () => cancel(RUNS.optimize));
  $('#opt-apply').addEventListener('click', () => { const res = RUNS.optimize.result; if (res) load(res.optimize.params); });
  const front = $('#plot-front');
  plotFront(front, null).then(() => front.on('plotly_click', (ev) => {
    const pt = ev && ev.points && ev.points.find((p) => p.data && p.data.uid === 'opt-front');
    const res = RUNS.optimize.result;
    if (pt && res) load(res.optimize.front[pt.customdata].params);
  }));
}

export default {
  id: 'assistant',
  init,
  writeInputs: writeAssistantInputs,
  onParams: updateAssistantNominals,
  onSolved() { return RUNS.optimize.result !== null; }, // the diff follows the current design
  onShow() { app.invalidate('assistant'); },
  draw,
};
