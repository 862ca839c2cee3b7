// Display units and every unit conversion of the dashboard: mm | µm, Hz | rpm, 0-peak | peak-to-peak,
// N -> kN, m <-> mm, and the rule "φ in rad, the other degrees of freedom in mm" (the API's series keys).

export const DOFS = ['x1', 'y1', 'x2', 'y2', 'phi'];
export const LINEAR_DOFS = ['x1', 'y1', 'x2', 'y2'];
export const DOF_LABEL = { x1: 'x₁', y1: 'y₁', x2: 'x₂', y2: 'y₂', phi: 'φ' };

export const DEFAULT_UNITS = { len: 'mm', freq: 'Hz', amp: '0pk' };
const CHOICES = { len: ['mm', 'um'], freq: ['Hz', 'rpm'], amp: ['0pk', 'pp'] };

/** the API unit of a degree of freedom's displacement */
export const apiUnit = (dof) => (dof === 'phi' ? 'rad' : 'mm');
/** the API key of a DOF's series ("x1_mm", "phi_rad") and of a statistic ("amplitude_mm") */
export const seriesKey = (dof) => `${dof}_${apiUnit(dof)}`;
export const statKey = (dof, q) => `${q}_${apiUnit(dof)}`;

export const kN = (newton) => newton / 1000;
export const mToMm = (m) => m * 1000;
export const mmToM = (mm) => mm / 1000;
export const hzToRpm = (hz) => hz * 60;
export const rpmToHz = (rpm) => rpm / 60;
export const toPercent = (frac) => frac * 100;
export const fromPercent = (pct) => pct / 100;

export class Units {
  /** u: {len, freq, amp}; unknown values fall back to the defaults */
  constructor(u) {
    for (const [k, vals] of Object.entries(CHOICES)) this[k] = u && vals.includes(u[k]) ? u[k] : DEFAULT_UNITS[k];
  }
  /** factor from mm to the display length unit */
  get lenFactor() { return this.len === 'um' ? 1000 : 1; }
  get lenLabel() { return this.len === 'um' ? 'µm' : 'mm'; }
  get freqLabel() { return this.freq === 'rpm' ? 'rpm' : 'Hz'; }
  /** the axis title of a frequency axis: "f [Hz]" or "n [rpm]" */
  get freqTitle() { return this.freq === 'rpm' ? 'speed n [rpm]' : 'frequency f [Hz]'; }
  get freqSym() { return this.freq === 'rpm' ? 'n' : 'f'; }
  get ampFactor() { return this.amp === 'pp' ? 2 : 1; }
  get ampLabel() { return this.amp === 'pp' ? 'peak-to-peak' : '0-peak'; }
  get ampShort() { return this.amp === 'pp' ? 'p-p' : '0-pk'; }
  /** a displacement (mm from the API, or rad for phi) in display units */
  disp(dof, v) { return dof === 'phi' ? v : v * this.lenFactor; }
  /** an amplitude (0-peak from the API) in display units */
  ampl(dof, v) { return this.disp(dof, v) * this.ampFactor; }
  /** display amplitude -> API 0-peak mm */
  amplToMm(v) { return v / (this.lenFactor * this.ampFactor); }
  /** a length in m in the display length unit */
  lenOfM(m) { return mToMm(m) * this.lenFactor; }
  dispUnit(dof) { return dof === 'phi' ? 'rad' : this.lenLabel; }
  freq_(hz) { return this.freq === 'rpm' ? hzToRpm(hz) : hz; }
  freqToHz(v) { return this.freq === 'rpm' ? rpmToHz(v) : v; }
  /** formatter for a displacement value in display units */
  fmtDisp(dof, v) {
    if (v === null || v === undefined || !Number.isFinite(v)) return '—';
    if (dof === 'phi') return fmtExp(v, 3);
    return this.len === 'um' ? v.toFixed(1) : v.toFixed(3);
  }
  fmtFreq(hz) {
    const v = this.freq_(hz);
    return this.freq === 'rpm' ? v.toFixed(1) : v.toFixed(3);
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
