// flipflow dashboard: wires the modules.
//
//   lib/schema.js   fields, bounds, defaults, limits and metric names of GET /api/schema
//   lib/store.js    the page state (preset, params, view) and the results on screen
//   lib/request.js  the one request helper (channels, abort, 503 retry, NDJSON)
//   lib/units.js    every unit conversion; lib/view.js the view's defaults, typed merge and URL hash
//   live.js         slider -> /api/solve -> one redraw per animation frame of the summary and the visible tab
//   tabs/*.js       one module per tab (its inputs, requests and plots); share.js links and exports
//
// A slider change: ParamPanel -> setParam -> live.requestSolve -> /api/solve -> S.res -> live.frame():
// summary tables, every tab's onSolved(), the visible tab's draw() -> 'ff:rendered'. Once the inputs
// settle, the tabs' heavy requests (sweep, transient, window, ...) run one at a time.

/* global Plotly */
import { $, $$, option } from './lib/dom.js';
import { loadSchema, paperStudies, preset, presetNames, schema } from './lib/schema.js';
import { S, emit, view } from './lib/store.js';
import { app, activeTab, presetParams } from './lib/app.js';
import { TABS, clone, defaultView, paramDiff } from './lib/view.js';
import { NOTHING_PLOTTED, downloadPNG, explain, plotButton } from './lib/export.js';
import { ParamPanel } from './ui/params.js';
import { renderTargets } from './ui/targets.js';
import { drawShown, invalidate, invalidateAll, requestSolve, runSolve, setPanel } from './live.js';
import { initialState, syncURL, wireShare } from './share.js';
import { wireDesignReport } from './designreport.js';
import { showTrustLine } from './ui/trust.js';
import { TAB, tabs } from './tabs/index.js';
import { paperValues } from './tabs/study.js';
import { pullViewerSettings } from './tabs/viewer.js';
import { loadCaseA, wireCompare } from './compare.js';
import { dragSpeed, moveSpeed, sameMachineRange, setSpeedPanel, wireSpeed, writeSpeedMode } from './speed.js';

const SETTLE_MS = 350; // heavy requests run this long after the last change
let panel;
let heavyTimer = null;

function scheduleHeavy(delay = SETTLE_MS) {
  clearTimeout(heavyTimer);
  heavyTimer = setTimeout(runHeavy, delay);
}

/** the heavy requests once the solve has validated the inputs: the visible tab's first */
function runHeavy() {
  if (S.invalid) return;
  if (!S.res || S.solved.covers !== S.inputSeq) { scheduleHeavy(50); return; }
  const first = TAB[activeTab()];
  for (const t of [first, ...tabs().filter((x) => x !== first)]) if (t && t.settle) t.settle();
}

function updateChangedCount() {
  const n = Object.keys(paramDiff(S.state.params, presetParams())).length;
  $('#changed-count').textContent = n ? `${n} changed` : 'preset values';
}

function afterParams(live) {
  updateChangedCount();
  for (const t of tabs()) if (t.onParams) t.onParams();
  syncURL();
  requestSolve(live);
  scheduleHeavy(live ? SETTLE_MS : 60);
  emit('params');
}

/** scenario fields set from a tab or the panel: the panel follows, then solve */
function setParams(values, { live = false } = {}) {
  S.move = null; // a change of its own ends a speed move (its fields are already in the inputs)
  for (const [k, v] of Object.entries(values)) {
    S.state.params[k] = v;
    panel.setValue(k, v);
  }
  afterParams(live);
}

/** fields a solve computed (a speed move's T, t1, m0e, n) into the inputs, without solving again */
function adoptParams(values) {
  for (const [k, v] of Object.entries(values)) {
    S.state.params[k] = v;
    panel.setValue(k, v);
  }
  updateChangedCount();
  for (const t of tabs()) if (t.onParams) t.onParams();
  syncURL();
  emit('params');
}

/** a field changed in the panel; a new speed moves the machine (speed.js) */
function onPanel(name, value, opts) {
  if (name !== 'speed_rpm' || opts.reset) setParams({ [name]: value }, opts);
  else if (opts.live) dragSpeed(value);
  else moveSpeed(value);
}

/** the speed slider spans only speeds the same machine can run at (the last solve says which) */
const speedRangeChanged = () => panel.limitSpan('speed_rpm', sameMachineRange());

function showPreset(name) {
  S.state.preset = name;
  $('#preset-select').value = name;
  const p = preset(name);
  const note = $('#preset-note');
  note.textContent = '';
  note.append(Object.assign(document.createElement('b'), { textContent: `${p.title}. ` }), p.description);
  panel.setValues(S.state.params, presetParams(), p.provenance, p.designRanges);
  speedRangeChanged();
  updateChangedCount();
}

/** a whole scenario (another preset, a map cell): the panel shows it, then solve */
function setScenario(name, params) {
  S.state.params = { ...params };
  showPreset(name);
  afterParams(false);
}

function applyUnits() {
  const u = view().units;
  for (const seg of $$('.seg[data-unit]')) for (const b of seg.querySelectorAll('button')) b.classList.toggle('on', b.dataset.v === u[seg.dataset.unit]);
  for (const e of $$('.freq-unit')) e.textContent = u.freq === 'rpm' ? 'rpm' : 'Hz';
  for (const t of tabs()) if (t.writeInputs) t.writeInputs();
  writeSpeedMode();
}

