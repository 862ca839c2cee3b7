// The same machine at another speed: a new operating speed moves T and t1 (and m0e under constant
// force) as the amplitude–frequency curve moves them (POST /api/same-machine), unless the page is set
// to change n only. While a slider is dragged only n moves; the release moves the machine from where
// the drag started.

import { $, errText, message } from './lib/dom.js';
import { Channel } from './lib/request.js';
import { S, view } from './lib/store.js';
import { app, scenarioBody } from './lib/app.js';

const ch = new Channel('same-machine');
let base = null; // the params where a drag of the speed started

/** a live speed step: n only, remembering the machine the drag started from */
export function dragSpeed(rpm) {
  if (!base) base = { ...S.state.params };
  app.setParams({ speed_rpm: rpm }, { live: true });
}

/** the params of a scenario's machine moved to `rpm` (undefined when superseded) */
export async function machineAt(preset, params, rpm) {
  const r = await ch.run('/api/same-machine', { body: { ...scenarioBody(preset, params), speed_rpm: rpm } });
  return r === undefined ? undefined : { ...params, ...r.params };
}

/** the machine (as it was before this change or drag) at `rpm`; n only when the page says so */
export async function moveSpeed(rpm) {
  const from = base || { ...S.state.params };
  base = null;
  if (view().speed_mode !== 'same_machine') { app.setParams({ speed_rpm: rpm }, { live: false }); return; }
  try {
    const moved = await machineAt(S.state.preset, from, rpm);
    // only the fields the move changed: an input edited while it was computed stays as edited
    if (moved) app.setParams(Object.fromEntries(Object.entries(moved).filter(([k, v]) => v !== from[k])), { live: false });
  } catch (err) {
    message('#global-error', `speed ${rpm} rpm: ${errText(err)}`);
  }
}

export function wireSpeed() {
  $('#speed-mode').addEventListener('change', (e) => { view().speed_mode = e.target.value === 'fixed' ? 'fixed' : 'same_machine'; app.syncURL(); });
}

export const writeSpeedMode = () => { $('#speed-mode').value = view().speed_mode; };
