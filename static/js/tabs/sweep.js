// Amplitude–frequency tab: the sweep stream (/api/sweep) of the current scenario and of case A,
// its range and points checked against the schema, the operating window shaded once computed.

import { $, progress, errText } from '../lib/dom.js';
import { readNumber, ordered, runnable, setValue } from '../lib/inputs.js';
import { Channel } from '../lib/request.js';
import { reqField } from '../lib/schema.js';
import { S, units, view } from '../lib/store.js';
import { app, scenarioBody } from '../lib/app.js';
import { plotSweep } from '../plots/figs.js';
import { ensureStream, streamSweep } from './streams.js';
import { currentWindow } from './window.js';

const ch = new Channel('sweep');
const chA = new Channel('sweepA');
const keys = { sweep: null };

/** the POST /api/sweep body of a scenario with the tab's settings */
export function sweepBody(name, params) {
  const sw = view().sweep;
  const block = Math.max(10, Math.ceil(sw.n_points / 15));
  return { ...scenarioBody(name, params), f_min_hz: sw.f_min_hz, f_max_hz: sw.f_max_hz, n_points: sw.n_points, with_impact: sw.with_impact, block };
}
export const sweepKey = () => keys.sweep;

function read() {
  const u = units();
  const sw = view().sweep;
  const hz = { toShown: (f) => u.freq_(f) };
  const fmin = readNumber('#sweep-fmin', reqField('sweep', 'f_min_hz'), hz);
  const fmax = readNumber('#sweep-fmax', reqField('sweep', 'f_max_hz'), hz);
  const n = readNumber('#sweep-n', reqField('sweep', 'n_points'), { integer: true });
  const range = ordered(fmin, fmax, '#sweep-fmax');
  if (range) { sw.f_min_hz = u.freqToHz(fmin); sw.f_max_hz = u.freqToHz(fmax); }
  if (n !== null) sw.n_points = n;
  sw.with_impact = $('#sweep-impact').checked;
  sw.logy = $('#sweep-logy').checked;
  sw.quantity = $('#sweep-quantity').value;
  const ok = range && n !== null;
  runnable('#sweep-run', ok);
  app.syncURL();
  return ok;
}

function ensure(force = false) {
  ensureStream(streamSweep, ch, sweepBody(S.state.preset, S.state.params), {
    holder: S, keys, slot: 'sweep', force,
    onUpdate: (a, frac) => {
      progress('#sweep-progress', frac, frac < 1 ? `${a.f_hz.length} / ${view().sweep.n_points} frequencies` : `${a.f_hz.length} frequencies`);
      app.invalidate('sweep');
    },
    onError: (err) => progress('#sweep-progress', null, `sweep failed: ${errText(err)}`),
  });
  const A = S.caseA;
  if (!A) return;
  ensureStream(streamSweep, chA, sweepBody(A.preset, A.params), {
    holder: A, keys: A.keys, slot: 'sweep', onUpdate: () => { if (S.caseA === A) app.invalidate('sweep'); },
  });
}

export default {
  id: 'sweep',
  init() {
    for (const id of ['#sweep-fmin', '#sweep-fmax', '#sweep-n', '#sweep-impact']) $(id).addEventListener('change', () => { if (read()) ensure(); });
    for (const id of ['#sweep-logy', '#sweep-quantity']) $(id).addEventListener('change', () => { read(); app.invalidate('sweep'); });
    $('#sweep-run').addEventListener('click', () => { if (read()) ensure(true); });
  },
  writeInputs() {
    const u = units();
    const sw = view().sweep;
    setValue('#sweep-fmin', u.freq_(sw.f_min_hz));
    setValue('#sweep-fmax', u.freq_(sw.f_max_hz));
    setValue('#sweep-n', sw.n_points);
    $('#sweep-impact').checked = sw.with_impact;
    $('#sweep-logy').checked = sw.logy;
    $('#sweep-quantity').value = sw.quantity;
  },
  onSolved() { return true; }, // the operating-speed line follows n
  settle() { ensure(); },
  abortA() { chA.abort(); },
  draw() {
    const sw = S.sweep || { f_hz: [] };
    const marks = sw.natural_frequencies_hz ? sw : { ...sw, natural_frequencies_hz: S.res && S.res.natural_frequencies_hz, operating_frequency_hz: S.res && S.res.operating_frequency_hz };
    return plotSweep($('#plot-sweep'), marks, units(), S.caseA && S.caseA.sweep, view().sweep, currentWindow());
  },
};
