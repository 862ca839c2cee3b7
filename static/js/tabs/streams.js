// The NDJSON streams of the amplitude–frequency sweep (/api/sweep) and the transient (/api/time),
// accumulated block by block; one for the current scenario and one for case A.

import { enqueueHeavy } from '../lib/request.js';
import { DOFS, seriesKey } from '../lib/units.js';

const emptySeries = () => Object.fromEntries(DOFS.map((d) => [seriesKey(d), []]));

function appendSeries(dst, src) {
  if (!src) return;
  for (const k of Object.keys(src)) { const a = dst[k] || (dst[k] = []); for (const v of src[k]) a.push(v); }
}

/** a sweep into an accumulator; onUpdate(acc, frac) after each block; resolves to acc, undefined when superseded */
export async function streamSweep(channel, body, onUpdate) {
  const acc = { f_hz: [], without_impact: emptySeries(), with_impact: body.with_impact ? emptySeries() : null,
    offset_with_impact: body.with_impact ? emptySeries() : null, natural_frequencies_hz: null, operating_frequency_hz: null, complete: false };
  const ok = await channel.run('/api/sweep', { body, onLine: (line) => {
    if (line.done) {
      acc.natural_frequencies_hz = line.natural_frequencies_hz;
      acc.operating_frequency_hz = line.operating_frequency_hz;
      acc.complete = true;
    } else {
      for (const f of line.f_hz) acc.f_hz.push(f);
      appendSeries(acc.without_impact, line.without_impact);
      if (acc.with_impact) { appendSeries(acc.with_impact, line.with_impact); appendSeries(acc.offset_with_impact, line.offset_with_impact); }
    }
    onUpdate(acc, acc.complete ? 1 : acc.f_hz.length / body.n_points);
  } });
  return ok ? acc : undefined;
}

/** a transient into an accumulator, as streamSweep */
export async function streamTime(channel, body, onUpdate) {
  const acc = { t_s: [], without_impact: emptySeries(), with_impact: emptySeries(), steady: null, n_points: 0, period_s: null, complete: false };
  const ok = await channel.run('/api/time', { body, onLine: (line) => {
    if (line.kind === 'meta') { acc.n_points = line.n_points; acc.period_s = line.period_s; }
    else if (line.kind === 'transient') {
      for (const t of line.t_s) acc.t_s.push(t);
      appendSeries(acc.without_impact, line.without_impact);
      appendSeries(acc.with_impact, line.with_impact);
    } else if (line.kind === 'steady_period') acc.steady = line;
    else if (line.kind === 'done') acc.complete = true;
    onUpdate(acc, acc.complete ? 1 : acc.n_points ? acc.t_s.length / acc.n_points : 0);
  } });
  return ok ? acc : undefined;
}

/**
 * the stream of `body` into holder[slot] unless it is already there (keys[slot] === its key); queued behind
 * the other heavy requests; onUpdate(acc, frac) per block; onError(err) when it fails (the key is forgotten)
 */
export function ensureStream(stream, channel, body, { holder, keys, slot, force = false, onUpdate, onError }) {
  const key = JSON.stringify(body);
  if (!force && keys[slot] === key) return null;
  keys[slot] = key;
  return enqueueHeavy(channel, async () => {
    try {
      const acc = await stream(channel, body, (a, frac) => { holder[slot] = a; onUpdate(a, frac); });
      return acc;
    } catch (err) {
      keys[slot] = null;
      if (onError) onError(err);
      return undefined;
    }
  });
}
