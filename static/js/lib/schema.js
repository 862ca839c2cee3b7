// The API's schema (GET /api/schema): fields, groups, options, presets, request fields with their
// defaults and bounds, limits, study metrics and KPI bands. Every bound, default, limit and metric name
// the dashboard uses comes from here.

import { getJSON } from './request.js';
import { configureUnits, fmtNum } from './units.js';

let SCHEMA = null;

/** load the schema once (useSchema) */
export async function loadSchema() {
  return useSchema(await getJSON('/api/schema'));
}

/** take a GET /api/schema document: presets normalised to {name, title, description, params, provenance},
 *  the DOFs and unit rules handed to units.js */
export function useSchema(raw) {
  configureUnits(raw);
  const presets = {};
  for (const [name, p] of Object.entries(raw.presets)) {
    presets[name] = { name, title: p.title || name, description: p.description || '', params: p.values, provenance: p.provenance || {}, designRanges: p.design_ranges || {} };
  }
  SCHEMA = { ...raw, presets, byField: Object.fromEntries(raw.fields.map((f) => [f.name, f])) };
  return SCHEMA;
}

export const schema = () => SCHEMA;

/** a scenario field's metadata (numeric fields) */
export const field = (name) => SCHEMA.byField[name] || null;
export const isOption = (name) => !!(SCHEMA.options && SCHEMA.options[name]);
export const numericFields = () => SCHEMA.fields.map((f) => f.name);
export const fieldNames = () => [...numericFields(), ...Object.keys(SCHEMA.options || {})];
export const preset = (name) => SCHEMA.presets[name];
export const presetNames = () => Object.keys(SCHEMA.presets);

/** a request field's metadata: {default, min, max, exclusive_min, exclusive_max, values, help} */
export const reqField = (req, name) => ((SCHEMA.requests || {})[req] || {})[name] || null;
export const reqDefault = (req, name) => reqField(req, name).default;
export const limit = (name) => SCHEMA.limits.api[name];
export const metricNames = () => SCHEMA.metrics.map((m) => m.name);
export const kpis = () => SCHEMA.kpis || [];
/** the multiples k of the operating speed the resonance checks compare the modes with */
export const harmonics = () => SCHEMA.harmonics_checked;
/** section 5's studies: {name, field, values | factors (of the scenario's value), figure} */
export const paperStudies = () => SCHEMA.paper_studies;

/** "n [rpm]": a field's symbol and unit */
export function fieldTitle(name) {
  const f = field(name);
  if (!f) return name;
  return `${f.symbol || name}${f.unit && f.unit !== '-' ? ` [${f.unit}]` : ''}`;
}
export const fieldSymbol = (name) => (field(name) && field(name).symbol) || name;
export const fieldUnit = (name) => (field(name) && field(name).unit) || '';

/** why v is outside meta's range (null when inside); scale converts a range bound to the shown unit */
export function rangeError(meta, v, scale = (x) => x) {
  if (!Number.isFinite(v)) return 'not a number';
  const lo = meta.min, hi = meta.max;
  const exLo = !!meta.exclusive_min, exHi = !!meta.exclusive_max;
  const bad = (lo !== null && lo !== undefined && (exLo ? v <= scale(lo) : v < scale(lo)))
    || (hi !== null && hi !== undefined && (exHi ? v >= scale(hi) : v > scale(hi)));
  if (!bad) return null;
  const a = lo === null || lo === undefined ? '' : `${fmtNum(scale(lo), 6)} ${exLo ? '<' : '≤'} `;
  const b = hi === null || hi === undefined ? '' : ` ${exHi ? '<' : '≤'} ${fmtNum(scale(hi), 6)}`;
  return `must be ${a}value${b}`;
}
