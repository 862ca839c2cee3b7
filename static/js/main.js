// flipflow dashboard: state, request sequencing and rendering.
//
// Live path: a slider `input` -> /api/solve (at most one request in flight, the newest input
// sent as soon as the previous reply is in) -> headline tables + steady-state plots.
// Heavy path: once the inputs settle, /api/sweep and /api/time stream (NDJSON) into their plots;
// every stream is cancelled by a newer one (AbortController) and sequence-checked before drawing.
// Design tools beyond the paper: the solve carries the design-check inputs (view.checks) and its
// design_checks feed the "Design checks" tab; /api/window runs with the heavy streams once computed;
// /api/runup runs on request (seconds; 503 busy answers are retried after Retry-After); /api/springs
// is cheap and follows its inputs.
// Design-space studies (/api/studies) start on request, stream their progress (GET NDJSON) into the map or the
// histograms, and are reopened by id (view.space.id, ?study=<id>). The 3D view (viser) gets one page token per
// page load; every accepted solve posts its scenario to /api/viewer/scene for that token.

import { Channel, getJSON, getNDJSON, isAbort, postJSON, postNDJSON } from './api.js';
import { download, downloadCSV, downloadJSON, downloadPNG } from './export.js';
import { ParamPanel } from './params.js';
import { checksCSV, checksSummary, mergeWarnings, renderIndicators, renderResonance, renderRunupPeaks, renderSprings, springsCSV,
  windowCSV, windowSummary } from './checks.js';
import { plotForce, plotPeriod, plotRunup, plotSpaceHist, plotSpaceMap, plotStudy, plotSweep, plotTrajectory, plotTransient, plotWindow } from './plots.js';
import { DEFAULT_VIEW, clone, decodeHash, encodeHash, mergeView, paramDiff } from './state.js';
import { renderDiff, renderHeadline, renderKeyFigures, renderModes, renderWarnings } from './tables.js';
import { METRICS, MAX_SAMPLES, defaultLimit, fmtMetric, gridAxes, gridIndex, gridTotal, linspace, mcFields, meets, metricInfo, percentilesOf,
  renderPercentiles, rowsOfSpec, studyCSV as spaceCSV, toDisplay } from './studies.js';
import { DOFS, DOF_LABEL, LINEAR_DOFS, Units, fmtNum, fmtPct, parseDescription } from './units.js';

/* global Plotly */
const $ = (sel) => document.querySelector(sel);
const $$ = (sel) => [...document.querySelectorAll(sel)];

const SOLVE_MIN_INTERVAL_MS = 30; // live throttle while a slider is dragged
const SETTLE_MS = 350; // heavy requests run this long after the last change
const F_MIN_HZ = 0.1; // sweep and study frequency bounds, as app/schemas.py
const F_MAX_HZ = 200;

const S = {
  presets: null, byName: {}, fields: {},
  state: { preset: null, params: {}, view: clone(DEFAULT_VIEW) },
  res: null, sweep: null, time: null, study: null,
  window: null, runup: null, springs: null, // {key, body, res}
  space: null, // the design-space study shown: {id, kind, spec, total, done, status, metrics, samples, percentiles, final, ...}
  viewer: null, // {enabled, token, url, key, revision}: the 3D view of this page
  keys: { sweep: null, time: null, study: null, window: null, runup: null, springs: null },
  caseA: null, // {preset, params, solve, sweep, time, keys}
  dirty: new Set(),
  timing: {},
  inputSeq: 0, inputAt: 0,
};
const ch = { solve: new Channel(), sweep: new Channel(), time: new Channel(), study: new Channel(),
  window: new Channel(), runup: new Channel(), springs: new Channel(),
  solveA: new Channel(), sweepA: new Channel(), timeA: new Channel(), space: new Channel(), viewer: new Channel() };
let panel;

const units = () => new Units(S.state.view.units);
const presetParams = (name = S.state.preset) => S.byName[name].params;
const request = (preset, params) => ({ preset, params: paramDiff(params, presetParams(preset)) });

/** the design-check inputs of /api/solve; h from the spring designer when asked */
function checksBody() {
  const c = S.state.view.checks;
  return { resonance_margin: c.resonance_margin, rubber_height_m: c.use_spring_h ? S.state.view.springs.h_mm / 1000 : c.rubber_height_m,
    allowed_shear_strain: c.allowed_shear_strain, allowed_compression_strain: c.allowed_compression_strain };
}
const solveBody = (preset, params) => ({ ...request(preset, params), checks: checksBody() });

/* ------------------------------------------------------------------ status & errors */

function setStatus(key, text) {
  S.statusParts = S.statusParts || {};
  if (text) S.statusParts[key] = text; else delete S.statusParts[key];
  $('#status').textContent = Object.values(S.statusParts).join(' · ');
}

function showErrors(err, where = 'solve') {
  const detail = (err && err.detail && err.detail.length) ? err.detail : [{ field: 'request', reason: err.message || String(err) }];
  const rest = where === 'solve' ? panel.setErrors(detail) : detail;
  const banner = $('#global-error');
  if (rest.length) {
    banner.hidden = false;
    banner.textContent = `${where}: ` + rest.map((e) => (e.field && e.field !== 'request' ? `${e.field}: ${e.reason}` : e.reason)).join('; ');
  } else if (where === 'solve') {
    banner.hidden = false;
    banner.textContent = `Invalid input — see the highlighted field${detail.length > 1 ? 's' : ''}. The results below are for the last valid input.`;
  }
  if (where === 'solve') $('#summary').classList.add('stale');
}

function clearErrors() {
  panel.setErrors([]);
  $('#global-error').hidden = true;
  $('#summary').classList.remove('stale');
}

function progress(id, frac, text) {
  const p = $(id);
  p.classList.remove('busy');
  p.classList.toggle('active', frac !== null && frac < 1);
  p.querySelector('.bar').style.width = `${Math.round(100 * (frac || 0))}%`;
  p.querySelector('.ptext').textContent = text || '';
}

/** an indeterminate progress bar with a spinner, for single replies that take a while */
function busy(id, text) {
  const p = $(id);
  p.classList.add('busy');
  const t = p.querySelector('.ptext');
  t.textContent = '';
  const s = document.createElement('span');
  s.className = 'spin';
  t.append(s, text);
}

/* ------------------------------------------------------------------ URL state */

let urlTimer = null;
function syncURL() {
  clearTimeout(urlTimer);
  urlTimer = setTimeout(() => {
    const view = { ...S.state.view, caseA: S.caseA ? { preset: S.caseA.preset, params: paramDiff(S.caseA.params, presetParams(S.caseA.preset)) } : null };
    S.state.view.caseA = view.caseA;
    history.replaceState(null, '', location.pathname + encodeHash({ ...S.state, view }, presetParams()));
  }, 120);
}

/* ------------------------------------------------------------------ solve (live) */

let solveInFlight = null;
let solveJob = null; // { key, covers } of the solve in flight: a repeat of the same body joins it
let drawnKey = null; // the body of the result on screen
let solvePending = false;
let solveTimer = null;
let lastSolveSent = 0;

function requestSolve(live) {
  S.inputSeq++;
  S.inputAt = performance.now();
  clearTimeout(solveTimer);
  if (live && solveInFlight) { solvePending = true; return; }
  const wait = live ? SOLVE_MIN_INTERVAL_MS - (performance.now() - lastSolveSent) : 0;
  if (wait > 0) solveTimer = setTimeout(runSolve, wait);
  else runSolve();
}

async function runSolve() {
  solvePending = false;
  const body = solveBody(S.state.preset, S.state.params);
  const key = JSON.stringify(body);
  // a slider's release repeats the value its last drag step sent: join that solve, or, when its
  // result is already on screen, just mark the input as rendered
  if (solveInFlight && solveJob.key === key) { solveJob.covers = S.inputSeq; return; }
  if (!solveInFlight && drawnKey === key && !S.invalid) { markRendered(S.inputSeq); return; }
  lastSolveSent = performance.now();
  const job = { key, covers: S.inputSeq };
  const t0 = S.inputAt;
  const tk = ch.solve.start();
  solveInFlight = tk;
  solveJob = job;
  drawnKey = null;
  try {
    const tReq = performance.now();
    const res = await postJSON('/api/solve', body, tk.signal);
    const solveMs = performance.now() - tReq;
    if (!tk.current()) return;
    S.res = res;
    S.invalid = false;
    clearErrors();
    scheduleViewerScene({ preset: body.preset, params: body.params });
    await renderSolve();
    drawnKey = key;
    const ms = performance.now() - t0;
    setStatus('solve', `solve ${solveMs.toFixed(0)} ms · update ${ms.toFixed(0)} ms`);
    window.__lastRender = { seq: job.covers, ms, solveMs, tablesMs: S.timing.tablesMs, plotsMs: S.timing.plotsMs };
    performance.mark(`ff-render-${job.covers}`);
    document.dispatchEvent(new CustomEvent('ff:rendered', { detail: { seq: job.covers, ms } }));
  } catch (err) {
    if (isAbort(err) || !tk.current()) return;
    S.invalid = err.status === 422;
    showErrors(err, 'solve');
    document.dispatchEvent(new CustomEvent('ff:error', { detail: { seq: job.covers, message: err.message } }));
  } finally {
    if (solveInFlight === tk) {
      solveInFlight = null;
      if (solvePending) requestSolveQueued();
    }
  }
}

/** the input up to `seq` is on screen (its solve body equals the one drawn) */
function markRendered(seq) {
  window.__lastRender = { ...(window.__lastRender || {}), seq };
  document.dispatchEvent(new CustomEvent('ff:rendered', { detail: { seq, ms: 0 } }));
}

function requestSolveQueued() {
  const wait = SOLVE_MIN_INTERVAL_MS - (performance.now() - lastSolveSent);
  if (wait > 0) solveTimer = setTimeout(runSolve, wait); else runSolve();
}

function activeTab() { return S.state.view.tab; }

async function renderSolve() {
  const res = S.res;
  if (!res) return;
  const u = units();
  const t0 = performance.now();
  renderWarnings($('#warnings'), mergeWarnings(res.warnings, res.design_checks && res.design_checks.warnings));
  renderKeyFigures($('#key-figures'), res, u);
  renderHeadline($('#headline'), res, u, S.caseA);
  renderModes($('#modes'), res, u, S.caseA, res.design_checks ? res.design_checks.limits.resonance_margin : 0.1);
  renderCompare();
  renderChecks();
  if (S.springs) { renderSprings($('#springs-out'), S.springs.res, S.state.params); updateSpringsApply(); }
  updateRunupStale();
  updateSpaceNominals();
  S.dirty.add('runup');
  S.dirty.add('window');
  if (activeTab() === 'window') drawWindow(); // the operating-speed line and the recommended-speed button follow n
  S.timing.tablesMs = performance.now() - t0;
  S.dirty.add('steady');
  const t1 = performance.now();
  if (activeTab() === 'steady') await drawSteady();
  S.timing.plotsMs = performance.now() - t1;
}

async function drawSteady() {
  if (!S.res) return;
  S.dirty.delete('steady');
  const u = units();
  const a = S.caseA && S.caseA.solve;
  await Promise.all([plotPeriod($('#plot-period'), S.res, u, a), plotForce($('#plot-force'), S.res, u, a), plotTrajectory($('#plot-traj'), S.res, u, a)]);
}

function renderCompare() {
  const on = !!(S.caseA && S.caseA.solve && S.res);
  $('#compare-panel').hidden = !on;
  $('#compare-bar').hidden = !S.caseA;
  $('#clear-a').hidden = !S.caseA;
  $('#pin-a').textContent = S.caseA ? 'Re-pin A' : 'Pin as A';
  if (!S.caseA) return;
  const changed = Object.keys(S.state.params).filter((k) => S.caseA.params[k] !== S.state.params[k]);
  $('#compare-bar').innerHTML = `<span class="case-tag case-A">A</span> pinned: preset <b>${S.caseA.preset}</b>` +
    `${changed.length ? ` · B differs in ${changed.length} input${changed.length > 1 ? 's' : ''}: ${changed.map((k) => `<code>${k}</code>`).join(', ')}` : ' · B = A (change inputs to compare)'}` +
    ' · A is drawn grey in every plot';
  if (on) renderDiff($('#diff'), S.caseA.solve, S.res, units(), S.caseA.params, S.state.params, S.fields);
}

