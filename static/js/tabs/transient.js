// Transient tab: the response from rest (/api/time stream) of the current scenario and of case A.

import { $, progress, errText } from '../lib/dom.js';
import { readNumber, runnable, setValue } from '../lib/inputs.js';
import { Channel } from '../lib/request.js';
import { reqField } from '../lib/schema.js';
import { S, units, view } from '../lib/store.js';
import { app, scenarioBody } from '../lib/app.js';
import { plotTransient } from '../plots/figs.js';
import { ensureStream, streamTime } from './streams.js';

const ch = new Channel('time');
const chA = new Channel('timeA');
const keys = { time: null };
const CHUNK_POINTS = 1500; // samples per NDJSON line: the plot fills in steps

export function timeBody(name, params) {
  const t = view().time;
  return { ...scenarioBody(name, params), duration_s: t.duration_s, samples_per_period: t.samples_per_period, chunk_points: CHUNK_POINTS };
}
export const timeKey = () => keys.time;

function read() {
  const t = view().time;
  const d = readNumber('#time-duration', reqField('time', 'duration_s'));
  const spp = readNumber('#time-spp', reqField('time', 'samples_per_period'), { integer: true });
  if (d !== null) t.duration_s = d;
  if (spp !== null) t.samples_per_period = spp;
  const ok = d !== null && spp !== null;
  runnable('#time-run', ok);
  app.syncURL();
  return ok;
}

function ensure(force = false) {
  ensureStream(streamTime, ch, timeBody(S.state.preset, S.state.params), {
    holder: S, keys, slot: 'time', force,
    onUpdate: (a, frac) => {
      progress('#time-progress', frac, frac < 1 ? `${a.t_s.length} / ${a.n_points} samples` : `${a.t_s.length} samples`);
      app.invalidate('transient');
    },
    onError: (err) => progress('#time-progress', null, `transient failed: ${errText(err)}`),
  });
  const A = S.caseA;
  if (!A) return;
  ensureStream(streamTime, chA, timeBody(A.preset, A.params), {
    holder: A, keys: A.keys, slot: 'time', onUpdate: () => { if (S.caseA === A) app.invalidate('transient'); },
  });
}

export default {
  id: 'transient',
  init() {
    for (const id of ['#time-duration', '#time-spp']) $(id).addEventListener('change', () => { if (read()) ensure(); });
    $('#time-run').addEventListener('click', () => { if (read()) ensure(true); });
  },
  writeInputs() {
    setValue('#time-duration', view().time.duration_s);
    setValue('#time-spp', view().time.samples_per_period);
  },
  settle() { ensure(); },
  abortA() { chA.abort(); },
  draw() {
    return plotTransient($('#plot-transient'), S.time || { t_s: [] }, units(), S.caseA && S.caseA.time, view().time.duration_s);
  },
};
