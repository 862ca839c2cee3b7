// Design-space tab (/api/studies): a grid map of a metric over 2–3 fields or a Monte Carlo tolerance
// study; started on request, its progress streamed into the map or the histograms, reopened by id.

/* global Plotly */
import { $, $$, busy, dispatch, errText, message, progress, status as setStatus } from '../lib/dom.js';
import { Channel, postJSON } from '../lib/request.js';
import { appURL } from '../lib/url.js';
import { fieldNames, fieldTitle, fieldUnit, limit, metricNames, numericFields, presetNames } from '../lib/schema.js';
import { S, units, view } from '../lib/store.js';
import { app, presetParams } from '../lib/app.js';
import { clone } from '../lib/view.js';
import { tableButton } from '../lib/export.js';
import { fmtNum } from '../lib/units.js';
import { fmtMetric, gridAxes, gridIndex, linspace, meets, metricInfo, percentilesOf, renderPercentiles, rowsOfSpec, studyTables, toDisplay } from '../ui/studies.js';
import { plotSpaceHist, plotSpaceMap } from '../plots/space.js';
import { machineAt } from '../speed.js';
import { fillSpaceSelects, readSpaceSettings, spaceBody, updateSpaceNominals, writeSpaceInputs } from './space-inputs.js';

const ch = new Channel('space');
const PARTIAL_REDRAW_MS = 500; // a large map is redrawn at most this often while it streams
let partialTimer = null;

/** partial results are drawn every PARTIAL_REDRAW_MS, so the page stays responsive while a study streams */
function partialSoon() {
  if (partialTimer) return;
  partialTimer = setTimeout(() => { partialTimer = null; app.invalidate('space'); }, PARTIAL_REDRAW_MS);
}
let gen = 0;
/** one user action's requests (run, reopen): current() until a newer action starts */
function ticket() {
  const g = ++gen;
  return { current: () => g === gen };
}

function emptyMetrics(n) { return Object.fromEntries(metricNames().map((m) => [m, new Array(n).fill(null)])); }

/** the shown study from a spec (the request or the stored one); grid axes' values as the server's linspace */
function newSpace(id, spec, total, extra = {}) {
  const grid = spec.kind === 'grid' ? spec.grid.map((a) => ({ field: a.field, n: a.n, values: linspace(a.min, a.max, a.n) })) : null;
  return { id, kind: spec.kind, spec, total, done: 0, status: 'running', metrics: emptyMetrics(total), samples: null, percentiles: null,
    units: null, valid: null, final: false, grid, selected: null, ...extra };
}

function setSpaceStatus(status) {
  const panelEl = $('#space-panel');
  panelEl.dataset.runState = status || ''; // data-status is the verdict cards' alone
  panelEl.dataset.studyId = S.space ? S.space.id : '';
  panelEl.dataset.final = S.space && S.space.final ? '1' : '';
  $('#space-cancel').disabled = status !== 'running';
  dispatch('ff:space', { id: S.space && S.space.id, status });
}