/* ------------------------------------------------------------------ heavy streams */

let heavyTimer = null;
function scheduleHeavy(delay = SETTLE_MS) {
  clearTimeout(heavyTimer);
  heavyTimer = setTimeout(runHeavy, delay);
}

function runHeavy() {
  if (solveInFlight) { scheduleHeavy(50); return; } // wait for the solve: it validates the inputs
  if (S.invalid) return;
  const tab = activeTab();
  // the visible tab first, then the others (both are cheap on the server)
  const order = tab === 'transient' ? ['time', 'sweep'] : ['sweep', 'time'];
  for (const k of order) (k === 'sweep' ? ensureSweep : ensureTime)();
  if (tab === 'study' && S.state.view.study.ran) ensureStudy();
  if (S.state.view.window.ran) ensureWindow();
  if (S.caseA) { ensureSweepA(); ensureTimeA(); }
}

const sweepBody = (preset, params) => {
  const sw = S.state.view.sweep;
  return { ...request(preset, params), f_min_hz: sw.f_min_hz, f_max_hz: sw.f_max_hz, n_points: sw.n_points, with_impact: sw.with_impact,
    block: Math.max(10, Math.ceil(sw.n_points / 15)) };
};
const timeBody = (preset, params) => {
  const t = S.state.view.time;
  return { ...request(preset, params), duration_s: t.duration_s, samples_per_period: t.samples_per_period, chunk_points: 1500 };
};

let heavyChain = Promise.resolve();
/** heavy streams run one at a time; a newer request on the same channel cancels the running or queued one */
function enqueueHeavy(channel, run) {
  channel.abort();
  const gen = channel.seq;
  const p = heavyChain.then(() => (channel.seq === gen ? run() : null)).catch(() => {});
  heavyChain = p;
  return p;
}

const sleep = (ms) => new Promise((r) => setTimeout(r, ms));
/**
 * the server answers 503 when it is busy with other computations: wait and retry;
 * honourRetryAfter waits as long as its Retry-After header says, onWait(ms, attempt) reports it
 */
async function busyRetry(fn, signal, { honourRetryAfter = false, onWait = null } = {}) {
  for (let i = 0; ; i++) {
    try { return await fn(); } catch (err) {
      if (err.status !== 503 || i >= 8 || (signal && signal.aborted)) throw err;
      const ms = honourRetryAfter && err.retryAfterS ? err.retryAfterS * 1000 : 250 * (i + 1);
      if (onWait) onWait(ms, i + 1);
      await sleep(ms);
      if (signal && signal.aborted) throw err;
    }
  }
}

function emptySeries() { return Object.fromEntries(DOFS.map((d) => [d === 'phi' ? 'phi_rad' : `${d}_mm`, []])); }

function appendSeries(dst, src) {
  if (!src) return;
  for (const k of Object.keys(src)) { const a = dst[k] || (dst[k] = []); for (const v of src[k]) a.push(v); }
}

/** run a sweep stream into an accumulator; onUpdate(acc, frac) after each block */
async function streamSweep(channel, body, onUpdate) {
  const tk = channel.start();
  const acc = { f_hz: [], without_impact: emptySeries(), with_impact: body.with_impact ? emptySeries() : null,
    offset_with_impact: body.with_impact ? emptySeries() : null, natural_frequencies_hz: null, operating_frequency_hz: null, complete: false };
  await busyRetry(() => postNDJSON('/api/sweep', body, (line) => {
    if (!tk.current()) return;
    if (line.done) {
      acc.natural_frequencies_hz = line.natural_frequencies_hz;
      acc.operating_frequency_hz = line.operating_frequency_hz;
      acc.complete = true;
    } else {
      for (const f of line.f_hz) acc.f_hz.push(f);
      appendSeries(acc.without_impact, line.without_impact);
      if (acc.with_impact) { appendSeries(acc.with_impact, line.with_impact); appendSeries(acc.offset_with_impact, line.offset_with_impact); }
    }
    onUpdate(acc, acc.complete ? 1 : acc.f_hz.length / body.n_points);
  }, tk.signal), tk.signal);
  return tk.current() ? acc : null;
}

async function streamTime(channel, body, onUpdate) {
  const tk = channel.start();
  const acc = { t_s: [], without_impact: emptySeries(), with_impact: emptySeries(), steady: null, n_points: 0, period_s: null, complete: false };
  await busyRetry(() => postNDJSON('/api/time', body, (line) => {
    if (!tk.current()) return;
    if (line.kind === 'meta') { acc.n_points = line.n_points; acc.period_s = line.period_s; }
    else if (line.kind === 'transient') {
      for (const t of line.t_s) acc.t_s.push(t);
      appendSeries(acc.without_impact, line.without_impact);
      appendSeries(acc.with_impact, line.with_impact);
    } else if (line.kind === 'steady_period') acc.steady = line;
    else if (line.kind === 'done') acc.complete = true;
    onUpdate(acc, acc.complete ? 1 : acc.n_points ? acc.t_s.length / acc.n_points : 0);
  }, tk.signal), tk.signal);
  return tk.current() ? acc : null;
}

function rafThrottle(fn) {
  let queued = false;
  return () => { if (!queued) { queued = true; requestAnimationFrame(() => { queued = false; fn(); }); } };
}

const drawSweepSoon = rafThrottle(() => { if (activeTab() === 'sweep') drawSweep(); else S.dirty.add('sweep'); });
const drawTimeSoon = rafThrottle(() => { if (activeTab() === 'transient') drawTime(); else S.dirty.add('transient'); });

function drawSweep() {
  S.dirty.delete('sweep');
  const sw = S.sweep || { f_hz: [] };
  if (!sw.natural_frequencies_hz && S.res) { sw.natural_frequencies_hz = S.res.natural_frequencies_hz; sw.operating_frequency_hz = S.res.operating_frequency_hz; }
  return plotSweep($('#plot-sweep'), sw, units(), S.caseA && S.caseA.sweep, S.state.view.sweep, currentWindow());
}

function drawTime() {
  S.dirty.delete('transient');
  return plotTransient($('#plot-transient'), S.time || { t_s: [] }, units(), S.caseA && S.caseA.time, S.state.view.time.duration_s);
}

async function ensureSweep(force = false) {
  const body = sweepBody(S.state.preset, S.state.params);
  const key = JSON.stringify(body);
  if (!force && S.keys.sweep === key) return;
  S.keys.sweep = key;
  return enqueueHeavy(ch.sweep, async () => {
    const t0 = performance.now();
    try {
      const acc = await streamSweep(ch.sweep, body, (a, frac) => {
        S.sweep = a;
        progress('#sweep-progress', frac, `${a.f_hz.length} / ${body.n_points} frequencies`);
        setStatus('sweep', frac < 1 ? `sweep ${Math.round(frac * 100)} %` : '');
        drawSweepSoon();
      });
      if (acc) progress('#sweep-progress', 1, `${acc.f_hz.length} frequencies in ${((performance.now() - t0) / 1000).toFixed(2)} s`);
    } catch (err) {
      if (isAbort(err)) return;
      S.keys.sweep = null;
      setStatus('sweep', '');
      progress('#sweep-progress', null, `sweep failed: ${err.message}`);
      showErrors(err, 'sweep');
    }
  });
}

async function ensureTime(force = false) {
  const body = timeBody(S.state.preset, S.state.params);
  const key = JSON.stringify(body);
  if (!force && S.keys.time === key) return;
  S.keys.time = key;
  return enqueueHeavy(ch.time, async () => {
    const t0 = performance.now();
    try {
      const acc = await streamTime(ch.time, body, (a, frac) => {
        S.time = a;
        progress('#time-progress', frac, `${a.t_s.length} / ${a.n_points} samples`);
        setStatus('time', frac < 1 ? `transient ${Math.round(frac * 100)} %` : '');
        drawTimeSoon();
      });
      if (acc) progress('#time-progress', 1, `${acc.t_s.length} samples in ${((performance.now() - t0) / 1000).toFixed(2)} s`);
    } catch (err) {
      if (isAbort(err)) return;
      S.keys.time = null;
      setStatus('time', '');
      progress('#time-progress', null, `transient failed: ${err.message}`);
      showErrors(err, 'transient');
    }
  });
}

async function ensureSweepA() {
  const A = S.caseA;
  const body = sweepBody(A.preset, A.params);
  const key = JSON.stringify(body);
  if (A.keys.sweep === key) return;
  A.keys.sweep = key;
  return enqueueHeavy(ch.sweepA, async () => {
    try {
      await streamSweep(ch.sweepA, body, (acc) => { if (S.caseA === A) { A.sweep = acc; drawSweepSoon(); } });
    } catch (err) { if (!isAbort(err)) A.keys.sweep = null; }
  });
}

async function ensureTimeA() {
  const A = S.caseA;
  const body = timeBody(A.preset, A.params);
  const key = JSON.stringify(body);
  if (A.keys.time === key) return;
  A.keys.time = key;
  return enqueueHeavy(ch.timeA, async () => {
    try {
      await streamTime(ch.timeA, body, (acc) => { if (S.caseA === A) { A.time = acc; drawTimeSoon(); } });
    } catch (err) { if (!isAbort(err)) A.keys.time = null; }
  });
}

/* ------------------------------------------------------------------ parameter study */

function fieldLabel(name) {
  const d = parseDescription(S.fields[name].description);
  return d.symbol || name;
}

function studyBody() {
  const st = S.state.view.study;
  return { ...request(S.state.preset, S.state.params), field: st.field, values: st.values, f_min_hz: st.f_min_hz, f_max_hz: st.f_max_hz, n_points: st.n_points };
}

async function ensureStudy(force = false) {
  const st = S.state.view.study;
  const body = studyBody();
  const key = JSON.stringify(body);
  if (!force && S.keys.study === key) return;
  S.keys.study = key;
  $('#study-error').hidden = true;
  const tk = ch.study.start();
  const members = [];
  S.study = { field: st.field, members, settings: clone(st) };
  progress('#study-progress', 0, `0 / ${st.values.length} values`);
  drawStudy();
  try {
    await busyRetry(() => postNDJSON('/api/study', body, (line) => {
      if (!tk.current() || line.done) return;
      members.push(line);
      progress('#study-progress', members.length / st.values.length, `${members.length} / ${st.values.length} values`);
      drawStudy();
    }, tk.signal), tk.signal);
    if (tk.current()) progress('#study-progress', 1, `${members.length} values`);
  } catch (err) {
    if (isAbort(err)) return;
    S.keys.study = null;
    progress('#study-progress', null, '');
    const box = $('#study-error');
    box.hidden = false;
    box.textContent = (err.detail && err.detail.length ? err.detail.map((d) => `${d.field}: ${d.reason}`).join('; ') : err.message);
  }
}

function drawStudy() {
  S.dirty.delete('study');
  const u = units();
  const study = S.study;
  if (!study) { $('#study-table').innerHTML = '<div class="muted pad">Choose a field and values, or one of the paper\'s studies, then run.</div>'; return plotStudy($('#plot-study'), [], u, S.state.view.study, S.res && S.res.operating_frequency_hz, ''); }
  const label = fieldLabel(study.field);
  const unit = parseDescription(S.fields[study.field].description).unit;
  let html = `<table class="grid study" id="study-results"><thead><tr><th rowspan="2">${label} [${unit}]</th><th colspan="5">amplitude change with impact at n</th>` +
    `<th colspan="4">amplitude with impact (${u.ampShort}) [${u.lenLabel}]</th><th colspan="2">natural freq. [${u.freqLabel}]</th></tr><tr>` +
    DOFS.map((d) => `<th>${DOF_LABEL[d]}</th>`).join('') + LINEAR_DOFS.map((d) => `<th>${DOF_LABEL[d]}</th>`).join('') + '<th>f1</th><th>f2</th></tr></thead><tbody>';
  study.members.forEach((m) => {
    html += `<tr><th scope="row">${fmtNum(m.value)}</th>` +
      DOFS.map((d) => `<td data-dof="${d}" data-q="change" data-raw="${m.amplitude_change[d] ?? ''}">${fmtPct(m.amplitude_change[d], 2)}</td>`).join('') +
      LINEAR_DOFS.map((d) => `<td>${u.fmtDisp(d, u.ampl(d, m.with_impact[d].amplitude_mm))}</td>`).join('') +
      `<td>${u.fmtFreq(m.natural_frequencies_hz[0])}</td><td>${u.fmtFreq(m.natural_frequencies_hz[1])}</td></tr>`;
  });
  html += '</tbody></table>';
  $('#study-table').innerHTML = html;
  return plotStudy($('#plot-study'), study.members, u, study.settings, S.res && S.res.operating_frequency_hz, label);
}

