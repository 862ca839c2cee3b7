// Amplitude–frequency tab: the sweep stream (/api/sweep) of the current scenario and of case A,
// its range and points checked against the schema, the operating window shaded once computed.

import { $, progress, errText } from '../lib/dom.js';
import { flag, readNumber, ordered, runnable, setValue } from '../lib/inputs.js';
import { Channel } from '../lib/request.js';
import { reqField } from '../lib/schema.js';
import { S, units, view } from '../lib/store.js';
import { app, scenarioBody } from '../lib/app.js';
import { fmtNum, rpmToHz } from '../lib/units.js';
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

/** the highest frequency of a sweep left empty [Hz]: the schema's multiple of the operating frequency n/60 */
const autoMaxHz = () => reqField('sweep', 'f_max_hz').of_speed * rpmToHz(S.state.params.speed_rpm);
/** the sweep's range [Hz] as the server runs it (f_max_hz null: the default of the speed) */
export const sweepRange = () => [view().sweep.f_min_hz, view().sweep.f_max_hz === null ? autoMaxHz() : view().sweep.f_max_hz];

/** the "to" box: empty is the default of the speed (null), shown as its placeholder */
function readMax(hz) {
  const box = $('#sweep-fmax');
  if (box.value.trim() === '') { flag(box, null); return null; }
  const v = readNumber(box, reqField('sweep', 'f_max_hz'), hz);
  return v === null ? undefined : v;
}

function showAutoMax() {
  const u = units();
  const box = $('#sweep-fmax');
  box.placeholder = fmtNum(u.freq_(autoMaxHz()), 4);
  box.title = `empty: ${box.placeholder} ${u.freqLabel} (${reqField('sweep', 'f_max_hz').help})`;
}

function read() {
  const u = units();
  const sw = view().sweep;
  const hz = { toShown: (f) => u.freq_(f) };
  const fmin = readNumber('#sweep-fmin', reqField('sweep', 'f_min_hz'), hz);
  const fmax = readMax(hz);
  const n = readNumber('#sweep-n', reqField('sweep', 'n_points'), { integer: true });
  const range = fmax !== undefined && ordered(fmin, fmax === null ? u.freq_(autoMaxHz()) : fmax, '#sweep-fmax');
  if (range) { sw.f_min_hz = u.freqToHz(fmin); sw.f_max_hz = fmax === null ? null : u.freqToHz(fmax); }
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
    setValue('#sweep-fmax', sw.f_max_hz === null ? null : u.freq_(sw.f_max_hz));
    showAutoMax();
    setValue('#sweep-n', sw.n_points);
    $('#sweep-impact').checked = sw.with_impact;
    $('#sweep-logy').checked = sw.logy;
    $('#sweep-quantity').value = sw.quantity;
  },
  onSolved() { showAutoMax(); return true; }, // the operating-speed line and the default range follow n
  settle() { ensure(); },
  abortA() { chA.abort(); },
  draw() {
    const sw = S.sweep || { f_hz: [] };
    const marks = sw.natural_frequencies_hz ? sw : { ...sw, natural_frequencies_hz: S.res && S.res.natural_frequencies_hz, operating_frequency_hz: S.res && S.res.operating_frequency_hz };
    const [fMin, fMax] = sweepRange();
    return plotSweep($('#plot-sweep'), marks, units(), S.caseA && S.caseA.sweep, { ...view().sweep, f_min_hz: fMin, f_max_hz: fMax }, currentWindow());
  },
};
