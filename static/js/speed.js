// The same machine at another speed: a new operating speed moves T and t1 (and m0e under constant
// force) as the amplitude–frequency curve moves them, unless the page is set to change n only.
// The same rule while a slider is dragged and on its release, in one request: the solve carries the
// machine the drag started from and the speed (POST /api/solve, same_machine_speed_rpm), and its
// answer's params (the moved machine) are adopted by the panel, so inputs and results are one state.
// A speed the machine cannot run at (outside the slider's limit, the solve's same_machine_speed_rpm,
// e.g. T > 100 g) is refused before it is sent: the field says why and the page stays at its speed.

import { $, errText } from './lib/dom.js';
import { postJSON } from './lib/request.js';
import { S, view } from './lib/store.js';
import { app, scenarioBody } from './lib/app.js';
import { fmtNum } from './lib/units.js';

let panel = null;

export const setSpeedPanel = (p) => { panel = p; };

/** the speeds [rpm] the current machine can be moved to (from the last solve), or null */
export const sameMachineRange = () => (S.res && view().speed_mode === 'same_machine' && S.res.same_machine_speed_rpm) || null;

/** a live speed step of a drag */
export const dragSpeed = (rpm) => request(rpm, true);

/** a speed typed or released: the machine (as before this change or drag) at `rpm`; n only when the page says so */
export const moveSpeed = (rpm) => request(rpm, false);

/** the params of a scenario's machine moved to `rpm` (POST /api/same-machine) */
export async function machineAt(preset, params, rpm) {
  const r = await postJSON('/api/same-machine', { ...scenarioBody(preset, params), speed_rpm: rpm });
  return { ...params, ...r.params };
}

function request(rpm, live) {
  const why = refusal(rpm);
  if (why) { refuse(why); return; }
  panel.clearRefusal('speed_rpm');
  if (view().speed_mode !== 'same_machine') { app.setParams({ speed_rpm: rpm }, { live }); return; }
  if (!S.move) S.move = { base: { ...S.state.params }, rpm, done: false };
  Object.assign(S.move, { rpm, done: !live });
  app.requestSolve(live);
  app.scheduleHeavy(live ? undefined : 60);
}

/** the solve of a move answered: its moved fields into the panel (no second solve) */
export function adoptMove(params, move, rpm) {
  const changed = Object.fromEntries(Object.entries(params).filter(([k, v]) => v !== move.base[k] && v !== S.state.params[k]));
  if (S.move === move && move.done && move.rpm === rpm) S.move = null;
  app.adoptParams(changed);
}

/** the solve of a move refused (422): the page stays where it was */
export function moveRefused(move, err) {
  const rpm = move.rpm;
  if (S.move === move) S.move = null;
  panel.refuse('speed_rpm', `${fmtNum(rpm)} rpm refused: ${errText(err)}; the page stays at ${fmtNum(S.state.params.speed_rpm)} rpm`, S.state.params.speed_rpm);
  app.requestSolve(false); // the inputs as they were (a cached solve): the page is current again
}

/** why the machine cannot run at `rpm` (null when it can) */
function refusal(rpm) {
  const range = panel.limitOf('speed_rpm'); // the slider's own limit: what it offers is accepted
  if (!range || (rpm >= range[0] && rpm <= range[1])) return null;
  return `${fmtNum(rpm)} rpm refused: the same machine runs only at ${fmtNum(range[0], 4)} … ${fmtNum(range[1], 4)} rpm `
    + '(T, t1 and m0e scaled with the speed must stay valid, e.g. T ≤ 100 g); the page stays at '
    + `${fmtNum(S.state.params.speed_rpm)} rpm`;
}

function refuse(why) {
  if (S.move) S.move.done = true;
  panel.refuse('speed_rpm', why, S.state.params.speed_rpm);
  app.requestSolve(false); // the inputs as they were: their solve is on screen (no request), the page is current
}

export function wireSpeed() {
  $('#speed-mode').addEventListener('change', (e) => {
    view().speed_mode = e.target.value === 'fixed' ? 'fixed' : 'same_machine';
    app.syncURL();
    app.speedRangeChanged();
  });
}

export const writeSpeedMode = () => { $('#speed-mode').value = view().speed_mode; };
