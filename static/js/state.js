// The dashboard state (preset, params, view) and its compact encoding in the page URL.

import { METRICS } from './studies.js';
import { DEFAULT_UNITS } from './units.js';

export const DEFAULT_VIEW = {
  units: { ...DEFAULT_UNITS },
  tab: 'steady',
  sweep: { f_min_hz: 1, f_max_hz: 30, n_points: 300, with_impact: true, logy: true, quantity: 'amplitude' },
  time: { duration_s: 5, samples_per_period: 64 },
  study: { field: 'material_mass_kg', values: [5000, 6000, 7000], f_min_hz: 1, f_max_hz: 30, n_points: 150, ran: false, logy: true },
  // design checks (sent with every /api/solve); use_spring_h: take h from the spring designer
  checks: { resonance_margin: 0.1, rubber_height_m: 0.04, allowed_shear_strain: 0.5, allowed_compression_strain: 0.15, use_spring_h: false },
  // operating window (/api/window); amplitudes 0-peak in mm as the API takes them
  window: { f_min_hz: 5, f_max_hz: 25, n_points: 81, main_amplitude_min_mm: 2, main_amplitude_max_mm: 6, relative_amplitude_max_mm: 5,
    resonance_margin: 0.1, ran: false },
  runup: { direction: 'up', ramp_time_s: 8, settle_time_s: 1, with_impact: false, points: 2000, ran: false },
  // rubber-spring designer (/api/springs); material: 'modulus' (E, G) or 'shore' (hardness)
  springs: { a_mm: 240, b_mm: 80, h_mm: 40, count: 12, material: 'modulus', E_MPa: 1.8, G_MPa: 0.6, shore_hs: 50 },
  // design-space studies (/api/studies): a grid map over 2 (or 3) fields or a Monte Carlo tolerance study;
  // axes in the fields' own units; limit on the metric in SI (m, rad, fraction); mc.fields: spread in % of the
  // nominal value (uniform: half-width, normal: 1 σ); id: the study shown (stored on the server, reopened by id)
  space: { kind: 'grid', axes: [{ field: 'speed_rpm', min: 600, max: 1000, n: 21 }, { field: 'binding_coefficient', min: 0.1, max: 0.4, n: 16 }],
    use3: false, axis3: { field: 'material_mass_kg', min: 5000, max: 7000, n: 3 }, slice: 0,
    metric: 'amplitude_with_y2_m', limit_on: true, limit_op: 'le', limit_si: 0.001,
    mc: { n: 500, seed: 1, fields: [{ field: 'k2x_N_per_m', dist: 'normal', pct: 10 }, { field: 'material_mass_kg', dist: 'uniform', pct: 20 }] },
    hist: ['amplitude_with_y2_m', 'amplitude_with_x2_m', 'amplitude_with_y1_m', 'change_y2'], id: null },
  collapsed: [],
  caseA: null,
};

export const clone = (o) => JSON.parse(JSON.stringify(o));

/** merge a stored / decoded view over the defaults, one level deep for the object-valued keys */
export function mergeView(view) {
  const out = clone(DEFAULT_VIEW);
  if (!view || typeof view !== 'object') return out;
  for (const [k, v] of Object.entries(view)) {
    if (!(k in out)) continue;
    if (out[k] && typeof out[k] === 'object' && !Array.isArray(out[k]) && v && typeof v === 'object' && !Array.isArray(v)) {
      out[k] = { ...out[k], ...v };
    } else {
      out[k] = v;
    }
  }
  // a view saved with metric names this version does not know falls back to the defaults
  if (!METRICS.includes(out.space.metric)) out.space.metric = DEFAULT_VIEW.space.metric;
  if (!Array.isArray(out.space.hist) || !out.space.hist.every((m) => METRICS.includes(m))) out.space.hist = [...DEFAULT_VIEW.space.hist];
  return out;
}

/** params that differ from the preset's */
export function paramDiff(params, presetParams) {
  const out = {};
  for (const [k, v] of Object.entries(params)) if (presetParams[k] !== v) out[k] = v;
  return out;
}

function viewDiff(view) {
  const out = {};
  for (const [k, v] of Object.entries(view)) {
    const d = DEFAULT_VIEW[k];
    if (d && typeof d === 'object' && !Array.isArray(d) && v && typeof v === 'object') {
      const sub = {};
      for (const [sk, sv] of Object.entries(v)) if (JSON.stringify(sv) !== JSON.stringify(d[sk])) sub[sk] = sv;
      if (Object.keys(sub).length) out[k] = sub;
    } else if (JSON.stringify(v) !== JSON.stringify(d)) {
      out[k] = v;
    }
  }
  return out;
}

/** a view value in the URL: plain text for strings, JSON for numbers, booleans, arrays and objects */
const encodeValue = (v) => (typeof v === 'string' && !/^[[{"\d-]|^(true|false|null)$/.test(v) ? v : JSON.stringify(v));
function decodeValue(text) { try { return JSON.parse(text); } catch (_) { return text; } }

/** "#preset=…&k1x_N_per_m=5e6&v.units.len=um&v.tab=sweep": the preset, the changed params and the non-default view */
export function encodeHash(state, presetParams) {
  const q = new URLSearchParams();
  q.set('preset', state.preset);
  for (const [k, v] of Object.entries(paramDiff(state.params, presetParams))) q.set(k, String(v));
  for (const [k, v] of Object.entries(viewDiff(state.view))) {
    const d = DEFAULT_VIEW[k];
    if (d && typeof d === 'object' && !Array.isArray(d) && v && typeof v === 'object') {
      for (const [sk, sv] of Object.entries(v)) q.set(`v.${k}.${sk}`, encodeValue(sv));
    } else {
      q.set(`v.${k}`, encodeValue(v));
    }
  }
  return '#' + q.toString().replace(/%2C/g, ',').replace(/%3A/g, ':');
}

/** the inverse of encodeHash; null when the hash holds no state */
export function decodeHash(hash, presetsByName, fields) {
  const text = (hash || '').replace(/^#/, '');
  if (!text) return null;
  const q = new URLSearchParams(text);
  const preset = q.get('preset');
  if (!preset || !presetsByName[preset]) return null;
  const params = clone(presetsByName[preset].params);
  const view = {};
  for (const [k, v] of q.entries()) {
    if (k.startsWith('v.')) {
      const [, top, sub] = k.split('.');
      if (sub) (view[top] = view[top] || {})[sub] = decodeValue(v);
      else view[top] = decodeValue(v);
    } else if (k !== 'preset' && k in params) {
      const choice = fields[k] && 'choices' in fields[k];
      if (choice || (v.trim() !== '' && Number.isFinite(Number(v)))) params[k] = choice ? v : Number(v); // a mangled number keeps the preset's
    }
  }
  return { preset, params, view: mergeView(view) };
}
