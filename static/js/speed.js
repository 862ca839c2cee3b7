// The same machine at another speed: a new operating speed moves T and t1 (and m0e under constant
// force) as the amplitude–frequency curve moves them (POST /api/same-machine), unless the page is set
// to change n only. While a slider is dragged only n moves; the release moves the machine from where
// the drag started.

import { $ } from './lib/dom.js';
import { Channel } from './lib/request.js';
import { S, view } from './lib/store.js';
import { app, scenarioBody } from './lib/app.js';
import { showErrors } from './live.js';

const ch = new Channel('same-machine');
let base = null; // the params where a drag of the speed started

/** a live speed step: n only, remembering the machine the drag started from */
export function dragSpeed(rpm) {
  if (!base) base = { ...S.state.params };
  app.setParams({ speed_rpm: rpm }, { live: true });
}

/** the machine (as it was before this change or drag) at `rpm`; n only when the page says so */
export async function moveSpeed(rpm) {
  const from = base || { ...S.state.params };
  base = null;
  if (view().speed_mode !== 'same_machine') { app.setParams({ speed_rpm: rpm }, { live: false }); return; }
  try {
    const r = await ch.run('/api/same-machine', { body: { ...scenarioBody(S.state.preset, from), speed_rpm: rpm } });
    if (r === undefined) return;
    app.setParams({ ...from, ...r.params }, { live: false });
  } catch (err) {
    showErrors(err, 'solve');
  }
}

export function wireSpeed() {
  $('#speed-mode').addEventListener('change', (e) => { view().speed_mode = e.target.value === 'fixed' ? 'fixed' : 'same_machine'; app.syncURL(); });
}

export const writeSpeedMode = () => { $('#speed-mode').value = view().speed_mode; };
