// Run-up / run-down tab (/api/runup): a linear speed ramp integrated in time, on request; a busy
// server (503) is retried after its Retry-After; a result for other inputs is marked stale.

import { $, busy, dispatch, errText, message, progress } from '../lib/dom.js';
import { readNumber, runnable, setValue } from '../lib/inputs.js';
import { Channel } from '../lib/request.js';
import { reqField } from '../lib/schema.js';
import { S, units, view } from '../lib/store.js';
import { app, scenarioBody } from '../lib/app.js';
import { tableButton } from '../lib/export.js';
import { renderRunupPeaks, runupTables } from '../ui/checks.js';
import { plotRunup } from '../plots/freq.js';

const ch = new Channel('runup');
let asked = false;
let clock = null;
let runs = 0;

function runupBody() {
  const r = view().runup;
  return { ...scenarioBody(), ramp_time_s: r.ramp_time_s, settle_time_s: r.settle_time_s, direction: r.direction, with_impact: r.with_impact, points: r.points };
}

function updateStale() {
  const stale = !!(S.runup && S.runup.key !== JSON.stringify(runupBody()));
  $('#runup-stale').hidden = !stale;
  $('#plot-runup').closest('.card').classList.toggle('stale', stale);
}

async function run() {
  const runId = ++runs;
  const body = runupBody();
  const key = JSON.stringify(body);
  view().runup.ran = true;
  asked = true;
  app.syncURL();
  const t0 = performance.now();
  message('#runup-error', '');
  let note = '';
  const what = `${body.direction === 'up' ? 'run-up' : 'run-down'}${body.with_impact ? ' with impact' : ''}`;
  const tick = () => busy('#runup-progress', `computing ${what}… ${((performance.now() - t0) / 1000).toFixed(1)} s${note}`);
  clearInterval(clock);
  tick();
  clock = setInterval(tick, 200);
  $('#ru-run').textContent = 'Restart';
  try {
    const res = await ch.run('/api/runup', { body, retryAfter: true,
      onWait: (ms, k) => { note = ` · server busy, retry ${k} in ${(ms / 1000).toFixed(0)} s`; tick(); } });
    if (res === undefined) return;
    S.runup = { key, body, res };
    progress('#runup-progress', 1, `${res.t_s.length} samples in ${((performance.now() - t0) / 1000).toFixed(1)} s`);
    app.invalidate('runup');
    dispatch('ff:runup', { key });
  } catch (err) {
    progress('#runup-progress', null, 'failed');
    message('#runup-error', `run-up: ${err.status === 503 ? 'the server stayed busy; try again' : errText(err)}`);
  } finally {
    if (runId === runs) { clearInterval(clock); $('#ru-run').textContent = 'Run'; }
  }
}

function read() {
  const r = view().runup;
  r.direction = $('#ru-direction').value === 'down' ? 'down' : 'up';
  const ramp = readNumber('#ru-ramp', reqField('runup', 'ramp_time_s'));
  if (ramp !== null) r.ramp_time_s = ramp;
  const settle = readNumber('#ru-settle', reqField('runup', 'settle_time_s'));
  if (settle !== null) r.settle_time_s = settle;
  r.with_impact = $('#ru-impact').checked;
  const ok = ramp !== null && settle !== null;
  runnable('#ru-run', ok);
  app.syncURL();
  updateStale();
  return ok;
}

export default {
  id: 'runup',
  init() {
    for (const id of ['#ru-direction', '#ru-ramp', '#ru-settle', '#ru-impact']) $(id).addEventListener('change', read);
    $('#ru-run').addEventListener('click', () => { if (read()) run(); });
    tableButton($('#runup-csv-peaks'), 'flipflow-runup-peaks', () => (S.runup ? runupTables(S.runup.res, units()) : 'run first: the peaks CSV holds its peaks'));
  },
  writeInputs() {
    const r = view().runup;
    $('#ru-direction').value = r.direction;
    setValue('#ru-ramp', r.ramp_time_s);
    setValue('#ru-settle', r.settle_time_s);
    $('#ru-impact').checked = r.with_impact;
  },
  onSolved() { updateStale(); return true; },
  /** a restored view that had run: run once when the tab is shown */
  onShow() { if (view().runup.ran && !S.runup && !asked && S.res) run(); },
  draw() {
    const ru = S.runup && S.runup.res;
    renderRunupPeaks($('#runup-peaks'), ru, units());
    updateStale();
    return plotRunup($('#plot-runup'), ru, units(), S.res && S.res.natural_frequencies_hz);
  },
};