function showTab(tab, { fromUser = false } = {}) {
  if (!TABS.includes(tab) || !$(`.tab-panel[data-tab="${tab}"]`)) tab = 'steady';
  if (fromUser && view().tab === 'viewer' && tab !== 'viewer') pullViewerSettings().then(syncURL); // the 3D GUI's settings into the URL
  view().tab = tab;
  for (const b of $$('.tabs button[data-tab]')) { b.classList.toggle('on', b.dataset.tab === tab); b.setAttribute('aria-selected', String(b.dataset.tab === tab)); }
  for (const p of $$('.tab-panel')) p.hidden = p.dataset.tab !== tab;
  drawShown().then(() => { for (const gd of $$(`.tab-panel[data-tab="${tab}"] .plot`)) if (gd.data) Plotly.Plots.resize(gd); });
  const t = TAB[tab];
  if (t && t.onShow) t.onShow();
  if (fromUser) { syncURL(); scheduleHeavy(0); }
}

/** a design target changed: every tab is judged again (the solve, then the heavy tabs) */
function retarget() {
  syncURL();
  invalidateAll();
  requestSolve(false);
  scheduleHeavy(60);
}

/** tab clicks from here on (before, early.js shows the clicked tab and remembers it) */
function wireTabs() {
  window.flipflowWired = true;
  for (const b of $$('.tabs button[data-tab]')) b.addEventListener('click', () => showTab(b.dataset.tab, { fromUser: true }));
}

function wire() {
  $('#preset-select').addEventListener('change', (e) => setScenario(e.target.value, preset(e.target.value).params));
  $('#reset-all').addEventListener('click', () => setScenario(S.state.preset, presetParams()));
  for (const seg of $$('.seg[data-unit]')) {
    seg.addEventListener('click', (e) => {
      const b = e.target.closest('button');
      if (!b) return;
      view().units[seg.dataset.unit] = b.dataset.v;
      applyUnits();
      syncURL();
      invalidateAll();
      emit('units');
    });
  }
  $('#param-filter').addEventListener('input', (e) => panel.filter(e.target.value));
  for (const b of $$('[data-csv]')) plotButton(b, $(`#${b.dataset.csv}`), `flipflow-${b.dataset.csv.replace('plot-', '')}`);
  for (const b of $$('[data-png]')) {
    b.addEventListener('click', () => {
      const gd = $(`#${b.dataset.png}`);
      explain(b, gd.data ? '' : NOTHING_PLOTTED);
      if (gd.data) downloadPNG(gd, `flipflow-${b.dataset.png.replace('plot-', '')}`, b.closest('.card').querySelector('.card-title').textContent);
    });
  }
  window.addEventListener('resize', () => requestAnimationFrame(() => { for (const gd of $$('.tab-panel:not([hidden]) .plot')) if (gd.data) Plotly.Plots.resize(gd); }));
  wireShare();
  wireDesignReport();
  wireCompare();
  wireSpeed();
  for (const t of tabs()) t.init();
}

async function boot() {
  try {
    await loadSchema();
  } catch (err) {
    document.body.innerHTML = '';
    document.body.append(Object.assign(document.createElement('div'), { className: 'error-banner', textContent: `flipflow: cannot load the schema — ${err.message}` }));
    return;
  }
  const sc = schema();
  Object.assign(app, { setParams, adoptParams, setScenario, requestSolve, scheduleHeavy, syncURL, invalidate, moveSpeed, speedRangeChanged, retarget });
  const paper = paperStudies()[0]; // the study shown first: the paper's first
  S.defaults = defaultView(preset(sc.default_preset).params, { field: paper.field, values: paperValues(paper, preset(sc.default_preset).params) });
  S.state.view = clone(S.defaults);
  window.flipflow = { S, ready: false };
  for (const name of presetNames()) $('#preset-select').append(option(name, name, preset(name).description));
  panel = new ParamPanel($('#param-groups'), onPanel, (collapsed) => { view().collapsed = collapsed; syncURL(); });
  panel.ownProvenance = () => view().provenance;
  setPanel(panel);
  setSpeedPanel(panel);
  wire();

  const st = await initialState(sc.default_preset);
  S.state.params = st.params;
  S.state.view = st.view;
  showPreset(st.preset);
  panel.setCollapsed(view().collapsed);
  renderTargets($('#targets-panel'), retarget);
  applyUnits();
  if (view().caseA) await loadCaseA(view().caseA);
  if (window.flipflowEarlyTab) view().tab = window.flipflowEarlyTab; // clicked before the modules were wired (early.js)
  showTab(view().tab);
  wireTabs();
  await TAB.viewer.ready; // the first solve carries the page's 3D token
  S.inputSeq++;
  S.inputAt = performance.now();
  await runSolve(); // the headline first, then the streams
  scheduleHeavy(0);
  showTrustLine(); // after the first solve: the summary's one-off computation does not delay the headline
  for (const t of tabs()) if (t.boot) t.boot();
  syncURL();
  window.flipflow.ready = true;
  document.documentElement.dataset.ready = '1';
}

boot();