function studyCSV() {
  if (!S.study) return;
  const f = S.study.field;
  const rows = [[f, ...DOFS.map((d) => `change_${d}`), ...LINEAR_DOFS.map((d) => `${d}_amplitude_with_mm`), 'phi_amplitude_with_rad', ...[1, 2, 3, 4, 5].map((i) => `f${i}_hz`)].join(',')];
  for (const m of S.study.members) {
    rows.push([m.value, ...DOFS.map((d) => m.amplitude_change[d] ?? ''), ...LINEAR_DOFS.map((d) => m.with_impact[d].amplitude_mm), m.with_impact.phi.amplitude_rad, ...m.natural_frequencies_hz].join(','));
  }
  download(`flipflow-study-${f}.csv`, rows.join('\n') + '\n');
}

function headlineCSV() {
  if (!S.res) return;
  const rows = ['dof,case,amplitude,offset,max,min,unit,amplitude_change'];
  const put = (res, label) => {
    for (const d of DOFS) {
      const u = d === 'phi' ? 'rad' : 'mm';
      for (const c of ['without_impact', 'with_impact']) {
        const s = res[c][d];
        rows.push([d, `${label}${c}`, s[`amplitude_${u}`], s[`offset_${u}`], s[`max_${u}`], s[`min_${u}`], u, c === 'with_impact' ? res.amplitude_change[d] ?? '' : ''].join(','));
      }
    }
  };
  put(S.res, '');
  if (S.caseA && S.caseA.solve) put(S.caseA.solve, 'A:');
  rows.push(`# natural frequencies [Hz],${S.res.natural_frequencies_hz.join(',')}`);
  rows.push(`# P [N],${S.res.excitation_force_N}`, `# B [m],${S.res.B_m}`, `# operating frequency [Hz],${S.res.operating_frequency_hz}`);
  download('flipflow-headline.csv', rows.join('\n') + '\n');
}

/* ------------------------------------------------------------------ design checks (from /api/solve) */

function renderChecks() {
  const dc = S.res && S.res.design_checks;
  const flag = $('#checks-tab-flag');
  if (!dc) { flag.hidden = true; return; }
  const u = units();
  renderResonance($('#resonance'), dc, u);
  renderIndicators($('#indicators'), dc, u);
  $('#checks-summary').innerHTML = checksSummary(dc);
  const n = dc.resonance_margins.filter((r) => r.flagged).length + (dc.spring_strain.shear_ok ? 0 : 1) + (dc.spring_strain.compression_ok ? 0 : 1);
  flag.hidden = !n;
  flag.textContent = String(n);
  flag.title = `${n} design check${n > 1 ? 's' : ''} flagged`;
}

function writeChecksInputs() {
  const c = S.state.view.checks;
  $('#chk-margin').value = fmtNum(c.resonance_margin * 100, 6);
  const useH = c.use_spring_h;
  $('#chk-h').value = fmtNum((useH ? S.state.view.springs.h_mm / 1000 : c.rubber_height_m) * 1000, 6);
  $('#chk-h').disabled = useH;
  $('#chk-h').title = useH ? 'h of the rubber-spring designer (uncheck to enter h here)' : '';
  $('#chk-use-h').checked = useH;
  $('#sp-use-h').checked = useH;
  $('#chk-shear').value = fmtNum(c.allowed_shear_strain, 6);
  $('#chk-comp').value = fmtNum(c.allowed_compression_strain, 6);
}

function readChecksSettings() {
  const c = S.state.view.checks;
  const m = numberIn('#chk-margin', 1e-6, 100);
  if (m !== null && m > 0) c.resonance_margin = m / 100; else $('#chk-margin').classList.add('bad');
  if (!c.use_spring_h) {
    const h = numberIn('#chk-h', 1e-6, 1000);
    if (h !== null && h > 0) c.rubber_height_m = h / 1000; else $('#chk-h').classList.add('bad');
  }
  const sh = numberIn('#chk-shear', 1e-9, 5);
  if (sh !== null) c.allowed_shear_strain = sh;
  const co = numberIn('#chk-comp', 1e-9, 5);
  if (co !== null) c.allowed_compression_strain = co;
  syncURL();
  requestSolve(false);
}

function setUseSpringH(on) {
  const c = S.state.view.checks;
  if (on && !(S.state.view.springs.h_mm / 1000 <= 1)) { $('#sp-h').classList.add('bad'); on = false; } // the check takes h ≤ 1 m
  c.use_spring_h = on;
  writeChecksInputs();
  syncURL();
  requestSolve(false);
}

/* ------------------------------------------------------------------ operating window (/api/window) */

function windowBody() {
  const w = S.state.view.window;
  return { ...request(S.state.preset, S.state.params), f_min_hz: w.f_min_hz, f_max_hz: w.f_max_hz, n_points: w.n_points,
    main_amplitude_min_mm: w.main_amplitude_min_mm, main_amplitude_max_mm: w.main_amplitude_max_mm,
    relative_amplitude_max_mm: w.relative_amplitude_max_mm, resonance_margin: w.resonance_margin };
}

/** the window result when it belongs to the current inputs, else null */
function currentWindow() {
  return S.window && S.window.key === JSON.stringify(windowBody()) ? S.window.res : null;
}

async function ensureWindow(force = false) {
  const body = windowBody();
  const key = JSON.stringify(body);
  if (!force && S.keys.window === key) return;
  S.keys.window = key;
  return enqueueHeavy(ch.window, async () => {
    const tk = ch.window.start();
    const t0 = performance.now();
    $('#window-error').hidden = true;
    busy('#window-progress', `scanning ${body.n_points} speeds…`);
    try {
      const res = await busyRetry(() => postJSON('/api/window', body, tk.signal), tk.signal,
        { onWait: (ms) => busy('#window-progress', `server busy, retrying in ${(ms / 1000).toFixed(1)} s…`) });
      if (!tk.current()) return;
      S.window = { key, body, res };
      progress('#window-progress', 1, `${res.f_hz.length} speeds in ${((performance.now() - t0) / 1000).toFixed(2)} s`);
      S.dirty.add('window');
      if (activeTab() === 'window') drawWindow();
      drawSweepSoon();
      document.dispatchEvent(new CustomEvent('ff:window', { detail: { key } }));
    } catch (err) {
      if (isAbort(err) || !tk.current()) return;
      S.keys.window = null;
      progress('#window-progress', null, 'failed');
      const box = $('#window-error');
      box.hidden = false;
      box.textContent = `operating window: ${err.detail && err.detail.length ? err.detail.map((d) => `${d.field}: ${d.reason}`).join('; ') : err.message}`;
    }
  });
}

function drawWindow() {
  S.dirty.delete('window');
  const u = units();
  const win = S.window && S.window.res;
  const cur = currentWindow();
  $('#window-summary').innerHTML = win ? windowSummary(win, u) + (cur ? '' : ' <span class="stale-note">for earlier inputs — recomputing</span>')
    : '<span class="muted">Set the speed range and the limits, then compute.</span>';
  const rec = cur && cur.recommended_rpm;
  const btn = $('#window-use');
  btn.disabled = !rec || rec === S.state.params.speed_rpm;
  btn.textContent = rec && rec === S.state.params.speed_rpm ? 'Operating at this speed' : 'Use this speed';
  return plotWindow($('#plot-window'), win, u, win ? S.window.body : S.state.view.window, S.res && S.res.operating_frequency_hz);
}

function writeWindowInputs() {
  const u = units();
  const w = S.state.view.window;
  const a = (mm) => fmtNum(u.ampl('x1', mm), 6);
  $('#win-fmin').value = fmtNum(u.freq_(w.f_min_hz), 6);
  $('#win-fmax').value = fmtNum(u.freq_(w.f_max_hz), 6);
  $('#win-n').value = w.n_points;
  $('#win-amin').value = a(w.main_amplitude_min_mm);
  $('#win-amax').value = a(w.main_amplitude_max_mm);
  $('#win-rel').value = a(w.relative_amplitude_max_mm);
  $('#win-margin').value = fmtNum(w.resonance_margin * 100, 6);
  for (const e of $$('.amp-unit')) e.textContent = `${u.lenLabel} ${u.ampShort}`;
}

/** read the window inputs into the view; false when one is invalid (it is marked) */
function readWindowSettings() {
  const u = units();
  const w = S.state.view.window;
  let ok = true;
  const fmin = numberIn('#win-fmin', u.freq_(0.1), u.freq_(200));
  const fmax = numberIn('#win-fmax', u.freq_(0.1), u.freq_(200));
  if (fmin !== null && fmax !== null && u.freqToHz(fmax) > u.freqToHz(fmin)) { w.f_min_hz = u.freqToHz(fmin); w.f_max_hz = u.freqToHz(fmax); }
  else { $('#win-fmax').classList.add('bad'); ok = false; }
  const n = numberIn('#win-n', 2, 400);
  if (n !== null) w.n_points = Math.round(n); else ok = false;
  const toMm = (v) => v / (u.lenFactor * u.ampFactor);
  const amin = numberIn('#win-amin', 0, u.ampl('x1', 1000));
  const amax = numberIn('#win-amax', 0, u.ampl('x1', 1000));
  if (amin !== null && amax !== null && amax >= amin) { w.main_amplitude_min_mm = toMm(amin); w.main_amplitude_max_mm = toMm(amax); }
  else { $('#win-amax').classList.add('bad'); ok = false; }
  const rel = numberIn('#win-rel', 0, u.ampl('x1', 1000));
  if (rel !== null) w.relative_amplitude_max_mm = toMm(rel); else ok = false;
  const m = numberIn('#win-margin', 0, 100);
  if (m !== null) w.resonance_margin = m / 100; else ok = false;
  syncURL();
  return ok;
}

function useWindowSpeed() {
  const cur = currentWindow();
  if (!cur || !cur.recommended_rpm) return;
  onParamChange('speed_rpm', cur.recommended_rpm, { live: false });
}

/* ------------------------------------------------------------------ run-up / run-down (/api/runup) */

function runupBody() {
  const r = S.state.view.runup;
  return { ...request(S.state.preset, S.state.params), ramp_time_s: r.ramp_time_s, settle_time_s: r.settle_time_s, direction: r.direction,
    with_impact: r.with_impact, points: r.points };
}

function updateRunupStale() {
  const stale = !!(S.runup && S.runup.key !== JSON.stringify(runupBody()));
  $('#runup-stale').hidden = !stale;
  $('#plot-runup').closest('.card').classList.toggle('stale', stale);
}

let runupClock = null;
async function runRunup() {
  const body = runupBody();
  const key = JSON.stringify(body);
  S.state.view.runup.ran = true;
  syncURL();
  const tk = ch.runup.start();
  S.keys.runup = key;
  const t0 = performance.now();
  $('#runup-error').hidden = true;
  let note = '';
  const tick = () => busy('#runup-progress', `computing ${body.direction === 'up' ? 'run-up' : 'run-down'}${body.with_impact ? ' with impact' : ''}… ${((performance.now() - t0) / 1000).toFixed(1)} s${note}`);
  clearInterval(runupClock);
  tick();
  runupClock = setInterval(() => { if (tk.current()) tick(); }, 200);
  setStatus('runup', 'run-up…');
  $('#ru-run').textContent = 'Restart';
  try {
    const res = await busyRetry(() => postJSON('/api/runup', body, tk.signal), tk.signal, {
      honourRetryAfter: true, onWait: (ms, k) => { note = ` · server busy, retry ${k} in ${(ms / 1000).toFixed(0)} s`; tick(); },
    });
    if (!tk.current()) return;
    S.runup = { key, body, res };
    progress('#runup-progress', 1, `${res.t_s.length} samples in ${((performance.now() - t0) / 1000).toFixed(1)} s`);
    await drawRunup();
    document.dispatchEvent(new CustomEvent('ff:runup', { detail: { key } }));
  } catch (err) {
    if (isAbort(err) || !tk.current()) return;
    S.keys.runup = null;
    progress('#runup-progress', null, 'failed');
    const box = $('#runup-error');
    box.hidden = false;
    box.textContent = `run-up: ${err.status === 503 ? 'the server stayed busy; try again' : err.detail && err.detail.length ? err.detail.map((d) => `${d.field}: ${d.reason}`).join('; ') : err.message}`;
  } finally {
    if (tk.current()) {
      clearInterval(runupClock);
      setStatus('runup', '');
      $('#ru-run').textContent = 'Run';
    }
  }
}

