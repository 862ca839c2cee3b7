// Display units and every unit conversion of the dashboard: mm | µm, Hz | rpm, 0-peak | peak-to-peak,
// N -> kN, m <-> mm. The degrees of freedom, their symbols and API units (φ in rad, the others in mm), the
// toggles, their defaults, labels and factors are the server's presentation table (core/presentation.py),
// read from GET /api/schema (`dofs`, `presentation`): lib/schema.js calls configureUnits on load.

/** filled by configureUnits: the DOF names in q's order, the linear ones, their symbols */
export const DOFS = [];
export const LINEAR_DOFS = [];
export const DOF_LABEL = {};
/** the page's toggles and their defaults ({len, freq, amp}) */
export const DEFAULT_UNITS = {};
const CHOICES = {};
const RULES = { apiUnit: {}, length: 'mm', labels: {}, short: {}, amp: {}, factors: {}, suffix: {}, decimals: {} };
const refill = (target, entries) => { for (const k of Object.keys(target)) delete target[k]; Object.assign(target, entries); };

/** take the DOFs and unit rules of a GET /api/schema document */
export function configureUnits(schema) {
  const p = schema.presentation;
  DOFS.splice(0, DOFS.length, ...schema.dofs.map((d) => d.name));
  refill(DOF_LABEL, Object.fromEntries(schema.dofs.map((d) => [d.name, d.symbol])));
  refill(RULES.apiUnit, Object.fromEntries(schema.dofs.map((d) => [d.name, d.unit])));
  RULES.length = p.length_unit;
  LINEAR_DOFS.splice(0, LINEAR_DOFS.length, ...DOFS.filter((d) => RULES.apiUnit[d] === RULES.length));
  refill(CHOICES, Object.fromEntries(p.page_toggles.map((k) => [k, p.unit_choices[k]])));
  refill(DEFAULT_UNITS, Object.fromEntries(p.page_toggles.map((k) => [k, p.default_units[k]])));
  refill(RULES.labels, p.unit_labels);
  refill(RULES.short, p.unit_short);
  refill(RULES.amp, p.amplitude_factor);
  refill(RULES.suffix, p.key_suffix);
  refill(RULES.decimals, p.display_decimals);
  refill(RULES.factors, Object.fromEntries(p.factors.map((f) => [`${f.from}>${f.to}`, f.factor])));
}

const factor = (from, to) => {
  const f = RULES.factors[`${from}>${to}`];
  if (f === undefined) throw new Error(`no conversion ${from} -> ${to} in the schema's presentation table`);
  return f;
};
/** a DOF whose API unit is the length unit (mm): it follows the length toggle; φ (rad) does not */
export const isLength = (dof) => RULES.apiUnit[dof] === RULES.length;
/** the API unit of a degree of freedom's displacement */
export const apiUnit = (dof) => RULES.apiUnit[dof];
/** the API key of a DOF's series ("x1_mm", "phi_rad") and of a statistic ("amplitude_mm") */
export const seriesKey = (dof) => `${dof}_${RULES.suffix[apiUnit(dof)]}`;
export const statKey = (dof, q) => `${q}_${RULES.suffix[apiUnit(dof)]}`;

export const kN = (newton) => newton * factor('N', 'kN');
export const mToMm = (m) => m * factor('m', 'mm');
export const mmToM = (mm) => mm / factor('m', 'mm');
export const hzToRpm = (hz) => hz * factor('Hz', 'rpm');
export const rpmToHz = (rpm) => rpm / factor('Hz', 'rpm');
export const toPercent = (frac) => frac * 100;
export const fromPercent = (pct) => pct / 100;

export class Units {
  /** u: {len, freq, amp}; unknown values fall back to the defaults (configureUnits first) */
  constructor(u) {
    for (const [k, vals] of Object.entries(CHOICES)) this[k] = u && vals.includes(u[k]) ? u[k] : DEFAULT_UNITS[k];
  }
  /** factor from mm to the display length unit */
  get lenFactor() { return factor(RULES.length, this.len); }
  get lenLabel() { return RULES.labels[this.len]; }
  get freqLabel() { return RULES.labels[this.freq]; }
  /** the axis title of a frequency axis: "f [Hz]" or "n [rpm]" */
  get freqTitle() { return this.freq === 'rpm' ? 'speed n [rpm]' : 'frequency f [Hz]'; }
  get freqSym() { return this.freq === 'rpm' ? 'n' : 'f'; }
  get ampFactor() { return RULES.amp[this.amp]; }
  get ampLabel() { return RULES.labels[this.amp]; }
  get ampShort() { return RULES.short[this.amp]; }
  /** a displacement in the API's unit (a length in mm, φ in rad) in display units */
  disp(dof, v) { return isLength(dof) ? v * this.lenFactor : v; }
  /** an amplitude (0-peak from the API) in display units */
  ampl(dof, v) { return this.disp(dof, v) * this.ampFactor; }
  /** display amplitude -> API 0-peak mm */
  amplToMm(v) { return v / (this.lenFactor * this.ampFactor); }
  /** a length in m in the display length unit */
  lenOfM(m) { return mToMm(m) * this.lenFactor; }
  /** a length from the API (mm) in the display length unit */
  len_(mm) { return mm * this.lenFactor; }
  /** a 0-peak length from the API (mm) in the display unit and convention */
  lenAmpl(mm) { return mm * this.lenFactor * this.ampFactor; }
  /** a length in display units as text (the served decimals: 1 in µm, 3 in mm) */
  fmtLen(v) { return Number.isFinite(v) ? v.toFixed(RULES.decimals[this.len]) : '—'; }
  dispUnit(dof) { return isLength(dof) ? this.lenLabel : apiUnit(dof); }
  freq_(hz) { return hz * factor('Hz', this.freq); }
  freqToHz(v) { return v / factor('Hz', this.freq); }
  /** formatter for a displacement value in display units */
  fmtDisp(dof, v) {
    if (v === null || v === undefined || !Number.isFinite(v)) return '—';
    return isLength(dof) ? this.fmtLen(v) : fmtExp(v, 3);
  }
  fmtFreq(hz) {
    const v = this.freq_(hz);
    return v.toFixed(RULES.decimals[this.freq]);
  }
}

export function fmtExp(v, digits = 3) {
  if (!Number.isFinite(v)) return '—';
  if (v === 0) return '0';
  return v.toExponential(digits).replace('e+', 'e').replace(/e(-?)0*(\d)/, 'e$1$2');
}

/** a compact number for boxes: up to `sig` significant digits, exponent for large/small */
export function fmtNum(v, sig = 5) {
  if (v === null || v === undefined || Number.isNaN(v)) return '';
  if (typeof v !== 'number') return String(v);
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (a >= 1e6 || a < 1e-3) return fmtExp(Number(v.toPrecision(sig)), Math.max(0, sig - 1)).replace(/\.?0+e/, 'e');
  return String(Number(v.toPrecision(sig)));
}

/** a value for exports: 6 significant digits, plain text */
export const fmtExport = (v) => (typeof v === 'number' && Number.isFinite(v) ? String(Number(v.toPrecision(6))) : v === null || v === undefined ? '' : String(v));

export function fmtPct(frac, digits = 2) {
  if (frac === null || frac === undefined || !Number.isFinite(frac)) return '—';
  const p = toPercent(frac);
  return (p >= 0 ? '+' : '') + p.toFixed(digits) + ' %';
}

export function fmtKN(newton, digits = 1) {
  if (!Number.isFinite(newton)) return '—';
  return kN(newton).toFixed(digits);
}
