// The dashboard's view (units, tab, every tab's inputs, case A) with its defaults from the schema,
// a typed merge of stored / linked views (unknown or wrong-typed entries fall back to the defaults),
// and the compact encoding of the page state in the URL hash.

import { DEFAULT_UNITS } from './units.js';
import { field, isOption, kpis, metricNames, numericFields, preset, rangeError, reqDefault, reqField } from './schema.js';
import { saneTargets, targetDoc } from '../ui/targets.js';

/** the tabs of the page: its tab buttons (static/index.html), so a new tab is one button line there */
export const TABS = [...document.querySelectorAll('.tabs button[data-tab]')].map((b) => b.dataset.tab);
export const clone = (o) => JSON.parse(JSON.stringify(o));
const isObj = (v) => !!v && typeof v === 'object' && !Array.isArray(v);

/** a metric of the schema by its parts ("amplitude_with", "y2") */
export const metricOf = (prefix, dof) => metricNames().find((m) => m.startsWith(`${prefix}_${dof}`)) || metricNames()[0];

/** a grid axis around a field's nominal value (± 20 %, inside the field's range) */
export function defaultAxis(name, nominal, n = 11) {
  const { min: lo, max: hi } = field(name);
  let a = nominal * 0.8, b = nominal * 1.2;
  if (!(nominal > 0)) { a = lo; b = hi; }
  const r = (v) => Number(v.toPrecision(3));
  a = Math.max(lo, r(Math.min(a, b))); b = Math.min(hi, r(Math.max(a, b)));
  if (!(b > a)) { a = lo; b = hi; }
  return { field: name, min: a, max: b, n };
}

const pick = (req, names) => Object.fromEntries(names.map((n) => [n, reqDefault(req, n)]));

/** the default view of the default preset; study: the study shown first ({field, values}) */
export function defaultView(presetParams, study) {
  const axis = (name, n) => defaultAxis(name, presetParams[name], n);
  const nums = numericFields();
  return {
    units: { ...DEFAULT_UNITS },
    tab: 'steady',
    sweep: { ...pick('sweep', ['f_min_hz', 'f_max_hz', 'n_points', 'with_impact']), logy: true, quantity: 'amplitude' },
    time: pick('time', ['duration_s', 'samples_per_period']),
    study: { ...pick('study', ['f_min_hz', 'f_max_hz', 'n_points']), ...study, ran: false, logy: true },
    checks: { ...pick('checks', ['resonance_margin', 'rubber_height_m', 'allowed_shear_strain', 'allowed_compression_strain']), use_spring_h: false },
    window: { ...pick('window', ['f_min_hz', 'f_max_hz', 'n_points', 'main_amplitude_min_mm', 'main_amplitude_max_mm', 'relative_amplitude_max_mm',
      'resonance_margin']), ran: false },
    runup: { ...pick('runup', ['direction', 'ramp_time_s', 'settle_time_s', 'with_impact', 'points']), ran: false },
    // count and a at these defaults: matched to the scenario's k2x when the page starts (tabs/springs.js)
    springs: { ...pick('springs', ['a_mm', 'b_mm', 'h_mm', 'count', 'E_MPa', 'G_MPa', 'shore_hs']), material: 'modulus' },
    space: { kind: 'grid', axes: [axis(nums[0], 21), axis('binding_coefficient' in presetParams ? 'binding_coefficient' : nums[1], 16)],
      use3: false, axis3: axis(nums[2], 3), slice: 0,
      metric: metricOf('amplitude_with', 'y2'), limit_on: true, limit_op: 'le', limit_si: 0.001,
      mc: { n: 500, seed: reqDefault('studies_monte_carlo', 'seed'), fields: [{ field: 'k2x_N_per_m', dist: 'normal', pct: 10 }, { field: 'material_mass_kg', dist: 'uniform', pct: 20 }]
        .filter((r) => nums.includes(r.field)) },
      hist: [['amplitude_with', 'y2'], ['amplitude_with', 'x2'], ['amplitude_with', 'y1'], ['change', 'y2']].map(([p, d]) => metricOf(p, d)),
      id: null },
    calibrate: { name: 'measurements', dataset: '', starts: reqDefault('calibrations', 'starts'), seed: reqDefault('calibrations', 'seed'), fit: [{ field: 'm0e_kg_m', min: null, max: null }].filter((r) => nums.includes(r.field)) },
    measure: { id: '', segment: -1 }, // a stored measurement (POST /api/measurements) and the segment shown
    assistant: {
      sobol: { n: reqDefault('studies_sobol', 'n'), seed: reqDefault('studies_sobol', 'seed'), metric: metricOf('amplitude_with', 'x2'),
        fields: ['k2x_N_per_m', 'm0e_kg_m'].filter((f) => nums.includes(f)).map((f) => ({ field: f, dist: 'uniform', a: axis(f).min, b: axis(f).max })) },
      opt: { vary: [axis('speed_rpm')].map(({ field: f, min, max }) => ({ field: f, min, max })),
        objectives: [{ metric: 'main_stroke_m', sense: 'maximize', target: 0 }, { metric: 'foundation_force_N', sense: 'minimize', target: 0 }],
        two: false, constraints: [{ metric: 'resonance_margin_min', sense: '>=', limit: targetDoc('resonance_margin_min').default.pass[0] }],
        popsize: reqDefault('studies_optimize', 'popsize'), maxiter: reqDefault('studies_optimize', 'maxiter'), seed: reqDefault('studies_optimize', 'seed') },
    },
    provenance: {}, // {field: {value, text, calibration}}: a fitted value's provenance ("calibrated: to … (v ± s)", the calibration's id) while the field keeps that value
    kpi_bands: {}, // an old link's key-figure bands (API units): a view of the targets, which override them
    targets: {}, // the design targets changed from their defaults (SI, GET /api/schema targets): every request sends them
    studies: { sobol: null, optimize: null }, // the ids of the assistant's last finished studies (the design report's sections)
    viewer: {}, // the 3D view's settings changed from the viewer's defaults (GET /api/viewer/scene/{token} .settings)
    speed_mode: 'same_machine',
    collapsed: [],
    caseA: null,
  };
}

