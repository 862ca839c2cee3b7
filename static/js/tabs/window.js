// Operating-window tab (/api/window): speeds where the amplitudes with impact meet the limits, away
// from resonance; "Use this speed" moves the operating speed there.

import { $, $$, busy, dispatch, errText, message, progress } from '../lib/dom.js';
import { flag, ordered, readNumber, runnable, setValue } from '../lib/inputs.js';
import { Channel, enqueueHeavy } from '../lib/request.js';
import { reqField } from '../lib/schema.js';
import { S, units, view } from '../lib/store.js';
import { app, scenarioBody } from '../lib/app.js';
import { tableButton } from '../lib/export.js';
import { fmtNum, fromPercent, toPercent } from '../lib/units.js';
import { windowSummary, windowTables } from '../ui/checks.js';
import { targetsBody } from '../ui/targets.js';
import { plotWindow } from '../plots/freq.js';

const ch = new Channel('window');
let askedKey = null;
const NAMES = ['f_min_hz', 'f_max_hz', 'n_points', 'main_amplitude_min_mm', 'main_amplitude_max_mm', 'relative_amplitude_max_mm', 'resonance_margin'];

const FROM_TARGETS = ['main_amplitude_min_mm', 'main_amplitude_max_mm', 'relative_amplitude_max_mm', 'resonance_margin'];

/** the request: an amplitude limit or margin left empty (null) comes from the design targets the body carries */
function windowBody() {
  const w = view().window;
  return { ...scenarioBody(), ...Object.fromEntries(NAMES.map((k) => [k, w[k]])), ...targetsBody() };
}

/** an input that may stay empty: null (from the targets), else the number, or undefined when invalid */
function readOptional(sel, meta, opts) {
  const input = $(sel);
  if (input.value.trim() === '') { flag(input, null); return null; }
  const v = readNumber(input, meta, opts);
  return v === null ? undefined : v;
}

/** the placeholders of the empty limits: the values the last window used (the targets'), in the units shown */
function placeholders() {
  const u = units();
  const lim = S.window && S.window.res && S.window.res.limits;
  const shown = { main_amplitude_min_mm: (v) => u.lenAmpl(v), main_amplitude_max_mm: (v) => u.lenAmpl(v),
    relative_amplitude_max_mm: (v) => u.lenAmpl(v), resonance_margin: toPercent };
  const ids = { main_amplitude_min_mm: '#win-amin', main_amplitude_max_mm: '#win-amax', relative_amplitude_max_mm: '#win-rel', resonance_margin: '#win-margin' };
  for (const k of FROM_TARGETS) $(ids[k]).placeholder = lim ? `${fmtNum(shown[k](lim[k]), 4)} (targets)` : 'from the targets';
}

/** the window result when it belongs to the current inputs, else null */
export function currentWindow() {
  const w = S.window;
  return w && w.key === JSON.stringify(windowBody()) ? w.res : null;
}

async function ensure(force = false) {
  const body = windowBody();
  const key = JSON.stringify(body);
  if (!force && askedKey === key) return;
  askedKey = key;
  await enqueueHeavy(ch, async () => {
    const t0 = performance.now();
    message('#window-error', '');
    busy('#window-progress', `scanning ${body.n_points} speeds…`);
    try {
      const res = await ch.run('/api/window', { body, onWait: (ms) => busy('#window-progress', `server busy, retrying in ${(ms / 1000).toFixed(1)} s…`) });
      if (res === undefined) return;
      S.window = { key, body, res };
      placeholders();
      progress('#window-progress', 1, `${res.f_hz.length} speeds in ${((performance.now() - t0) / 1000).toFixed(2)} s`);
      app.invalidate('window');
      app.invalidate('sweep');
      dispatch('ff:window', { key });
    } catch (err) {
      askedKey = null;
      progress('#window-progress', null, 'failed');
      message('#window-error', `operating window: ${errText(err)}`);
    }
  });
}