function drawRunup() {
  S.dirty.delete('runup');
  const u = units();
  const ru = S.runup && S.runup.res;
  renderRunupPeaks($('#runup-peaks'), ru, u);
  updateRunupStale();
  return plotRunup($('#plot-runup'), ru, u, S.res && S.res.natural_frequencies_hz);
}

function writeRunupInputs() {
  const r = S.state.view.runup;
  $('#ru-direction').value = r.direction;
  $('#ru-ramp').value = fmtNum(r.ramp_time_s, 6);
  $('#ru-settle').value = fmtNum(r.settle_time_s, 6);
  $('#ru-impact').checked = r.with_impact;
}

/** read the run-up inputs into the view; false when one is invalid (it is marked) */
function readRunupSettings() {
  const r = S.state.view.runup;
  let ok = true;
  r.direction = $('#ru-direction').value === 'down' ? 'down' : 'up';
  const ramp = numberIn('#ru-ramp', 0.1, 30); // the API's bounds: 0.1 < ramp ≤ 30 s, settle ≤ 10 s
  if (ramp !== null && ramp > 0.1) r.ramp_time_s = ramp; else { $('#ru-ramp').classList.add('bad'); ok = false; }
  const settle = numberIn('#ru-settle', 0, 10);
  if (settle !== null) r.settle_time_s = settle; else ok = false;
  r.with_impact = $('#ru-impact').checked;
  syncURL();
  updateRunupStale();
  return ok;
}

function runupPeaksCSV() {
  const ru = S.runup && S.runup.res;
  if (!ru) return;
  const rows = ['dof,peak_abs,unit,speed_at_peak_rpm', ...DOFS.map((d) => `${d},${ru.peak_amplitude[d]},${d === 'phi' ? 'rad' : 'mm'},${ru.peak_speed_rpm[d]}`),
    `transmitted_vertical,${ru.peak_transmitted_vertical_N},N,`, `# direction,${ru.direction}`, `# with_impact,${ru.with_impact}`];
  download('flipflow-runup-peaks.csv', rows.join('\n') + '\n');
}

/* ------------------------------------------------------------------ rubber-spring designer (/api/springs) */

function springsBody() {
  const sp = S.state.view.springs;
  const body = { a_mm: sp.a_mm, b_mm: sp.b_mm, h_mm: sp.h_mm, count: sp.count };
  if (sp.material === 'shore') body.shore_hs = sp.shore_hs;
  else { body.E_MPa = sp.E_MPa; body.G_MPa = sp.G_MPa; }
  return body;
}

const SPRING_INPUT = { a_mm: '#sp-a', b_mm: '#sp-b', h_mm: '#sp-h', count: '#sp-count', E_MPa: '#sp-E', G_MPa: '#sp-G', shore_hs: '#sp-hs' };

async function ensureSprings(force = false) {
  const body = springsBody();
  const key = JSON.stringify(body);
  if (!force && S.keys.springs === key) return;
  S.keys.springs = key;
  const tk = ch.springs.start();
  $('#springs-apply').disabled = true;
  try {
    const res = await postJSON('/api/springs', body, tk.signal);
    if (!tk.current()) return;
    S.springs = { key, body, res };
    $('#springs-error').hidden = true;
    renderSprings($('#springs-out'), res, S.state.params);
    updateSpringsApply();
    document.dispatchEvent(new CustomEvent('ff:springs', { detail: { key } }));
  } catch (err) {
    if (isAbort(err) || !tk.current()) return;
    S.keys.springs = null;
    const box = $('#springs-error');
    box.hidden = false;
    const detail = err.detail && err.detail.length ? err.detail : [{ field: 'request', reason: err.message }];
    for (const d of detail) if (SPRING_INPUT[d.field]) $(SPRING_INPUT[d.field]).classList.add('bad');
    box.textContent = `springs: ${detail.map((d) => `${d.field}: ${d.reason}`).join('; ')}`;
  }
}

function updateSpringsApply() {
  const sp = S.springs && S.springs.key === JSON.stringify(springsBody()) ? S.springs.res : null;
  const same = sp && sp.k2x_N_per_m === S.state.params.k2x_N_per_m && sp.k2y_N_per_m === S.state.params.k2y_N_per_m;
  $('#springs-apply').disabled = !sp || same;
  $('#springs-msg').textContent = same ? 'the scenario uses these springs' : '';
}

function applySprings() {
  const sp = S.springs && S.springs.res;
  if (!sp) return;
  for (const [k, v] of [['k2x_N_per_m', sp.k2x_N_per_m], ['k2y_N_per_m', sp.k2y_N_per_m]]) {
    S.state.params[k] = v;
    panel.setValue(k, v);
  }
  updateChangedCount();
  syncURL();
  requestSolve(false);
  scheduleHeavy(60);
  renderSprings($('#springs-out'), sp, S.state.params);
  updateSpringsApply();
}

function writeSpringsInputs() {
  const sp = S.state.view.springs;
  $('#sp-a').value = fmtNum(sp.a_mm, 6);
  $('#sp-b').value = fmtNum(sp.b_mm, 6);
  $('#sp-h').value = fmtNum(sp.h_mm, 6);
  $('#sp-count').value = sp.count;
  $('#sp-material').value = sp.material;
  $('#sp-E').value = fmtNum(sp.E_MPa, 6);
  $('#sp-G').value = fmtNum(sp.G_MPa, 6);
  $('#sp-hs').value = fmtNum(sp.shore_hs, 6);
  for (const e of $$('.sp-mod')) e.hidden = sp.material === 'shore';
  for (const e of $$('.sp-shore')) e.hidden = sp.material !== 'shore';
}

function readSpringsSettings() {
  const sp = S.state.view.springs;
  const hBefore = sp.h_mm;
  for (const [k, id, lo, hi] of [['a_mm', '#sp-a', 1, 2000], ['b_mm', '#sp-b', 1, 2000], ['h_mm', '#sp-h', 1, 2000], ['E_MPa', '#sp-E', 0.01, 1000],
    ['G_MPa', '#sp-G', 0.01, 1000], ['shore_hs', '#sp-hs', 20, 90]]) {
    const v = numberIn(id, lo, hi);
    if (v !== null) sp[k] = v;
  }
  const n = numberIn('#sp-count', 1, 10000);
  if (n !== null && Number.isInteger(n)) sp.count = n; else $('#sp-count').classList.add('bad');
  sp.material = $('#sp-material').value === 'shore' ? 'shore' : 'modulus';
  for (const e of $$('.sp-mod')) e.hidden = sp.material === 'shore';
  for (const e of $$('.sp-shore')) e.hidden = sp.material !== 'shore';
  syncURL();
  ensureSprings();
  if (S.state.view.checks.use_spring_h && sp.h_mm !== hBefore) {
    if (sp.h_mm > 1000) setUseSpringH(false);
    else { writeChecksInputs(); requestSolve(false); }
  }
}

/* ------------------------------------------------------------------ design-space studies (/api/studies) */

const spaceView = () => S.state.view.space;
const numericFields = () => Object.keys(S.fields).filter((k) => !('choices' in S.fields[k]));

/** "n [rpm]": a field's symbol and unit for axis titles */
function fieldTitle(name) {
  const d = parseDescription(S.fields[name].description);
  return `${d.symbol || name}${d.unit ? ` [${d.unit}]` : ''}`;
}

function fillSpaceSelects() {
  const opt = (value, text, title = '') => { const o = document.createElement('option'); o.value = value; o.textContent = text; if (title) o.title = title; return o; };
  const u = units();
  const metric = $('#space-metric');
  metric.textContent = '';
  for (const m of METRICS) metric.append(opt(m, metricInfo(m, u).label, m));
  for (const sel of $$('.space-hist')) {
    sel.textContent = '';
    sel.append(opt('', '—'));
    for (const m of METRICS) sel.append(opt(m, metricInfo(m, u).label, m));
  }
  for (const sel of $$('#space-axes .ax-field')) {
    sel.textContent = '';
    for (const f of numericFields()) sel.append(opt(f, `${parseDescription(S.fields[f].description).symbol || f} · ${f}`, S.fields[f].description));
  }
}

/** a default range for a grid axis: the nominal value ± 20 %, inside the field's range */
function defaultAxis(field, n = 11) {
  const { min: lo, max: hi } = S.fields[field];
  const nom = S.state.params[field];
  let a = nom * 0.8, b = nom * 1.2;
  if (!(nom > 0)) { a = lo; b = hi; }
  const r = (v) => Number(v.toPrecision(3));
  a = Math.max(lo, r(Math.min(a, b))); b = Math.min(hi, r(Math.max(a, b)));
  if (!(b > a)) { a = lo; b = hi; }
  return { field, min: a, max: b, n };
}

function renderMcRows() {
  const sp = spaceView();
  const tb = $('#space-mc tbody');
  tb.textContent = '';
  sp.mc.fields.forEach((r, i) => {
    const tr = document.createElement('tr');
    tr.dataset.row = String(i);
    const f = document.createElement('select');
    f.className = 'mc-field';
    f.setAttribute('aria-label', `Monte Carlo field ${i + 1}`);
    for (const name of numericFields()) {
      const o = document.createElement('option');
      o.value = name; o.textContent = `${parseDescription(S.fields[name].description).symbol || name} · ${name}`; o.title = S.fields[name].description;
      f.append(o);
    }
    f.value = r.field;
    const d = document.createElement('select');
    d.className = 'mc-dist';
    d.setAttribute('aria-label', `distribution ${i + 1}`);
    for (const [v, t] of [['normal', 'normal (± = 1 σ)'], ['uniform', 'uniform (± = half-width)']]) { const o = document.createElement('option'); o.value = v; o.textContent = t; d.append(o); }
    d.value = r.dist;
    const p = document.createElement('input');
    p.type = 'number'; p.className = 'mc-pct tiny'; p.min = '0.001'; p.max = '100'; p.step = 'any'; p.value = fmtNum(r.pct, 6);
    p.setAttribute('aria-label', `spread ${i + 1} in percent`);
    const rm = document.createElement('button');
    rm.type = 'button'; rm.className = 'tool mc-rm'; rm.textContent = '×'; rm.title = 'remove this field'; rm.disabled = sp.mc.fields.length <= 1;
    const cells = [f, d, [p, ' %'], fmtNum(S.state.params[r.field], 6), parseDescription(S.fields[r.field].description).unit, rm];
    cells.forEach((c, k) => {
      const td = document.createElement('td');
      if (k === 4) td.className = 'u';
      if (k === 3) td.className = 'nom';
      if (Array.isArray(c)) td.append(...c); else td.append(c);
      tr.append(td);
    });
    tb.append(tr);
  });
  $('#space-mc-add').disabled = sp.mc.fields.length >= 10;
}

