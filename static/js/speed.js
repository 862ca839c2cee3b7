// The same machine at another speed: a new operating speed moves T and t1 (and m0e under constant
// force) as the amplitude–frequency curve moves them (POST /api/same-machine), unless the page is set
// to change n only. The same rule while a slider is dragged and on its release: every step moves the
// machine from where the drag started, one move in flight at a time (the newest step sent next).
// A speed the machine cannot run at (outside the solve's same_machine_speed_rpm, e.g. T > 100 g) is
// refused before it is sent: the field says why and the page stays at its last speed.

import { $, errText } from './lib/dom.js';
import { postJSON } from './lib/request.js';
import { S, view } from './lib/store.js';
import { app, scenarioBody } from './lib/app.js';
import { fmtNum } from './lib/units.js';

const move = { base: null, inFlight: false, next: null };
let panel = null;

export const setSpeedPanel = (p) => { panel = p; };

/** the speeds [rpm] the current machine can be moved to (from the last solve), or null */
export const sameMachineRange = () => (S.res && view().speed_mode === 'same_machine' && S.res.same_machine_speed_rpm) || null;

/** a live speed step of a drag: the machine the drag started from, moved to `rpm` */
export function dragSpeed(rpm) {
  if (!move.base) move.base = { ...S.state.params };
  request(rpm, true);
}

/** a speed typed or released: the machine (as before this change or drag) at `rpm`; n only when the page says so */
export function moveSpeed(rpm) {
  if (!move.base) move.base = { ...S.state.params };
  request(rpm, false);
}

/** the params of a scenario's machine moved to `rpm` */
export async function machineAt(preset, params, rpm) {
  const r = await postJSON('/api/same-machine', { ...scenarioBody(preset, params), speed_rpm: rpm });
  return { ...params, ...r.params };
}

function request(rpm, live) {
  S.inputSeq++; // an input from here on: the page is current once the moved machine's solve is drawn
  S.inputAt = performance.now();
  const why = refusal(rpm);
  if (why) { refuse(why, live); return; }
  panel.clearRefusal('speed_rpm');
  if (view().speed_mode !== 'same_machine') {
    if (!live) move.base = null;
    app.setParams({ speed_rpm: rpm }, { live });
    return;
  }
  move.next = { rpm, live };
  if (!move.inFlight) pump();
}

/** why the machine cannot run at `rpm` (null when it can) */
function refusal(rpm) {
  const range = panel.limitOf('speed_rpm'); // the slider's own limit: what it offers is accepted
  if (!range || (rpm >= range[0] && rpm <= range[1])) return null;
  return `${fmtNum(rpm)} rpm refused: the same machine runs only at ${fmtNum(range[0], 4)} … ${fmtNum(range[1], 4)} rpm `
    + '(T, t1 and m0e scaled with the speed must stay valid, e.g. T ≤ 100 g); the page stays at '
    + `${fmtNum(S.state.params.speed_rpm)} rpm`;
}

function refuse(why, live) {
  if (!live) move.base = null;
  panel.refuse('speed_rpm', why, S.state.params.speed_rpm);
  app.requestSolve(false); // the inputs as they were: their solve is on screen (no request), the page is current
}

/** the moves, one in flight; each reply sets only the fields the move changed (an input edited while
 * it was computed stays as edited) */
async function pump() {
  move.inFlight = true;
  while (move.next) {
    const { rpm, live } = move.next;
    move.next = null;
    const from = move.base || { ...S.state.params };
    try {
      const moved = await machineAt(S.state.preset, from, rpm);
      const changed = Object.fromEntries(Object.entries(moved).filter(([k, v]) => v !== from[k] && v !== S.state.params[k]));
      if (!live && !move.next) move.base = null;
      if (Object.keys(changed).length || !live) app.setParams(changed, { live: live || !!move.next });
    } catch (err) {
      refuse(`${fmtNum(rpm)} rpm refused: ${errText(err)}; the page stays at ${fmtNum(S.state.params.speed_rpm)} rpm`, live);
    }
  }
  move.inFlight = false;
}

export function wireSpeed() {
  $('#speed-mode').addEventListener('change', (e) => {
    view().speed_mode = e.target.value === 'fixed' ? 'fixed' : 'same_machine';
    app.syncURL();
    app.speedRangeChanged();
  });
}

export const writeSpeedMode = () => { $('#speed-mode').value = view().speed_mode; };