function writeInputs() {
  const u = units();
  const w = view().window;
  setValue('#win-fmin', u.freq_(w.f_min_hz));
  setValue('#win-fmax', u.freq_(w.f_max_hz));
  setValue('#win-n', w.n_points);
  const opt = (v, f) => (v === null ? null : f(v));
  setValue('#win-amin', opt(w.main_amplitude_min_mm, (v) => u.lenAmpl(v)));
  setValue('#win-amax', opt(w.main_amplitude_max_mm, (v) => u.lenAmpl(v)));
  setValue('#win-rel', opt(w.relative_amplitude_max_mm, (v) => u.lenAmpl(v)));
  setValue('#win-margin', opt(w.resonance_margin, toPercent));
  placeholders();
  for (const e of $$('.amp-unit')) e.textContent = `${u.lenLabel} ${u.ampShort}`;
}

/** the inputs into the view; false when one is invalid (it says why, Compute is disabled) */
function read() {
  const u = units();
  const w = view().window;
  const r = (name) => reqField('window', name);
  const hz = { toShown: (f) => u.freq_(f) };
  const amp = { toShown: (mm) => u.lenAmpl(mm) };
  const fmin = readNumber('#win-fmin', r('f_min_hz'), hz);
  const fmax = readNumber('#win-fmax', r('f_max_hz'), hz);
  const range = ordered(fmin, fmax, '#win-fmax');
  if (range) { w.f_min_hz = u.freqToHz(fmin); w.f_max_hz = u.freqToHz(fmax); }
  const n = readNumber('#win-n', r('n_points'), { integer: true });
  if (n !== null) w.n_points = n;
  const toMm = (v) => (v === null ? null : u.amplToMm(v));
  const amin = readOptional('#win-amin', r('main_amplitude_min_mm'), amp);
  const amax = readOptional('#win-amax', r('main_amplitude_max_mm'), amp);
  let band = amin !== undefined && amax !== undefined;
  if (band && amin !== null && amax !== null && amax < amin) { flag('#win-amax', `must not be below “from” (${fmtNum(amin, 6)})`); band = false; }
  if (band) { w.main_amplitude_min_mm = toMm(amin); w.main_amplitude_max_mm = toMm(amax); }
  const rel = readOptional('#win-rel', r('relative_amplitude_max_mm'), amp);
  if (rel !== undefined) w.relative_amplitude_max_mm = toMm(rel);
  const m = readOptional('#win-margin', r('resonance_margin'), { toShown: toPercent });
  if (m !== undefined) w.resonance_margin = m === null ? null : fromPercent(m);
  const ok = range && n !== null && band && rel !== undefined && m !== undefined;
  runnable('#win-run', ok);
  app.syncURL();
  return ok;
}

function useSpeed() {
  const cur = currentWindow();
  if (cur && cur.recommended_rpm) app.moveSpeed(cur.recommended_rpm); // the window scanned the same machine at each speed
}

export default {
  id: 'window',
  init() {
    for (const id of ['#win-fmin', '#win-fmax', '#win-n', '#win-amin', '#win-amax', '#win-rel', '#win-margin']) {
      $(id).addEventListener('change', () => { if (read() && view().window.ran) ensure(); else app.invalidate('window'); });
    }
    $('#win-run').addEventListener('click', () => {
      if (!read()) return;
      view().window.ran = true;
      app.syncURL();
      ensure(true);
    });
    $('#window-use').addEventListener('click', useSpeed);
    tableButton($('#window-csv-table'), 'flipflow-window-table', () => (S.window ? windowTables(S.window.res, units())
      : 'compute the window first: the table CSV holds its speeds'));
  },
  writeInputs,
  onSolved() { return true; }, // the operating-speed line and the button follow n
  settle() { if (view().window.ran) ensure(); },
  draw() {
    const u = units();
    const held = S.window;
    const win = held && held.res;
    const cur = currentWindow();
    $('#window-summary').innerHTML = win ? windowSummary(win, u) + (cur ? '' : ' <span class="stale-note">for earlier inputs — recomputing</span>')
      : '<span class="muted">Set the speed range and the limits, then compute.</span>';
    const rec = cur && cur.recommended_rpm;
    const btn = $('#window-use');
    const invalid = $('#win-run').dataset.invalid === '1';
    btn.disabled = invalid || !rec || rec === S.state.params.speed_rpm;
    btn.textContent = rec && rec === S.state.params.speed_rpm ? 'Operating at this speed' : 'Use this speed';
    return plotWindow($('#plot-window'), win, u, win ? win.limits : view().window, S.res && S.res.operating_frequency_hz); // the limits the window used
  },
};