function writeSpaceInputs() {
  const sp = spaceView();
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
    row.querySelector('.ax-unit').textContent = parseDescription(S.fields[a.field].description).unit;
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
function updateSpaceNominals() {
  const sp = spaceView();
  gridAxes({ ...sp, use3: true }).forEach((a, i) => { $(`#space-axes tr[data-axis="${i}"] .ax-nom`).textContent = fmtNum(S.state.params[a.field], 6); });
  for (const tr of $$('#space-mc tbody tr')) {
    const r = sp.mc.fields[Number(tr.dataset.row)];
    if (r) tr.querySelector('td.nom').textContent = fmtNum(S.state.params[r.field], 6);
  }
}

function updateSpaceTotal() {
  const sp = spaceView();
  const el = $('#space-total');
  if (sp.kind === 'grid') {
    const axes = gridAxes(sp);
    const n = gridTotal(axes);
    el.textContent = `${axes.map((a) => a.n).join(' × ')} = ${n} samples${n > MAX_SAMPLES ? ` — above the limit of ${MAX_SAMPLES}` : ''}`;
    el.classList.toggle('bad-text', n > MAX_SAMPLES);
  } else {
    el.textContent = `${sp.mc.n} samples, ${sp.mc.fields.length} field${sp.mc.fields.length > 1 ? 's' : ''}`;
    el.classList.remove('bad-text');
  }
}

/** read the study inputs into the view; false when one is invalid (it is marked) */
function readSpaceSettings() {
  const sp = spaceView();
  const u = units();
  let ok = true;
  const axes = [...sp.axes, sp.axis3];
  for (let i = 0; i < 3; i++) {
    const row = $(`#space-axes tr[data-axis="${i}"]`);
    const field = row.querySelector('.ax-field').value;
    const { min: lo, max: hi } = S.fields[field];
    if (field !== axes[i].field) { // a new field: its own default range
      Object.assign(axes[i], defaultAxis(field, axes[i].n));
      continue;
    }
    const mi = row.querySelector('.ax-min'), ma = row.querySelector('.ax-max'), nn = row.querySelector('.ax-n');
    const a = Number(mi.value), b = Number(ma.value), n = Number(nn.value);
    const good = Number.isFinite(a) && Number.isFinite(b) && a >= lo && b <= hi && b > a;
    mi.classList.toggle('bad', !good); ma.classList.toggle('bad', !good);
    mi.title = ma.title = good ? '' : `need ${fmtNum(lo, 6)} ≤ from < to ≤ ${fmtNum(hi, 6)}`;
    if (good) { axes[i].min = a; axes[i].max = b; } else if (i < 2 || sp.use3) ok = false;
    const ngood = Number.isInteger(n) && n >= 2 && n <= 201;
    nn.classList.toggle('bad', !ngood);
    if (ngood) axes[i].n = n; else if (i < 2 || sp.use3) ok = false;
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
    const L = Number($('#space-limit').value);
    const good = $('#space-limit').value !== '' && Number.isFinite(L);
    $('#space-limit').classList.toggle('bad', !good);
    if (good) sp.limit_si = L / info.factor;
    sp.limit_op = $('#space-limit-op').value === 'ge' ? 'ge' : 'le';
  }
  sp.limit_on = $('#space-limit-on').checked;
  for (const tr of $$('#space-mc tbody tr')) {
    const r = sp.mc.fields[Number(tr.dataset.row)];
    const field = tr.querySelector('.mc-field').value;
    r.dist = tr.querySelector('.mc-dist').value === 'uniform' ? 'uniform' : 'normal';
    const pIn = tr.querySelector('.mc-pct');
    const p = Number(pIn.value);
    const good = Number.isFinite(p) && p > 0 && p <= 100;
    pIn.classList.toggle('bad', !good);
    if (good) r.pct = p; else if (sp.kind === 'monte_carlo') ok = false;
    r.field = field;
  }
  const mcUsed = sp.mc.fields.map((r) => r.field);
  if (new Set(mcUsed).size !== mcUsed.length && sp.kind === 'monte_carlo') ok = false;
  for (const sel of $$('#space-mc .mc-field')) sel.classList.toggle('bad', mcUsed.filter((f) => f === sel.value).length > 1);
  const n = numberIn('#space-mc-n', 1, MAX_SAMPLES);
  if (n !== null && Number.isInteger(n)) sp.mc.n = n; else { $('#space-mc-n').classList.add('bad'); if (sp.kind === 'monte_carlo') ok = false; }
  const seed = numberIn('#space-mc-seed', 0, 2 ** 32 - 1);
  if (seed !== null && Number.isInteger(seed)) sp.mc.seed = seed; else { $('#space-mc-seed').classList.add('bad'); if (sp.kind === 'monte_carlo') ok = false; }
  sp.hist = $$('.space-hist').map((sel) => sel.value);
  if (sp.kind === 'grid' && gridTotal(gridAxes(sp)) > MAX_SAMPLES) ok = false;
  syncURL();
  return ok;
}

/** the POST /api/studies body of the view around the current scenario */
function spaceBody() {
  const sp = spaceView();
  const base = request(S.state.preset, S.state.params);
  const n = Object.keys(base.params).length;
  if (sp.kind === 'grid') {
    const axes = gridAxes(sp);
    return { ...base, kind: 'grid', grid: axes.map((a) => ({ field: a.field, min: a.min, max: a.max, n: a.n })),
      title: `${axes.map((a) => a.field).join(' × ')} · ${S.state.preset}${n ? ` + ${n}` : ''}` };
  }
  return { ...base, kind: 'monte_carlo', monte_carlo: { n: sp.mc.n, seed: sp.mc.seed, fields: mcFields(sp.mc.fields, S.state.params, S.fields) },
    title: `Monte Carlo ${sp.mc.fields.map((r) => r.field).join(', ')} · ${S.state.preset}${n ? ` + ${n}` : ''}` };
}

function emptyMetrics(n) { return Object.fromEntries(METRICS.map((m) => [m, new Array(n).fill(null)])); }

/** the shown study from a spec (the request or the stored one); grid axes' values as the server's linspace */
function newSpace(id, spec, total, extra = {}) {
  const grid = spec.kind === 'grid' ? spec.grid.map((a) => ({ field: a.field, n: a.n, values: linspace(a.min, a.max, a.n) })) : null;
  return { id, kind: spec.kind, spec, total, done: 0, status: 'running', metrics: emptyMetrics(total), samples: null, percentiles: null,
    units: null, valid: null, final: false, grid, selected: null, ...extra };
}

function setSpaceStatus(status) {
  const panelEl = $('#space-panel');
  panelEl.dataset.status = status || '';
  panelEl.dataset.studyId = S.space ? S.space.id : '';
  panelEl.dataset.final = S.space && S.space.final ? '1' : '';
  $('#space-cancel').disabled = status !== 'running';
  $('#space-csv').disabled = !(S.space && S.space.final);
  document.dispatchEvent(new CustomEvent('ff:space', { detail: { id: S.space && S.space.id, status } }));
}

function spaceError(text) {
  const box = $('#space-error');
  box.hidden = !text;
  box.textContent = text || '';
}

const errText = (err) => (err.detail && err.detail.length ? err.detail.map((d) => `${d.field}: ${d.reason}`).join('; ') : err.message);

async function runSpace() {
  if (!readSpaceSettings()) { spaceError('Fix the marked study inputs first.'); return; }
  if (S.invalid) { spaceError('The scenario has an invalid input (see the parameter panel); the study runs around a valid scenario.'); return; }
  spaceError('');
  const body = spaceBody();
  const tk = ch.space.start();
  busy('#space-progress', 'starting…');
  $('#space-run').disabled = true;
  try {
    const r = await busyRetry(() => postJSON('/api/studies', body, tk.signal), tk.signal, {
      honourRetryAfter: true, onWait: (ms) => busy('#space-progress', `two studies are running on the server; retrying in ${(ms / 1000).toFixed(0)} s…`),
    });
    if (!tk.current()) return;
    S.space = newSpace(r.id, body, r.total, { executor: r.executor, url: r.url });
    spaceView().id = r.id;
    spaceView().slice = 0;
    syncURL();
    S.dirty.add('space');
    drawSpaceSoon();
    await followSpace(tk);
  } catch (err) {
    if (isAbort(err) || !tk.current()) return;
    progress('#space-progress', null, 'failed');
    spaceError(`study: ${err.status === 503 ? 'the server stayed busy with two other studies; try again' : errText(err)}`);
    setSpaceStatus('failed');
  } finally {
    if (tk.current()) $('#space-run').disabled = false;
  }
}

/** follow a running study's NDJSON stream; partial metrics fill the shown study; the stored result once done */
async function followSpace(tk) {
  const st = S.space;
  const t0 = performance.now();
  setSpaceStatus('running');
  progress('#space-progress', 0, `0 / ${st.total} samples`);
  setStatus('space', 'study 0 %');
  let last = null;
  await getNDJSON(`/api/studies/${encodeURIComponent(st.id)}/stream`, (line) => {
    if (!tk.current() || S.space !== st) return;
    if (line.kind === 'partial') {
      for (const m of METRICS) {
        const src = line.metrics[m];
        if (!src) continue;
        const dst = st.metrics[m];
        for (let i = 0; i < src.length; i++) dst[line.start + i] = src[i];
      }
      drawSpaceSoon();
    } else if (line.kind === 'progress') {
      last = line;
      st.done = line.done;
      st.status = line.status;
      const frac = line.total ? line.done / line.total : 0;
      progress('#space-progress', line.status === 'running' ? frac : 1, `${line.done} / ${line.total} samples`);
      setStatus('space', line.status === 'running' ? `study ${Math.round(frac * 100)} %` : '');
      renderSpaceSummary();
    }
  }, tk.signal);
  if (!tk.current() || S.space !== st) return;
  setStatus('space', '');
  const status = last ? last.status : 'failed';
  if (status === 'done') {
    await loadSpaceResult(st.id, tk, { t0 });
    return;
  }
  st.status = status;
  if (status === 'cancelled') progress('#space-progress', null, `cancelled at ${st.done} / ${st.total}`);
  else { progress('#space-progress', null, 'failed'); spaceError(`study failed: ${(last && last.error) || 'the stream ended early'}`); }
  setSpaceStatus(status);
  renderSpaceSummary();
  drawSpaceSoon();
}

/** GET a finished study and show it (no recomputation) */
async function loadSpaceResult(id, tk, { t0 = null, restoreInputs = false } = {}) {
  const r = await getJSON(`/api/studies/${encodeURIComponent(id)}`, tk.signal);
  if (!tk.current()) return;
  if (r.status !== 'done' || !r.samples) {
    // still running (e.g. a reload while it computes): follow it
    const prev = S.space && S.space.id === id ? S.space : null;
    S.space = prev || newSpace(id, r.spec || { kind: spaceView().kind, grid: gridAxes(spaceView()) }, r.total);
    if (r.status === 'running') { await followSpace(tk); return; }
    S.space.status = r.status;
    progress('#space-progress', null, r.status);
    setSpaceStatus(r.status);
    renderSpaceSummary();
    return;
  }
  const spec = r.spec;
  const st = newSpace(id, spec, r.total, { executor: S.space && S.space.id === id ? S.space.executor : null, url: `/?study=${id}` });
  Object.assign(st, { done: r.done, status: 'done', metrics: r.metrics, samples: r.samples, percentiles: r.percentiles, units: r.units, valid: r.valid, final: true });
  if (st.grid) {
    const ns = st.grid.map((a) => a.n);
    st.grid.forEach((a, k) => { // the exact axis values, from the samples
      a.values = a.values.map((_, i) => r.samples[gridIndex(ns, k === 0 ? i : 0, k === 1 ? i : 0, k === 2 ? i : 0)][a.field]);
    });
  }
  S.space = st;
  if (restoreInputs) restoreSpaceInputs(spec);
  progress('#space-progress', 1, `${r.done} samples${t0 !== null ? ` in ${((performance.now() - t0) / 1000).toFixed(1)} s` : ' (stored)'}`);
  setSpaceStatus('done');
  S.dirty.add('space');
  renderSpaceSummary();
  if (activeTab() === 'space') await drawSpace();
}

/** the inputs of a reopened study: its kind, axes or sampled fields */
function restoreSpaceInputs(spec) {
  const sp = spaceView();
  sp.kind = spec.kind;
  if (spec.kind === 'grid') {
    const g = spec.grid.map((a) => ({ field: a.field, min: a.min, max: a.max, n: a.n }));
    sp.axes = g.slice(0, 2).concat(g.length < 2 ? [sp.axes[1]] : []);
    sp.use3 = g.length === 3;
    if (g.length === 3) sp.axis3 = g[2];
  } else if (spec.monte_carlo) {
    sp.mc = { n: spec.monte_carlo.n, seed: spec.monte_carlo.seed, fields: rowsOfSpec(spec.monte_carlo.fields) };
  }
  writeSpaceInputs();
  syncURL();
}

/** reopen a study by id (share link, ?study=<id>, reload) */
async function openStoredStudy(id) {
  const tk = ch.space.start();
  busy('#space-progress', 'loading the study…');
  try {
    const fromLink = !S.space;
    await loadSpaceResult(id, tk, { restoreInputs: fromLink });
  } catch (err) {
    if (isAbort(err) || !tk.current()) return;
    progress('#space-progress', null, '');
    spaceError(err.status === 404 ? `study ${id} is not on this server (finished studies are stored; one that was still running when the server stopped is lost) — run it again`
      : `study ${id}: ${errText(err)}`);
    setSpaceStatus('missing');
  }
}

async function cancelSpace() {
  const st = S.space;
  if (!st || st.status !== 'running') return;
  $('#space-cancel').disabled = true;
  busy('#space-progress', `cancelling at ${st.done} / ${st.total}…`);
  try {
    await postJSON(`/api/studies/${encodeURIComponent(st.id)}/cancel`, {});
  } catch (err) {
    spaceError(`cancel: ${errText(err)}`);
  }
}

const drawSpaceSoon = rafThrottle(() => { if (activeTab() === 'space') drawSpace(); else S.dirty.add('space'); });

function limitOf(info) {
  const sp = spaceView();
  if (!sp.limit_on) return null;
  const v = toDisplay(info, sp.limit_si);
  return { value: v, si: sp.limit_si, op: sp.limit_op, text: `${sp.limit_op === 'ge' ? '≥' : '≤'} ${fmtNum(v, 4)} ${info.unit}`.trim() };
}

/** the heatmap of the shown grid study: z[iy][ix] in display units for the chosen slice */
function spaceMap() {
  const st = S.space;
  if (!st || st.kind !== 'grid' || !st.grid) return null;
  const sp = spaceView();
  const u = units();
  const info = metricInfo(sp.metric, u);
  const ns = st.grid.map((a) => a.n);
  const k = ns.length === 3 ? Math.min(Math.max(0, sp.slice | 0), ns[2] - 1) : 0;
  const [ax0, ax1] = st.grid;
  if (!ax1) return null;
  const col = st.metrics[sp.metric];
  const lim = limitOf(info);
  const z = [], veil = [];
  for (let j = 0; j < ns[1]; j++) {
    const row = [], vrow = [];
    for (let i = 0; i < ns[0]; i++) {
      const v = col[gridIndex(ns, i, j, k)];
      row.push(toDisplay(info, v));
      const ok = lim ? meets(v, { op: lim.op, si: lim.si }) : null;
      vrow.push(ok === null ? null : ok ? 0 : 1);
    }
    z.push(row); veil.push(vrow);
  }
  const sel = st.selected && st.selected.k === k ? { x: ax0.values[st.selected.i], y: ax1.values[st.selected.j] } : null;
  const slice = ns.length === 3 ? ` · ${fieldTitle(st.grid[2].field).replace(/ \[.*\]$/, '')} = ${fmtNum(st.grid[2].values[k], 5)} ${parseDescription(S.fields[st.grid[2].field].description).unit}` : '';
  return { x: ax0.values, y: ax1.values, z, veil: lim ? veil : null, info, limit: lim, selected: sel, slice: k,
    xTitle: fieldTitle(ax0.field), yTitle: fieldTitle(ax1.field), revision: `${st.id}-${u.len}-${u.amp}`,
    note: `${info.label}${info.unit ? ` [${info.unit}]` : ''}${slice}${st.final ? '' : ` · ${st.status === 'running' ? 'computing' : st.status} ${st.done} / ${st.total}`}` };
}

function spaceHists() {
  const st = S.space;
  if (!st || st.kind !== 'monte_carlo') return null;
  const sp = spaceView();
  const u = units();
  const names = [...new Set(sp.hist.filter(Boolean))];
  return names.map((name) => {
    const info = metricInfo(name, u);
    const raw = st.metrics[name] || [];
    const values = raw.filter((v) => v !== null && Number.isFinite(v)).map((v) => toDisplay(info, v));
    const p = st.percentiles ? st.percentiles[name] : percentilesOf(raw);
    const pct = Object.fromEntries(Object.entries(p || {}).map(([k, v]) => [k, toDisplay(info, v)]));
    return { info, values, pct, limit: name === sp.metric ? limitOf(info) : null };
  });
}

function renderSpaceSummary() {
  const st = S.space;
  const el = $('#space-summary');
  if (!st) { el.innerHTML = '<span class="muted">Set up a grid or a Monte Carlo study and run it; the study is stored and its link reopens it.</span>'; return; }
  const sp = spaceView();
  const u = units();
  const info = metricInfo(sp.metric, u);
  const col = st.metrics[sp.metric] || [];
  let have = 0, valid = 0, met = 0;
  const lim = limitOf(info);
  for (const v of col) {
    if (v === null) continue;
    valid++;
    if (lim && meets(v, lim)) met++;
  }
  have = st.final ? st.total : st.done;
  const badge = st.final ? '<span class="chk-badge ok">done</span>' : st.status === 'running' ? '<span class="chk-badge clear">computing</span>'
    : `<span class="chk-badge bad">${st.status}</span>`;
  const kind = st.kind === 'grid' ? `grid ${st.grid.map((a) => `${fieldTitle(a.field).replace(/ \[.*\]$/, '')} (${a.n})`).join(' × ')}` : `Monte Carlo, ${st.total} samples`;
  const frac = valid ? met / valid : null;
  const limText = lim ? `<span id="space-met" data-met="${met}" data-valid="${valid}">${info.short} ${lim.text}: <b>${met}</b> of ${valid} valid samples${frac !== null ? ` (${(100 * frac).toFixed(1)} %)` : ''}</span>` : '';
  const invalid = st.final && st.valid !== null && st.valid < st.total ? `<span class="stale-note">${st.total - st.valid} invalid samples</span>` : '';
  const link = st.final ? `<a class="toplink" href="/?study=${encodeURIComponent(st.id)}" target="_blank" rel="noopener" title="this study's own link (reopens it without recomputing)">study ${st.id}</a>` : `<code>${st.id}</code>`;
  el.innerHTML = `${badge}<span>${kind}</span><span class="muted">${have} / ${st.total}</span>${limText}${invalid}${link}`;
  const opened = st.opened ? `<span class="muted" id="space-opened">opened: ${st.opened}</span>` : '';
  if (opened) el.insertAdjacentHTML('beforeend', opened);
}

async function drawSpace() {
  S.dirty.delete('space');
  const st = S.space;
  const sp = spaceView();
  renderSpaceSummary();
  const row = $('#space-slice-row');
  const three = st && st.kind === 'grid' && st.grid && st.grid.length === 3;
  row.hidden = !three;
  if (three) {
    const a = st.grid[2];
    const k = Math.min(Math.max(0, sp.slice | 0), a.n - 1);
    const sl = $('#space-slice');
    sl.max = String(a.n - 1);
    sl.value = String(k);
    $('#space-slice-label').textContent = `${fieldTitle(a.field).replace(/ \[.*\]$/, '')} = ${fmtNum(a.values[k], 6)} ${parseDescription(S.fields[a.field].description).unit} (${k + 1} / ${a.n})`;
  }
  if (sp.kind === 'grid') await plotSpaceMap($('#plot-space-map'), spaceMap());
  else {
    const u = units();
    await plotSpaceHist($('#plot-space-hist'), spaceHists(), `${st ? st.id : ''}-${u.len}-${u.amp}`);
    const mc = st && st.kind === 'monte_carlo';
    const pct = mc ? (st.percentiles || Object.fromEntries(METRICS.map((m) => [m, percentilesOf(st.metrics[m])]))) : null;
    renderPercentiles($('#space-pct'), pct, u, { provisional: mc && !st.final, valid: mc ? (st.final ? st.valid : null) : null, total: mc ? st.total : null });
    if (!mc) $('#space-pct').innerHTML = '<div class="muted pad">The percentiles P1, P5, P50, P95 and P99 of every metric appear here.</div>';
  }
}

/** a map cell: the study's scenario with the cell's field values, into the parameter panel and solved */
function openSpaceCell(i, j) {
  const st = S.space;
  if (!st || st.kind !== 'grid') return;
  const ns = st.grid.map((a) => a.n);
  const k = ns.length === 3 ? Math.min(Math.max(0, spaceView().slice | 0), ns[2] - 1) : 0;
  const idx = gridIndex(ns, i, j, k);
  const cell = st.samples ? st.samples[idx] : Object.fromEntries(st.grid.map((a, q) => [a.field, a.values[[i, j, k][q]]]));
  const preset = S.byName[st.spec.preset] ? st.spec.preset : S.state.preset;
  const base = {};
  for (const [name, v] of Object.entries(st.spec.params || {})) if (name in S.fields) base[name] = v;
  if (preset !== S.state.preset) setPreset(preset);
  S.state.params = { ...clone(presetParams(preset)), ...base, ...cell };
  panel.setValues(S.state.params, presetParams(), S.byName[preset].provenance);
  updateChangedCount();
  updateSpringsApply();
  st.selected = { i, j, k };
  const info = metricInfo(spaceView().metric, units());
  st.opened = `${Object.entries(cell).map(([f, v]) => `${fieldTitle(f).replace(/ \[.*\]$/, '')} = ${fmtNum(v, 6)}`).join(', ')} → ${info.short} = ${fmtMetric(info, st.metrics[spaceView().metric][idx])} ${info.unit}`;
  document.getElementById('space-panel').dataset.opened = JSON.stringify(cell);
  syncURL();
  requestSolve(false);
  scheduleHeavy(60);
  drawSpaceSoon();
}

function wireSpace() {
  $('#space-kind').addEventListener('click', (e) => {
    const b = e.target.closest('button');
    if (!b) return;
    spaceView().kind = b.dataset.v === 'monte_carlo' ? 'monte_carlo' : 'grid';
    writeSpaceInputs();
    syncURL();
    // the plot of the other kind was hidden: fit it to its card again
    drawSpace().then(() => { for (const gd of $$('#space-panel .plot')) if (gd.data && gd.offsetParent) Plotly.Plots.resize(gd); });
  });
  const onInput = () => { readSpaceSettings(); writeSpaceInputs(); drawSpaceSoon(); };
  for (const e of $$('#space-axes select, #space-axes input, #space-metric, #space-limit-on, #space-limit-op, #space-limit, #space-mc-n, #space-mc-seed, .space-hist')) {
    e.addEventListener('change', onInput);
  }
  $('#space-mc tbody').addEventListener('change', onInput);
  $('#space-mc tbody').addEventListener('click', (e) => {
    const b = e.target.closest('.mc-rm');
    if (!b) return;
    const sp = spaceView();
    sp.mc.fields.splice(Number(b.closest('tr').dataset.row), 1);
    writeSpaceInputs();
    syncURL();
  });
  $('#space-mc-add').addEventListener('click', () => {
    const sp = spaceView();
    const used = new Set(sp.mc.fields.map((r) => r.field));
    const next = ['k2y_N_per_m', 'k1x_N_per_m', 'k1y_N_per_m', 'binding_coefficient', 'm2_kg', ...numericFields()].find((f) => !used.has(f));
    if (next && sp.mc.fields.length < 10) sp.mc.fields.push({ field: next, dist: 'normal', pct: 10 });
    writeSpaceInputs();
    syncURL();
  });
  $('#space-slice').addEventListener('input', (e) => { spaceView().slice = Number(e.target.value); syncURL(); drawSpaceSoon(); });
  $('#space-run').addEventListener('click', runSpace);
  $('#space-cancel').addEventListener('click', cancelSpace);
  $('#space-csv').addEventListener('click', () => { if (S.space && S.space.final) download(`flipflow-study-${S.space.id}.csv`, spaceCSV(S.space)); });
  const gd = $('#plot-space-map');
  plotSpaceMap(gd, null).then(() => {
    gd.on('plotly_click', (ev) => {
      const pt = ev && ev.points && ev.points.find((p) => p.data && p.data.uid === 'space-map');
      if (pt && Array.isArray(pt.pointNumber)) openSpaceCell(pt.pointNumber[1], pt.pointNumber[0]);
    });
  });
}

/* ------------------------------------------------------------------ 3D view (viser, /api/viewer) */

const VIEWER_DEBOUNCE_MS = 150;
const LOOPBACK = /^(localhost|127(\.\d{1,3}){3}|\[::1\]|::1)$/;

/** the viewer's URL names its bind host; a page reached through another host name asks that host */
function viewerURL(url) {
  if (!url || LOOPBACK.test(location.hostname)) return url;
  try {
    const h = new URL(url).hostname;
    return url.split(`//${h}:`).join(`//${location.hostname}:`);
  } catch (_) {
    return url;
  }
}

function viewerState(text, bad = false) {
  const el = $('#viewer-state');
  el.textContent = text;
  el.classList.toggle('err-text', bad);
}

/** once per page load: a fresh page token and the iframe URL carrying it */
async function setupViewer() {
  const body = $('#viewer-body');
  try {
    const info = await getJSON('/api/viewer');
    if (info.enabled && info.url) {
      S.viewer = { enabled: true, token: info.token || null, url: viewerURL(info.url), key: null, revision: null, pending: null, timer: null };
      const p = $('#viewer-panel');
      if (S.viewer.token) p.dataset.token = S.viewer.token;
      p.dataset.url = S.viewer.url;
      $('#viewer-open').href = S.viewer.url;
      $('#viewer-open').hidden = false;
      body.innerHTML = '<span class="muted">The 3D viewer loads when this tab is shown.</span>';
      if (activeTab() === 'viewer') mountViewer();
      if (S.res && !S.invalid && S.lastAccepted) scheduleViewerScene(S.lastAccepted);
    } else {
      S.viewer = { enabled: false };
      body.innerHTML = '<span class="muted">The 3D viewer is not enabled on this server (start it with the viewer enabled to see the screen body move in 3D).</span>';
    }
  } catch (err) {
    S.viewer = { enabled: false };
    body.innerHTML = '';
    const m = document.createElement('span');
    m.className = 'muted';
    m.textContent = `3D viewer unavailable: ${err.message}`;
    body.append(m);
  }
}

/** the iframe, created the first time the 3D tab is shown (a hidden WebGL canvas has no size) */
function mountViewer() {
  const v = S.viewer;
  if (!v || !v.enabled || $('#viewer-body iframe')) return;
  const body = $('#viewer-body');
  body.textContent = '';
  const frame = document.createElement('iframe');
  frame.src = v.url;
  frame.title = 'flipflow 3D viewer';
  frame.className = 'viewer-frame';
  frame.setAttribute('allow', 'fullscreen');
  if (v.token) frame.dataset.token = v.token;
  body.append(frame);
}

/** after every accepted solve: post its scenario for this page's token (debounced; the newest wins) */
function scheduleViewerScene(scenario) {
  S.lastAccepted = scenario;
  const v = S.viewer;
  if (!v || !v.enabled || !v.token) return;
  v.pending = scenario;
  clearTimeout(v.timer);
  v.timer = setTimeout(postViewerScene, VIEWER_DEBOUNCE_MS);
}

async function postViewerScene() {
  const v = S.viewer;
  if (!v || !v.pending || S.invalid) return;
  const body = { token: v.token, preset: v.pending.preset, params: v.pending.params };
  const key = JSON.stringify(body);
  if (key === v.key) return;
  const tk = ch.viewer.start();
  try {
    const r = await busyRetry(() => postJSON('/api/viewer/scene', body, tk.signal), tk.signal, { honourRetryAfter: true });
    if (!tk.current()) return;
    v.key = key;
    v.revision = r.revision;
    const n = Object.keys(body.params).length;
    $('#viewer-panel').dataset.revision = String(r.revision);
    viewerState(`scene: ${body.preset}${n ? ` + ${n} change${n > 1 ? 's' : ''}` : ''} · revision ${r.revision}`);
    document.dispatchEvent(new CustomEvent('ff:viewer', { detail: { revision: r.revision, key } }));
  } catch (err) {
    if (isAbort(err) || !tk.current()) return;
    v.key = null;
    viewerState(`3D scene not updated: ${errText(err)}`, true);
  }
}

/* ------------------------------------------------------------------ UI wiring */

function onParamChange(name, value, opts) {
  S.state.params[name] = value;
  panel.setValue(name, value);
  updateChangedCount();
  if (name === 'k2x_N_per_m' || name === 'k2y_N_per_m') updateSpringsApply();
  syncURL();
  requestSolve(!!opts.live);
  scheduleHeavy(opts.live ? SETTLE_MS : 60);
}

function updateChangedCount() {
  const n = Object.keys(paramDiff(S.state.params, presetParams())).length;
  $('#changed-count').textContent = n ? `${n} changed` : 'preset values';
}

function setPreset(name) {
  S.state.preset = name;
  S.state.params = clone(presetParams(name));
  $('#preset-select').value = name;
  const p = S.byName[name];
  $('#preset-note').innerHTML = '';
  const t = document.createElement('b');
  t.textContent = `${p.title}. `;
  $('#preset-note').append(t, p.description);
  $('#preset-note').title = p.description;
  panel.setValues(S.state.params, presetParams(), p.provenance);
  updateChangedCount();
}

function applyUnits() {
  const u = S.state.view.units;
  for (const seg of $$('.seg[data-unit]')) for (const b of seg.querySelectorAll('button')) b.classList.toggle('on', b.dataset.v === u[seg.dataset.unit]);
  for (const e of $$('.freq-unit')) e.textContent = units().freqLabel;
  writeRangeInputs();
}

function writeRangeInputs() {
  const u = units();
  const sw = S.state.view.sweep;
  const st = S.state.view.study;
  const f = (hz) => fmtNum(u.freq_(hz), 6);
  $('#sweep-fmin').value = f(sw.f_min_hz);
  $('#sweep-fmax').value = f(sw.f_max_hz);
  $('#sweep-n').value = sw.n_points;
  $('#sweep-impact').checked = sw.with_impact;
  $('#sweep-logy').checked = sw.logy;
  $('#sweep-quantity').value = sw.quantity;
  $('#study-fmin').value = f(st.f_min_hz);
  $('#study-fmax').value = f(st.f_max_hz);
  $('#study-n').value = st.n_points;
  $('#study-logy').checked = !!st.logy;
  $('#study-field').value = st.field;
  $('#study-values').value = st.values.map((v) => fmtNum(v, 6)).join(', ');
  $('#study-unit').textContent = S.fields[st.field] ? `[${parseDescription(S.fields[st.field].description).unit}]` : '';
  $('#time-duration').value = S.state.view.time.duration_s;
  $('#time-spp').value = S.state.view.time.samples_per_period;
  writeChecksInputs();
  writeWindowInputs();
  writeRunupInputs();
  writeSpringsInputs();
  writeSpaceInputs();
}

async function redrawAll() {
  await renderSolve();
  S.dirty.add('sweep'); S.dirty.add('transient'); S.dirty.add('study'); S.dirty.add('window'); S.dirty.add('runup'); S.dirty.add('space');
  await drawTab(activeTab());
}

async function drawTab(tab) {
  if (tab === 'steady' && S.dirty.has('steady')) await drawSteady();
  if (tab === 'sweep' && (S.dirty.has('sweep') || !$('#plot-sweep').data)) await drawSweep();
  if (tab === 'transient' && (S.dirty.has('transient') || !$('#plot-transient').data)) await drawTime();
  if (tab === 'study' && (S.dirty.has('study') || !$('#plot-study').data)) await drawStudy();
  if (tab === 'window' && (S.dirty.has('window') || !$('#plot-window').data)) await drawWindow();
  if (tab === 'runup' && (S.dirty.has('runup') || !$('#plot-runup').data)) await drawRunup();
  if (tab === 'space' && (S.dirty.has('space') || !$('#plot-space-map').data || !$('#plot-space-hist').data)) await drawSpace();
}

function showTab(tab, { fromUser = false } = {}) {
  if (!$(`.tab-panel[data-tab="${tab}"]`)) tab = 'steady';
  S.state.view.tab = tab;
  for (const b of $$('.tabs button')) { b.classList.toggle('on', b.dataset.tab === tab); b.setAttribute('aria-selected', String(b.dataset.tab === tab)); }
  for (const p of $$('.tab-panel')) p.hidden = p.dataset.tab !== tab;
  drawTab(tab).then(() => { for (const gd of $$(`.tab-panel[data-tab="${tab}"] .plot`)) if (gd.data) Plotly.Plots.resize(gd); });
  if (fromUser) {
    syncURL();
    if (tab === 'study' && S.state.view.study.ran) ensureStudy();
    scheduleHeavy(0);
  }
  if (tab === 'runup' && S.state.view.runup.ran && !S.runup && !S.keys.runup && S.res) runRunup(); // a restored view: run once
  if (tab === 'springs') ensureSprings();
  if (tab === 'viewer') mountViewer();
}

function numberIn(id, lo, hi) {
  const text = $(id).value.trim();
  const v = Number(text);
  if (text === '' || !Number.isFinite(v) || v < lo || v > hi) { $(id).classList.add('bad'); return null; }
  $(id).classList.remove('bad');
  return v;
}

function readSweepSettings() {
  const u = units();
  const sw = S.state.view.sweep;
  const fmin = numberIn('#sweep-fmin', u.freq_(F_MIN_HZ), u.freq_(F_MAX_HZ));
  const fmax = numberIn('#sweep-fmax', u.freq_(F_MIN_HZ), u.freq_(F_MAX_HZ));
  const n = numberIn('#sweep-n', 2, 1000);
  if (fmin !== null && fmax !== null && u.freqToHz(fmax) > u.freqToHz(fmin)) { sw.f_min_hz = u.freqToHz(fmin); sw.f_max_hz = u.freqToHz(fmax); }
  else $('#sweep-fmax').classList.add('bad');
  if (n !== null) sw.n_points = Math.round(n);
  sw.with_impact = $('#sweep-impact').checked;
  sw.logy = $('#sweep-logy').checked;
  sw.quantity = $('#sweep-quantity').value;
  syncURL();
}

function readStudySettings() {
  const u = units();
  const st = S.state.view.study;
  st.field = $('#study-field').value;
  const vals = $('#study-values').value.split(/[,;\s]+/).filter(Boolean).map(Number);
  const fd = S.fields[st.field];
  if (vals.length && vals.length <= 8 && vals.every((v) => Number.isFinite(v) && v >= fd.min && v <= fd.max)) { st.values = vals; $('#study-values').classList.remove('bad'); }
  else $('#study-values').classList.add('bad');
  const fmin = numberIn('#study-fmin', u.freq_(F_MIN_HZ), u.freq_(F_MAX_HZ));
  const fmax = numberIn('#study-fmax', u.freq_(F_MIN_HZ), u.freq_(F_MAX_HZ));
  if (fmin !== null && fmax !== null && u.freqToHz(fmax) > u.freqToHz(fmin)) { st.f_min_hz = u.freqToHz(fmin); st.f_max_hz = u.freqToHz(fmax); }
  else $('#study-fmax').classList.add('bad');
  const n = numberIn('#study-n', 2, 300);
  if (n !== null) st.n_points = Math.round(n);
  st.logy = $('#study-logy').checked;
  $('#study-unit').textContent = `[${parseDescription(S.fields[st.field].description).unit}]`;
  syncURL();
}

function quickStudy(field) {
  const st = S.state.view.study;
  st.field = field;
  if (field === 'material_mass_kg') st.values = [5000, 6000, 7000];
  else if (field === 'binding_coefficient') st.values = [0.2, 0.3, 0.4];
  else if (field === 'panel_accel_g') {
    const T = S.state.params.panel_accel_g;
    st.values = [0.8, 1.0, 1.2].map((k) => Number((k * T).toPrecision(6)));
  }
  st.ran = true;
  writeRangeInputs();
  syncURL();
  ensureStudy(true);
}

async function pinA() {
  if (!S.res) return;
  ch.solveA.abort(); ch.sweepA.abort(); ch.timeA.abort();
  const same = (k) => S.keys[k] === JSON.stringify(k === 'sweep' ? sweepBody(S.state.preset, S.state.params) : timeBody(S.state.preset, S.state.params));
  S.caseA = {
    preset: S.state.preset, params: clone(S.state.params), solve: S.res,
    sweep: same('sweep') && S.sweep && S.sweep.complete ? S.sweep : null, time: same('time') && S.time && S.time.complete ? S.time : null,
    keys: { sweep: null, time: null },
  };
  if (S.caseA.sweep) S.caseA.keys.sweep = S.keys.sweep;
  if (S.caseA.time) S.caseA.keys.time = S.keys.time;
  syncURL();
  await redrawAll();
  scheduleHeavy(0);
}

async function loadCaseA(spec) {
  if (!spec || !S.byName[spec.preset]) return;
  const params = { ...clone(presetParams(spec.preset)), ...spec.params };
  const A = { preset: spec.preset, params, solve: null, sweep: null, time: null, keys: { sweep: null, time: null } };
  S.caseA = A;
  try {
    A.solve = await postJSON('/api/solve', solveBody(A.preset, A.params), ch.solveA.start().signal);
  } catch (err) {
    if (!isAbort(err)) showErrors(err, 'case A');
  }
}

function clearA() {
  ch.solveA.abort(); ch.sweepA.abort(); ch.timeA.abort();
  S.caseA = null;
  S.state.view.caseA = null;
  syncURL();
  redrawAll();
}

async function share() {
  const btn = $('#share-btn');
  btn.disabled = true;
  try {
    syncURL();
    const view = { ...clone(S.state.view), caseA: S.caseA ? { preset: S.caseA.preset, params: paramDiff(S.caseA.params, presetParams(S.caseA.preset)) } : null };
    const n = Object.keys(paramDiff(S.state.params, presetParams())).length;
    const title = `${S.state.preset}${n ? ` + ${n} change${n > 1 ? 's' : ''}` : ''}`;
    const r = await postJSON('/api/scenarios', { preset: S.state.preset, params: S.state.params, title, view });
    const link = location.origin + r.url;
    $('#share-box').hidden = false;
    $('#share-link').value = link;
    $('#share-link').select();
    history.replaceState(null, '', r.url + encodeHash({ ...S.state, view }, presetParams()));
    await copyLink(link);
  } catch (err) {
    showErrors(err, 'share');
  } finally {
    btn.disabled = false;
  }
}

async function copyLink(link) {
  const msg = $('#share-msg');
  try {
    if (!navigator.clipboard || !window.isSecureContext) throw new Error('no clipboard');
    await navigator.clipboard.writeText(link);
    msg.textContent = 'copied to the clipboard';
  } catch (_) {
    $('#share-link').select();
    let ok = false;
    try { ok = document.execCommand('copy'); } catch (_e) { ok = false; }
    msg.textContent = ok ? 'copied to the clipboard' : 'select the link and copy it (Ctrl+C)';
  }
}

function exportJSON() {
  const data = {
    flipflow: 'dashboard export', exported_at: new Date().toISOString(), page: location.href,
    scenario: { preset: S.state.preset, params: S.state.params, changed: paramDiff(S.state.params, presetParams()) },
    view: S.state.view,
    results: { solve: S.res, sweep: S.sweep, time: S.time, study: S.study,
      design_space: S.space && S.space.final ? { id: S.space.id, spec: S.space.spec, samples: S.space.samples, metrics: S.space.metrics, units: S.space.units,
        percentiles: S.space.percentiles } : null,
      window: S.window && S.window.res, runup: S.runup && S.runup.res, springs: S.springs && S.springs.res },
    case_A: S.caseA ? { preset: S.caseA.preset, params: S.caseA.params, solve: S.caseA.solve, sweep: S.caseA.sweep } : null,
  };
  downloadJSON(data, `flipflow-${S.state.preset}`);
}

function filterFields(text) {
  const t = text.trim().toLowerCase();
  for (const row of $$('.field')) {
    const name = row.dataset.field;
    const desc = (S.fields[name].description || '').toLowerCase();
    row.hidden = !!t && !name.toLowerCase().includes(t) && !desc.includes(t);
  }
  for (const g of $$('details.group')) {
    const any = [...g.querySelectorAll('.field')].some((r) => !r.hidden);
    g.hidden = !any;
    if (t && any) g.open = true;
  }
}

function wire() {
  $('#preset-select').addEventListener('change', (e) => {
    setPreset(e.target.value);
    syncURL();
    requestSolve(false);
    scheduleHeavy(60);
  });
  $('#reset-all').addEventListener('click', () => {
    setPreset(S.state.preset);
    syncURL();
    requestSolve(false);
    scheduleHeavy(60);
  });
  for (const seg of $$('.seg[data-unit]')) {
    seg.addEventListener('click', (e) => {
      const b = e.target.closest('button');
      if (!b) return;
      S.state.view.units[seg.dataset.unit] = b.dataset.v;
      applyUnits();
      syncURL();
      redrawAll();
    });
  }
  for (const b of $$('.tabs button')) b.addEventListener('click', () => showTab(b.dataset.tab, { fromUser: true }));
  $('#pin-a').addEventListener('click', pinA);
  $('#clear-a').addEventListener('click', clearA);
  $('#share-btn').addEventListener('click', share);
  $('#share-copy').addEventListener('click', () => copyLink($('#share-link').value));
  $('#share-close').addEventListener('click', () => { $('#share-box').hidden = true; });
  $('#export-json').addEventListener('click', exportJSON);
  $('#headline-csv').addEventListener('click', headlineCSV);
  $('#study-csv-table').addEventListener('click', studyCSV);
  $('#param-filter').addEventListener('input', (e) => filterFields(e.target.value));
  for (const b of $$('[data-csv]')) b.addEventListener('click', () => { const gd = $(`#${b.dataset.csv}`); if (gd.data) downloadCSV(gd, `flipflow-${b.dataset.csv.replace('plot-', '')}`); });
  for (const b of $$('[data-png]')) b.addEventListener('click', () => { const gd = $(`#${b.dataset.png}`); if (gd.data) downloadPNG(gd, `flipflow-${b.dataset.png.replace('plot-', '')}`); });

  for (const id of ['#sweep-fmin', '#sweep-fmax', '#sweep-n', '#sweep-impact']) $(id).addEventListener('change', () => { readSweepSettings(); ensureSweep(); if (S.caseA) ensureSweepA(); });
  for (const id of ['#sweep-logy', '#sweep-quantity']) $(id).addEventListener('change', () => { readSweepSettings(); drawSweep(); });
  $('#sweep-run').addEventListener('click', () => { readSweepSettings(); ensureSweep(true); });
  for (const id of ['#time-duration', '#time-spp']) {
    $(id).addEventListener('change', () => {
      const d = numberIn('#time-duration', 0.01, 60);
      const spp = numberIn('#time-spp', 8, 512);
      if (d !== null) S.state.view.time.duration_s = d;
      if (spp !== null) S.state.view.time.samples_per_period = Math.round(spp);
      syncURL();
      ensureTime();
      if (S.caseA) ensureTimeA();
    });
  }
  $('#time-run').addEventListener('click', () => ensureTime(true));
  for (const id of ['#study-field', '#study-values', '#study-fmin', '#study-fmax', '#study-n']) $(id).addEventListener('change', readStudySettings);
  $('#study-logy').addEventListener('change', () => { readStudySettings(); if (S.study) S.study.settings.logy = S.state.view.study.logy; drawStudy(); });
  $('#study-run').addEventListener('click', () => { readStudySettings(); S.state.view.study.ran = true; syncURL(); ensureStudy(true); });
  for (const b of $$('.quick')) b.addEventListener('click', () => quickStudy(b.dataset.study));

  for (const id of ['#chk-margin', '#chk-h', '#chk-shear', '#chk-comp']) $(id).addEventListener('change', readChecksSettings);
  $('#chk-use-h').addEventListener('change', (e) => setUseSpringH(e.target.checked));
  $('#sp-use-h').addEventListener('change', (e) => setUseSpringH(e.target.checked));
  $('#chk-defaults').addEventListener('click', () => {
    S.state.view.checks = clone(DEFAULT_VIEW.checks);
    for (const id of ['#chk-margin', '#chk-h', '#chk-shear', '#chk-comp']) $(id).classList.remove('bad');
    writeChecksInputs();
    syncURL();
    requestSolve(false);
  });
  $('#checks-csv').addEventListener('click', () => { if (S.res && S.res.design_checks) download('flipflow-design-checks.csv', checksCSV(S.res.design_checks)); });

  for (const id of ['#win-fmin', '#win-fmax', '#win-n', '#win-amin', '#win-amax', '#win-rel', '#win-margin']) {
    $(id).addEventListener('change', () => { if (readWindowSettings() && S.state.view.window.ran) ensureWindow(); });
  }
  $('#win-run').addEventListener('click', () => {
    if (!readWindowSettings()) return;
    S.state.view.window.ran = true;
    syncURL();
    ensureWindow(true);
  });
  $('#window-use').addEventListener('click', useWindowSpeed);
  $('#window-csv-table').addEventListener('click', () => { if (S.window) download('flipflow-window-table.csv', windowCSV(S.window.res)); });

  for (const id of ['#ru-direction', '#ru-ramp', '#ru-settle', '#ru-impact']) $(id).addEventListener('change', readRunupSettings);
  $('#ru-run').addEventListener('click', () => { if (readRunupSettings()) runRunup(); });
  $('#runup-csv-peaks').addEventListener('click', runupPeaksCSV);

  for (const id of ['#sp-a', '#sp-b', '#sp-h', '#sp-count', '#sp-material', '#sp-E', '#sp-G', '#sp-hs']) $(id).addEventListener('change', readSpringsSettings);
  $('#springs-apply').addEventListener('click', applySprings);
  $('#springs-csv').addEventListener('click', () => { if (S.springs) download('flipflow-springs.csv', springsCSV(S.springs.res)); });
  wireSpace();
  window.addEventListener('resize', rafThrottle(() => { for (const gd of $$('.tab-panel:not([hidden]) .plot')) if (gd.data) Plotly.Plots.resize(gd); }));
}

/* setupViewer, mountViewer, scheduleViewerScene: see the 3D view section above */

async function initialState() {
  let st = { preset: S.presets.default, params: clone(presetParams(S.presets.default)), view: mergeView({}) };
  const m = /^\/s\/([^/]+)\/?$/.exec(location.pathname);
  if (m) {
    try {
      const sc = await getJSON(`/api/scenarios/${encodeURIComponent(m[1])}`);
      if (S.byName[sc.preset]) st = { preset: sc.preset, params: { ...clone(presetParams(sc.preset)), ...sc.params }, view: mergeView(sc.view) };
    } catch (err) {
      showErrors(err, 'shared scenario');
    }
  }
  const fromHash = decodeHash(location.hash, S.byName, S.fields);
  const out = fromHash || st;
  const study = new URLSearchParams(location.search).get('study'); // the link POST /api/studies answers: /?study=<id>
  if (study && /^[A-Za-z0-9_-]{1,64}$/.test(study)) {
    out.view.space = { ...out.view.space, id: study };
    if (!fromHash) out.view.tab = 'space';
  }
  return out;
}

async function boot() {
  try {
    S.presets = await getJSON('/api/presets');
  } catch (err) {
    document.body.innerHTML = `<div class="error-banner">flipflow: cannot load /api/presets — ${err.message}</div>`;
    return;
  }
  for (const p of S.presets.presets) S.byName[p.name] = p;
  S.fields = S.presets.fields;
  const sel = $('#preset-select');
  for (const p of S.presets.presets) {
    const o = document.createElement('option');
    o.value = p.name;
    o.textContent = p.name;
    o.title = p.description;
    sel.append(o);
  }
  fillSpaceSelects();
  const studySel = $('#study-field');
  for (const [name, f] of Object.entries(S.fields)) {
    if ('choices' in f) continue;
    const o = document.createElement('option');
    o.value = name;
    o.textContent = f.description;
    studySel.append(o);
  }
  panel = new ParamPanel($('#param-groups'), S.fields, onParamChange, (collapsed) => { S.state.view.collapsed = collapsed; syncURL(); });
  wire();
  setupViewer();

  const st = await initialState();
  setPreset(st.preset);
  S.state.params = st.params;
  S.state.view = st.view;
  panel.setValues(S.state.params, presetParams(), S.byName[S.state.preset].provenance);
  panel.setCollapsed(S.state.view.collapsed || []);
  updateChangedCount();
  applyUnits();
  if (st.view.caseA) await loadCaseA(st.view.caseA);
  showTab(S.state.view.tab);
  S.inputSeq++;
  S.inputAt = performance.now();
  await runSolve(); // the headline first, then the streams
  scheduleHeavy(0);
  if (S.state.view.study.ran) ensureStudy();
  ensureSprings();
  if (activeTab() === 'runup' && S.state.view.runup.ran && !S.runup && !S.keys.runup) runRunup();
  drawStudy();
  if (S.state.view.space.id) openStoredStudy(S.state.view.space.id);
  syncURL();
  window.flipflow = { S, ready: true };
  document.documentElement.dataset.ready = '1';
}

boot();
