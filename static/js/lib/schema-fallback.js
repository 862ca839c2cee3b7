// The schema of a server without GET /api/schema, built from GET /api/presets and the request
// models' bounds as that server version has them.

import { getJSON } from './request.js';

const R = (d, min = null, max = null, extra = {}) => ({ default: d, min, max, ...extra });
const GROUPS = [
  ['operation', 'Operation', ['speed_rpm', 'excitation']],
  ['main', 'Main frame & isolation springs', ['m1_kg', 'J1_kg_m2', 'm0e_kg_m', 'l1_m', 'l2_m', 'k1x_N_per_m', 'k1y_N_per_m', 'c1x_N_s_per_m', 'c1y_N_s_per_m']],
  ['floating', 'Floating frame, shear springs & panels', ['m2_kg', 'k2x_N_per_m', 'k2y_N_per_m', 'k3x_N_per_m', 'c2x_N_s_per_m', 'c2y_N_s_per_m', 'c3x_N_s_per_m']],
  ['material', 'Material & impact', ['material_mass_kg', 'binding_coefficient', 'panel_accel_g', 'panel_work_time_s', 'impact_duration_s']],
  ['deck', 'Deck geometry', ['gamma_deg', 'beta_deg', 'arc_angle_deg', 'arc_radius_m', 'centroid_radius_m', 'centroid_angle_deg']],
  ['options', 'Model options', ['mass_placement', 'impact_feedback', 'force_split', 'panel_scaling']],
];
const F = { ge: 0.1, le: 200 };
const REQUESTS = {
  checks: { resonance_margin: R(0.1, 0, 1, { exclusive_min: true }), rubber_height_m: R(0.04, 0, 1, { exclusive_min: true }),
    allowed_shear_strain: R(0.5, 0, 5, { exclusive_min: true }), allowed_compression_strain: R(0.15, 0, 5, { exclusive_min: true }) },
  sweep: { f_min_hz: R(1, F.ge, F.le), f_max_hz: R(30, F.ge, F.le), n_points: R(300, 2, 1000), with_impact: R(true) },
  time: { duration_s: R(5, 0, 60, { exclusive_min: true }), samples_per_period: R(64, 8, 512) },
  study: { field: R('material_mass_kg'), values: R([5000, 6000, 7000]), f_min_hz: R(1, F.ge, F.le), f_max_hz: R(30, F.ge, F.le), n_points: R(150, 2, 300) },
  window: { f_min_hz: R(5, F.ge, F.le), f_max_hz: R(25, F.ge, F.le), n_points: R(81, 2, 400), main_amplitude_min_mm: R(2, 0, 1000),
    main_amplitude_max_mm: R(6, 0, 1000), relative_amplitude_max_mm: R(5, 0, 1000), resonance_margin: R(0.1, 0, 1) },
  runup: { ramp_time_s: R(8, 0.1, 30, { exclusive_min: true }), settle_time_s: R(1, 0, 10), direction: R('up', null, null, { values: ['up', 'down'] }),
    with_impact: R(false), points: R(2000, 100, 20000) },
  springs: { a_mm: R(240, 1, 2000), b_mm: R(80, 1, 2000), h_mm: R(40, 1, 2000), E_MPa: R(1.8, 0.01, 1000), G_MPa: R(0.6, 0.01, 1000),
    shore_hs: R(50, 20, 90), count: R(12, 1, 10000) },
};
const LIMITS = { study_values: 8, grid_samples: 20000, mc_samples: 20000, grid_axis_points: 201, mc_fields: 10 };
const siUnit = (d) => (d === 'phi' ? 'rad' : 'm');
const DOFS = ['x1', 'y1', 'x2', 'y2', 'phi'];
const METRICS = [...DOFS.map((d) => [`amplitude_with_${d}_${siUnit(d)}`, siUnit(d)]), ...DOFS.map((d) => [`amplitude_without_${d}_${siUnit(d)}`, siUnit(d)]),
  ...DOFS.map((d) => [`change_${d}`, '-']), ['Fx_max_over_P', '-'], ['Fy_max_over_P', '-'], ['resonance_margin_min', '-']];

function parseDescription(desc) {
  const m = /^([^,]+),\s*(.*?)\s*(?:\[([^\]]*)\])?$/.exec(desc || '');
  if (!m) return { symbol: '', text: desc || '', unit: '' };
  return { symbol: m[1].trim(), text: m[2].trim(), unit: (m[3] || '').trim() };
}

/** the contract-shaped schema from GET /api/presets */
export async function fallbackSchema() {
  const p = await getJSON('/api/presets');
  const groupOf = {};
  for (const [id, , names] of GROUPS) for (const n of names) groupOf[n] = id;
  const fields = [];
  const options = {};
  for (const [name, f] of Object.entries(p.fields)) {
    if ('choices' in f) {
      options[name] = { values: f.choices, default: f.choices[0], label: name.replace(/_/g, ' '), help: f.description, group: groupOf[name] || 'options' };
      continue;
    }
    const d = parseDescription(f.description);
    const log = (f.min > 0 && f.max / f.min > 100) || (f.min === 0 && f.max >= 1e6);
    fields.push({ name, symbol: d.symbol, label: d.text, unit: d.unit, min: f.min, max: f.max, log, group: groupOf[name] || 'options', help: f.description });
  }
  const order = GROUPS.flatMap(([, , names]) => names);
  fields.sort((a, b) => order.indexOf(a.name) - order.indexOf(b.name));
  return {
    fields, options, groups: GROUPS.map(([id, title]) => ({ id, title })),
    presets: Object.fromEntries(p.presets.map((x) => [x.name, { title: x.title, description: x.description, values: x.params, provenance: x.provenance }])),
    default_preset: p.default, requests: REQUESTS, limits: { api: LIMITS },
    metrics: METRICS.map(([name, unit]) => ({ name, unit, help: '' })), kpis: [],
  };
}