/** v merged over the default d: same types only, unknown keys dropped */
function typed(d, v) {
  if (d === null) return v === null || typeof v === 'string' || (typeof v === 'number' && Number.isFinite(v)) || typeof v === 'boolean' ? v : null;
  if (Array.isArray(d)) {
    if (!Array.isArray(v)) return clone(d);
    if (!d.length) return v.every((x) => typeof x === 'string') ? v : [];
    if (isObj(d[0])) return v.every(isObj) ? v.map((x, i) => typed(d[Math.min(i, d.length - 1)], x)) : clone(d);
    return v.every((x) => typeof x === typeof d[0] && (typeof x !== 'number' || Number.isFinite(x))) ? v : clone(d);
  }
  if (isObj(d)) {
    if (!isObj(v)) return clone(d);
    if (!Object.keys(d).length) return v;
    const out = {};
    for (const k of Object.keys(d)) out[k] = k in v ? typed(d[k], v[k]) : clone(d[k]);
    return out;
  }
  if (typeof d === 'number') return typeof v === 'number' && Number.isFinite(v) ? v : d;
  return typeof v === typeof d ? v : d;
}

const REQ_OF = { sweep: 'sweep', time: 'time', study: 'study', checks: 'checks', window: 'window', runup: 'runup', springs: 'springs' };
const ENUMS = { 'sweep.quantity': ['amplitude', 'offset'], 'springs.material': ['modulus', 'shore'], 'space.kind': ['grid', 'monte_carlo'],
  'space.limit_op': ['le', 'ge'] };

/** numbers outside their request bounds and unknown names back to the defaults */
function sane(out, def) {
  for (const [sec, req] of Object.entries(REQ_OF)) {
    for (const [k, v] of Object.entries(out[sec])) {
      const meta = reqField(req, k);
      if (!meta) continue;
      if (meta.values && !meta.values.includes(v)) out[sec][k] = def[sec][k];
      else if (typeof v === 'number' && (meta.min !== undefined || meta.max !== undefined) && rangeError(meta, v)) out[sec][k] = def[sec][k];
    }
  }
  for (const [path, values] of Object.entries(ENUMS)) {
    const [a, b] = path.split('.');
    if (!values.includes(out[a][b])) out[a][b] = def[a][b];
  }
  if (!TABS.includes(out.tab)) out.tab = def.tab;
  if (!['same_machine', 'fixed'].includes(out.speed_mode)) out.speed_mode = def.speed_mode;
  const nums = numericFields();
  const sp = out.space;
  if (!nums.includes(out.study.field)) out.study.field = def.study.field;
  if (sp.axes.length !== 2 || ![...sp.axes, sp.axis3].every((a) => nums.includes(a.field))) { sp.axes = clone(def.space.axes); sp.axis3 = clone(def.space.axis3); }
  if (!sp.mc.fields.every((r) => nums.includes(r.field) && ['normal', 'uniform'].includes(r.dist))) sp.mc.fields = clone(def.space.mc.fields);
  const metrics = metricNames();
  if (!metrics.includes(sp.metric)) sp.metric = def.space.metric;
  if (!sp.hist.every((m) => m === '' || metrics.includes(m))) sp.hist = clone(def.space.hist);
  const ordered = (b) => b[0] === null || b[1] === null || b[0] <= b[1];
  const bandOk = (b) => Array.isArray(b) && b.length === 2 && b.every((x) => x === null || (typeof x === 'number' && Number.isFinite(x)));
  out.kpi_bands = Object.fromEntries(Object.entries(out.kpi_bands).filter(([k, v]) => kpis().some((x) => x.name === k) && isObj(v) && bandOk(v.pass) && bandOk(v.warn) && ordered(v.pass) && ordered(v.warn))
    .map(([k, v]) => [k, { pass: v.pass, warn: v.warn }]));
  out.targets = saneTargets(out.targets);
  out.viewer = Object.fromEntries(Object.entries(out.viewer).filter(([k, v]) => viewerSettingOk(k, v)));
  out.provenance = Object.fromEntries(Object.entries(out.provenance).filter(([k, v]) => nums.includes(k) && isObj(v)
    && typeof v.value === 'number' && typeof v.text === 'string')
    .map(([k, v]) => [k, { value: v.value, text: v.text, ...(typeof v.calibration === 'string' ? { calibration: v.calibration } : {}) }]));
  const known = (rows, key, names) => rows.every((r) => names.includes(r[key]));
  if (!known(out.calibrate.fit, 'field', nums)) out.calibrate.fit = clone(def.calibrate.fit);
  const as = out.assistant;
  if (!known(as.sobol.fields, 'field', nums)) as.sobol.fields = clone(def.assistant.sobol.fields);
  if (!metrics.includes(as.sobol.metric)) as.sobol.metric = def.assistant.sobol.metric;
  if (!known(as.opt.vary, 'field', nums) || as.opt.objectives.length !== 2 || !known(as.opt.objectives, 'metric', metrics)
    || !known(as.opt.constraints, 'metric', metrics)) as.opt = clone(def.assistant.opt);
  const a = out.caseA;
  if (!(isObj(a) && typeof a.preset === 'string' && preset(a.preset) && isObj(a.params))) out.caseA = null;
  return out;
}

