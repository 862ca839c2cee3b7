// The live path: a scenario change -> /api/solve (one request in flight, never aborted, so the server
// sees the solves in order; the newest input sent as soon as the reply is in) -> at most one redraw per animation frame of the summary and the visible tab.
// Hidden tabs are marked out of date and drawn when shown.

import { $, dispatch } from './lib/dom.js';
import { Channel } from './lib/request.js';
import { S } from './lib/store.js';
import { activeTab, app } from './lib/app.js';
import { renderSummary } from './ui/summary.js';
import { setDragging } from './plots/kit.js';
import { TAB, tabs } from './tabs/index.js';
import { solveBody } from './solvebody.js';
import { viewerToken } from './tabs/viewer.js';
import { adoptMove, moveRefused } from './speed.js';

const SOLVE_MIN_INTERVAL_MS = 30; // live throttle while a slider is dragged
const ch = new Channel('solve');
const live = { inFlight: null, pending: false, timer: null, lastSent: 0, drawnKey: null };
const dirty = new Set();
let panel = null;
let drawn = null; // the solve whose render was reported
let chain = Promise.resolve();
let frameReq = null;
let solvedDirty = false;

/** the page's solve: its scenario, or during a speed move the machine the move started from and the speed */
function pageSolveBody() {
  const body = S.move ? { ...solveBody(S.state.preset, S.move.base), same_machine_speed_rpm: S.move.rpm } : solveBody();
  return viewerToken() ? { ...body, viewer_token: viewerToken() } : body;
}

/** the inputs on screen are exactly the solve's (a move adopted): their own body needs no new solve */
const inputsAreSolved = (res) => !S.move && Object.entries(res.params).every(([k, v]) => S.state.params[k] === v);

export function setPanel(p) { panel = p; }

/* ---------------------------------------------------------------- errors */

export function showErrors(err, where = 'solve') {
  const detail = err && err.detail && err.detail.length ? err.detail : [{ field: 'request', reason: (err && err.message) || String(err) }];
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

/* ---------------------------------------------------------------- rendering */

async function drawVisible() {
  const tab = activeTab();
  if (dirty.has(tab) && TAB[tab]) {
    dirty.delete(tab);
    await TAB[tab].draw();
  }
}

async function drawFrame() {
  const t0 = performance.now();
  const solve = S.solved;
  if (solvedDirty) {
    solvedDirty = false;
    renderSummary();
    for (const t of tabs()) if (t.onSolved && t.onSolved()) dirty.add(t.id);
  }
  S.timing.tablesMs = performance.now() - t0;
  const t1 = performance.now();
  await drawVisible();
  S.timing.plotsMs = performance.now() - t1;
  if (solve && solve !== drawn) {
    drawn = solve;
    reportRendered(solve.covers, performance.now() - solve.t0, solve.solveMs);
  }
}

/** one redraw in the next animation frame (however many changes asked for it); resolves once drawn */
function frame() {
  if (!frameReq) {
    frameReq = new Promise((resolve) => requestAnimationFrame(() => {
      frameReq = null;
      chain = chain.then(drawFrame).catch((err) => console.error(err)).then(resolve);
    }));
  }
  return frameReq;
}

/** a tab's content is out of date: drawn in the next frame when shown, else when it is shown */
export function invalidate(tab) {
  dirty.add(tab);
  if (tab === activeTab()) frame();
}

export function invalidateAll() {
  solvedDirty = !!S.res;
  for (const t of tabs()) dirty.add(t.id);
  return frame();
}

/** the visible tab, drawn when out of date */
export const drawShown = () => frame();

function reportRendered(seq, ms, solveMs = 0) {
  if (window.__lastRender && seq <= window.__lastRender.seq) return; // a later input is already on screen
  window.__lastRender = { seq, ms, solveMs, tablesMs: S.timing.tablesMs, plotsMs: S.timing.plotsMs };
  $('#status').dataset.solveMs = String(Math.round(solveMs));
  dispatch('ff:rendered', { seq, ms });
}

/* ---------------------------------------------------------------- solving */

export function requestSolve(isLive) {
  setDragging(isLive);
  S.inputSeq++;
  S.inputAt = performance.now();
  clearTimeout(live.timer);
  if (live.inFlight) { live.pending = true; return; } // sent once the reply is in: the server sees the solves in order
  if (isLive) queueSolve(); else runSolve();
}

/** the next live solve, no sooner than the throttle allows */
function queueSolve() {
  const wait = SOLVE_MIN_INTERVAL_MS - (performance.now() - live.lastSent);
  if (wait > 0) live.timer = setTimeout(runSolve, wait); else runSolve();
}

export async function runSolve() {
  live.pending = false;
  const body = pageSolveBody();
  const key = JSON.stringify(body);
  // a slider's release repeats the value its last drag step sent: join that solve, or, when its
  // result is already on screen, just mark the input as rendered
  if (live.inFlight && live.inFlight.key === key) { live.inFlight.covers = S.inputSeq; return; }
  if (!live.inFlight && live.drawnKey === key && !S.invalid) {
    S.solved.covers = S.inputSeq;
    if (S.move && S.move.done && S.move.rpm === body.same_machine_speed_rpm) {
      S.move = null; // the release of a drag at the speed already shown
      live.drawnKey = JSON.stringify(pageSolveBody());
    }
    if (drawn === S.solved) reportRendered(S.inputSeq, 0); // else the frame drawing it reports it
    return;
  }
  live.lastSent = performance.now();
  const job = { key, covers: S.inputSeq, t0: S.inputAt };
  const move = body.same_machine_speed_rpm === undefined ? null : S.move;
  live.inFlight = job;
  live.drawnKey = null;
  let shown = null;
  try {
    const tReq = performance.now();
    const res = await ch.run('/api/solve', { body });
    if (res === undefined) return;
    S.res = res;
    S.invalid = false;
    S.solved = { ...job, solveMs: performance.now() - tReq, scenario: { preset: body.preset, params: body.params } };
    live.drawnKey = key;
    if (move) {
      adoptMove(res.params, move, body.same_machine_speed_rpm);
      if (inputsAreSolved(res)) live.drawnKey = JSON.stringify(pageSolveBody());
    }
    clearErrors();
    panel.setPlausibility(res.plausibility);
    app.speedRangeChanged();
    solvedDirty = true;
    shown = frame();
  } catch (err) {
    if (move && err.status === 422) moveRefused(move, err); // the page stays at its speed
    else {
      S.invalid = err.status === 422;
      showErrors(err, 'solve');
    }
    dispatch('ff:error', { seq: job.covers, message: err.message });
  } finally {
    if (live.inFlight === job) {
      live.inFlight = null;
      if (live.pending) queueSolve();
    }
  }
  if (shown) await shown;
}