async function runSpace() {
  if (!readSpaceSettings()) { message('#space-error', 'Fix the marked study inputs first.'); return; }
  if (S.invalid) { message('#space-error', 'The scenario has an invalid input (see the parameter panel); the study runs around a valid scenario.'); return; }
  message('#space-error', '');
  const body = spaceBody();
  const tk = ticket();
  busy('#space-progress', 'starting…');
  $('#space-run').disabled = true;
  try {
    const r = await ch.run('/api/studies', { body, retryAfter: true,
      onWait: (ms) => busy('#space-progress', `two studies are running on the server; retrying in ${(ms / 1000).toFixed(0)} s…`) });
    if (r === undefined || !tk.current()) return;
    S.space = newSpace(r.id, body, r.total, { executor: r.executor, url: r.url });
    view().space.id = r.id;
    view().space.slice = 0;
    app.syncURL();
    app.invalidate('space');
    await followSpace(tk);
  } catch (err) {
    if (!tk.current()) return;
    progress('#space-progress', null, 'failed');
    message('#space-error', `study: ${err.status === 503 ? 'the server stayed busy with two other studies; try again' : errText(err)}`);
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
  const ok = await ch.run(`/api/studies/${encodeURIComponent(st.id)}/stream`, { onLine: (line) => {
    if (!tk.current() || S.space !== st) return;
    if (line.kind === 'partial') {
      for (const m of metricNames()) {
        const src = line.metrics[m];
        if (!src) continue;
        const dst = st.metrics[m];
        for (let i = 0; i < src.length; i++) dst[line.start + i] = src[i];
      }
      partialSoon();
    } else if (line.kind === 'progress') {
      last = line;
      st.done = line.done;
      st.status = line.status;
      const frac = line.total ? line.done / line.total : 0;
      progress('#space-progress', line.status === 'running' ? frac : 1, `${line.done} / ${line.total} samples`);
      setStatus('space', line.status === 'running' ? `study ${Math.round(frac * 100)} %` : '');
      renderSpaceSummary();
    }
  } });
  if (ok === undefined || !tk.current() || S.space !== st) return;
  setStatus('space', '');
  const status = last ? last.status : 'failed';
  if (status === 'done') {
    await loadSpaceResult(st.id, tk, { t0 });
    return;
  }
  st.status = status;
  if (status === 'cancelled') progress('#space-progress', null, `cancelled at ${st.done} / ${st.total}`);
  else { progress('#space-progress', null, 'failed'); message('#space-error', `study failed: ${(last && last.error) || 'the stream ended early'}`); }
  setSpaceStatus(status);
  renderSpaceSummary();
  app.invalidate('space');
}

/** GET a finished study and show it (no recomputation) */
async function loadSpaceResult(id, tk, { t0 = null, restoreInputs = false } = {}) {
  const r = await ch.run(`/api/studies/${encodeURIComponent(id)}`);
  if (r === undefined || !tk.current()) return;
  if (r.status !== 'done' || !r.samples) {
    // still running (e.g. a reload while it computes): follow it
    const prev = S.space && S.space.id === id ? S.space : null;
    S.space = prev || newSpace(id, r.spec || { kind: view().space.kind, grid: gridAxes(view().space) }, r.total);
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
  renderSpaceSummary();
  app.invalidate('space');
}

/** the inputs of a reopened study: its kind, axes or sampled fields */
function restoreSpaceInputs(spec) {
  const sp = view().space;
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
  app.syncURL();
}

/** reopen a study by id (share link, ?study=<id>, reload) */
async function openStoredStudy(id) {
  const tk = ticket();
  busy('#space-progress', 'loading the study…');
  try {
    const fromLink = !S.space;
    await loadSpaceResult(id, tk, { restoreInputs: fromLink });
  } catch (err) {
    if (!tk.current()) return;
    progress('#space-progress', null, '');
    message('#space-error', err.status === 404 ? `study ${id} is not on this server (finished studies are stored; one that was still running when the server stopped is lost) — run it again`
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
    message('#space-error', `cancel: ${errText(err)}`);
  }
}

function limitOf(info) {
  const sp = view().space;
  if (!sp.limit_on) return null;
  const v = toDisplay(info, sp.limit_si);
  return { value: v, si: sp.limit_si, op: sp.limit_op, text: `${sp.limit_op === 'ge' ? '≥' : '≤'} ${fmtNum(v, 4)} ${info.unit}`.trim() };
}

/** the heatmap of the shown grid study: z[iy][ix] in display units for the chosen slice */
function spaceMap() {
  const st = S.space;
  if (!st || st.kind !== 'grid' || !st.grid) return null;
  const sp = view().space;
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
  const slice = ns.length === 3 ? ` · ${fieldTitle(st.grid[2].field).replace(/ \[.*\]$/, '')} = ${fmtNum(st.grid[2].values[k], 5)} ${fieldUnit(st.grid[2].field)}` : '';
  const done = st.final; // the limit's contour and veil once the map is complete
  return { x: ax0.values, y: ax1.values, z, veil: lim && done ? veil : null, info, limit: done ? lim : null, selected: sel, slice: k,
    xTitle: fieldTitle(ax0.field), yTitle: fieldTitle(ax1.field), revision: `${st.id}-${u.len}-${u.amp}`,
    note: `${info.label}${info.unit ? ` [${info.unit}]` : ''}${slice}${st.final ? '' : ` · ${st.status === 'running' ? 'computing' : st.status} ${st.done} / ${st.total}`}` };
}

function spaceHists() {
  const st = S.space;
  if (!st || st.kind !== 'monte_carlo') return null;
  const sp = view().space;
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
  const sp = view().space;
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
  const link = st.final ? `<a class="toplink" href="${appURL(`/?study=${encodeURIComponent(st.id)}`)}" target="_blank" rel="noopener" title="this study's own link (reopens it without recomputing)">study ${st.id}</a>` : `<code>${st.id}</code>`;
  el.innerHTML = `${badge}<span>${kind}</span><span class="muted">${have} / ${st.total}</span>${limText}${invalid}${link}`;
  const opened = st.opened ? `<span class="muted" id="space-opened">opened: ${st.opened}</span>` : '';
  if (opened) el.insertAdjacentHTML('beforeend', opened);
}

async function drawSpace() {
  const st = S.space;
  const sp = view().space;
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
    $('#space-slice-label').textContent = `${fieldTitle(a.field).replace(/ \[.*\]$/, '')} = ${fmtNum(a.values[k], 6)} ${fieldUnit(a.field)} (${k + 1} / ${a.n})`;
  }
  if (sp.kind === 'grid') await plotSpaceMap($('#plot-space-map'), spaceMap());
  else {
    const u = units();
    await plotSpaceHist($('#plot-space-hist'), spaceHists(), `${st ? st.id : ''}-${u.len}-${u.amp}`);
    const mc = st && st.kind === 'monte_carlo';
    const pct = mc ? (st.percentiles || Object.fromEntries(metricNames().map((m) => [m, percentilesOf(st.metrics[m])]))) : null;
    renderPercentiles($('#space-pct'), pct, u, { provisional: mc && !st.final, valid: mc ? (st.final ? st.valid : null) : null, total: mc ? st.total : null });
    if (!mc) $('#space-pct').innerHTML = '<div class="muted pad">The percentiles P1, P5, P50, P95 and P99 of every metric appear here.</div>';
  }
}

/** a map cell: the study's scenario with the cell's field values, into the parameter panel and solved */
function openSpaceCell(i, j) {
  const st = S.space;
  if (!st || st.kind !== 'grid') return;
  const ns = st.grid.map((a) => a.n);
  const k = ns.length === 3 ? Math.min(Math.max(0, view().space.slice | 0), ns[2] - 1) : 0;
  const idx = gridIndex(ns, i, j, k);
  const cell = st.samples ? st.samples[idx] : Object.fromEntries(st.grid.map((a, q) => [a.field, a.values[[i, j, k][q]]]));
  const preset = presetNames().includes(st.spec.preset) ? st.spec.preset : S.state.preset;
  const base = {};
  for (const [name, v] of Object.entries(st.spec.params || {})) if (fieldNames().includes(name)) base[name] = v;
  const params = { ...clone(presetParams(preset)), ...base, ...cell };
  if ('speed_rpm' in cell) { // the study moved the machine to the sample's speed (T, t1 scaled): open it so
    const { speed_rpm: rpm, ...rest } = cell;
    machineAt(preset, { ...clone(presetParams(preset)), ...base, ...rest }, rpm).then((moved) => { if (moved) app.setScenario(preset, moved); })
      .catch((err) => message('#space-error', `opening the cell: ${errText(err)}`));
  } else app.setScenario(preset, params);
  st.selected = { i, j, k };
  const info = metricInfo(view().space.metric, units());
  st.opened = `${Object.entries(cell).map(([f, v]) => `${fieldTitle(f).replace(/ \[.*\]$/, '')} = ${fmtNum(v, 6)}`).join(', ')} → ${info.short} = ${fmtMetric(info, st.metrics[view().space.metric][idx])} ${info.unit}`;
  document.getElementById('space-panel').dataset.opened = JSON.stringify(cell);
  app.syncURL();
  app.invalidate('space');
}

function init() {
  $('#space-kind').addEventListener('click', (e) => {
    const b = e.target.closest('button');
    if (!b) return;
    view().space.kind = b.dataset.v === 'monte_carlo' ? 'monte_carlo' : 'grid';
    writeSpaceInputs();
    app.syncURL();
    // the plot of the other kind was hidden: fit it to its card again
    drawSpace().then(() => { for (const gd of $$('#space-panel .plot')) if (gd.data && gd.offsetParent) Plotly.Plots.resize(gd); });
  });
  fillSpaceSelects();
  const onInput = () => { readSpaceSettings(); writeSpaceInputs(); app.invalidate('space'); };
  for (const e of $$('#space-axes select, #space-axes input, #space-metric, #space-limit-on, #space-limit-op, #space-limit, #space-mc-n, #space-mc-seed, .space-hist')) {
    e.addEventListener('change', onInput);
  }
  $('#space-mc tbody').addEventListener('change', onInput);
  $('#space-mc tbody').addEventListener('click', (e) => {
    const b = e.target.closest('.mc-rm');
    if (!b) return;
    const sp = view().space;
    sp.mc.fields.splice(Number(b.closest('tr').dataset.row), 1);
    writeSpaceInputs();
    app.syncURL();
  });
  $('#space-mc-add').addEventListener('click', () => {
    const sp = view().space;
    const used = new Set(sp.mc.fields.map((r) => r.field));
    const next = numericFields().find((f) => !used.has(f));
    if (next && sp.mc.fields.length < limit('mc_fields')) sp.mc.fields.push({ field: next, dist: 'normal', pct: 10 });
    writeSpaceInputs();
    app.syncURL();
  });
  $('#space-slice').addEventListener('input', (e) => { view().space.slice = Number(e.target.value); app.syncURL(); app.invalidate('space'); });
  $('#space-run').addEventListener('click', runSpace);
  $('#space-cancel').addEventListener('click', cancelSpace);
  tableButton($('#space-csv'), () => `flipflow-study-${S.space.id}`, () => (S.space && S.space.final ? studyTables(S.space, units()) : S.space ? 'the study is still running: its CSV comes when it is done' : 'run a study first: the CSV holds its samples and metrics'));
  const gd = $('#plot-space-map');
  plotSpaceMap(gd, null).then(() => {
    gd.on('plotly_click', (ev) => {
      const pt = ev && ev.points && ev.points.find((p) => p.data && p.data.uid === 'space-map');
      if (pt && Array.isArray(pt.pointNumber)) openSpaceCell(pt.pointNumber[1], pt.pointNumber[0]);
    });
  });
}

export default {
  id: 'space',
  init,
  writeInputs: writeSpaceInputs,
  onSolved() { updateSpaceNominals(); return false; },
  boot() { if (view().space.id) openStoredStudy(view().space.id); },
  draw: drawSpace,
};