/** a 3D view setting of POST /api/viewer/scene in its range (booleans: the fields without bounds) */
function viewerSettingOk(name, v) {
  const meta = reqField('viewer_scene', name);
  if (!meta) return false;
  return meta.min === undefined ? typeof v === 'boolean' : typeof v === 'number' && !rangeError(meta, v);
}

/** a stored / decoded view over the defaults; never throws */
export function mergeView(view, def) {
  const out = typed(def, isObj(view) ? view : {});
  out.caseA = isObj(view) && isObj(view.caseA) ? view.caseA : null;
  return sane(out, def);
}

/** params that differ from the preset's */
export function paramDiff(params, presetParams) {
  const out = {};
  for (const [k, v] of Object.entries(params)) if (presetParams[k] !== v) out[k] = v;
  return out;
}

function viewDiff(view, def) {
  const out = {};
  for (const [k, v] of Object.entries(view)) {
    const d = def[k];
    if (isObj(d) && isObj(v)) {
      const sub = {};
      for (const [sk, sv] of Object.entries(v)) if (JSON.stringify(sv) !== JSON.stringify(d[sk])) sub[sk] = sv;
      if (Object.keys(sub).length) out[k] = sub;
    } else if (JSON.stringify(v) !== JSON.stringify(d)) out[k] = v;
  }
  return out;
}

/** a view value in the URL: plain text for strings, JSON for numbers, booleans, arrays and objects */
const encodeValue = (v) => (typeof v === 'string' && !/^[[{"\d-]|^(true|false|null)$/.test(v) ? v : JSON.stringify(v));
function decodeValue(text) { try { return JSON.parse(text); } catch (_) { return text; } }

/** "#preset=…&k1x_N_per_m=5e6&v.units.len=um&v.tab=sweep": the preset, the changed params and the non-default view */
export function encodeHash(state, presetParams, def) {
  const q = new URLSearchParams();
  q.set('preset', state.preset);
  for (const [k, v] of Object.entries(paramDiff(state.params, presetParams))) q.set(k, String(v));
  for (const [k, v] of Object.entries(viewDiff(state.view, def))) {
    if (isObj(def[k]) && isObj(v)) for (const [sk, sv] of Object.entries(v)) q.set(`v.${k}.${sk}`, encodeValue(sv));
    else q.set(`v.${k}`, encodeValue(v));
  }
  return '#' + q.toString().replace(/%2C/g, ',').replace(/%3A/g, ':');
}

/** the inverse of encodeHash; null when the hash holds no state */
export function decodeHash(hash, def) {
  const text = (hash || '').replace(/^#/, '');
  if (!text) return null;
  const q = new URLSearchParams(text);
  const name = q.get('preset');
  if (!name || !preset(name)) return null;
  const params = clone(preset(name).params);
  const view = {};
  for (const [k, v] of q.entries()) {
    if (k.startsWith('v.')) {
      const [, top, sub] = k.split('.');
      if (sub) (view[top] = isObj(view[top]) ? view[top] : {})[sub] = decodeValue(v);
      else view[top] = decodeValue(v);
    } else if (k !== 'preset' && k in params) {
      const choice = isOption(k);
      if (choice || (v.trim() !== '' && Number.isFinite(Number(v)))) params[k] = choice ? v : Number(v); // a mangled number keeps the preset's
    }
  }
  return { preset: name, params, view: mergeView(view, def) };
}

