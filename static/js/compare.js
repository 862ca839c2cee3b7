// Case A / B: "Pin as A" keeps the current result (and its complete sweep and transient) as case A;
// further changes form case B. A pinned case in a link is solved again when the page opens.

import { $ } from './lib/dom.js';
import { Channel } from './lib/request.js';
import { preset } from './lib/schema.js';
import { S } from './lib/store.js';
import { app } from './lib/app.js';
import { clone } from './lib/view.js';
import { invalidateAll, showErrors } from './live.js';
import { solveBody } from './solvebody.js';
import sweep, { sweepBody, sweepKey } from './tabs/sweep.js';
import transient, { timeBody, timeKey } from './tabs/transient.js';

const ch = new Channel('solveA');

function abortA() {
  ch.abort();
  sweep.abortA();
  transient.abortA();
}

async function pinA() {
  if (!S.res) return;
  abortA();
  const same = (key, body) => key === JSON.stringify(body);
  const sw = S.sweep, tr = S.time;
  const A = { preset: S.state.preset, params: clone(S.state.params), springs: clone(S.state.view.springs), solve: S.res, sweep: null, time: null, keys: { sweep: null, time: null } };
  if (sw && sw.complete && same(sweepKey(), sweepBody(S.state.preset, S.state.params))) { A.sweep = sw; A.keys.sweep = sweepKey(); }
  if (tr && tr.complete && same(timeKey(), timeBody(S.state.preset, S.state.params))) { A.time = tr; A.keys.time = timeKey(); }
  S.caseA = A;
  app.syncURL();
  await invalidateAll();
  app.scheduleHeavy(0);
}

/** case A of a link: {preset, params (changed)} solved again */
export async function loadCaseA(spec) {
  if (!spec || !preset(spec.preset)) return;
  const params = { ...clone(preset(spec.preset).params), ...spec.params };
  const A = { preset: spec.preset, params, solve: null, sweep: null, time: null, keys: { sweep: null, time: null } };
  S.caseA = A;
  try {
    A.solve = (await ch.run('/api/solve', { body: solveBody(A.preset, A.params) })) || null;
  } catch (err) {
    showErrors(err, 'case A');
  }
}

function clearA() {
  abortA();
  S.caseA = null;
  S.state.view.caseA = null;
  app.syncURL();
  invalidateAll();
}

export function wireCompare() {
  $('#pin-a').addEventListener('click', pinA);
  $('#clear-a').addEventListener('click', clearA);
}
