// Display units (mm | µm, Hz | rpm, 0-peak | peak-to-peak) and number formatting.

export const DOFS = ['x1', 'y1', 'x2', 'y2', 'phi'];
export const LINEAR_DOFS = ['x1', 'y1', 'x2', 'y2'];
export const DOF_LABEL = { x1: 'x₁', y1: 'y₁', x2: 'x₂', y2: 'y₂', phi: 'φ' };

export const DEFAULT_UNITS = { len: 'mm', freq: 'Hz', amp: '0pk' };

export class Units {
  constructor(u) { Object.assign(this, DEFAULT_UNITS, u || {}); }
  /** factor from mm to the display length unit */
  get lenFactor() { return this.len === 'um' ? 1000 : 1; }
  get lenLabel() { return this.len === 'um' ? 'µm' : 'mm'; }
  get freqLabel() { return this.freq === 'rpm' ? 'rpm' : 'Hz'; }
  get ampFactor() { return this.amp === 'pp' ? 2 : 1; }
  get ampLabel() { return this.amp === 'pp' ? 'peak-to-peak' : '0-peak'; }
  get ampShort() { return this.amp === 'pp' ? 'p-p' : '0-pk'; }
  /** a displacement (mm from the API, or rad for phi) in display units */
  disp(dof, v) { return dof === 'phi' ? v : v * this.lenFactor; }
  /** an amplitude (0-peak from the API) in display units */
  ampl(dof, v) { return this.disp(dof, v) * this.ampFactor; }
  dispUnit(dof) { return dof === 'phi' ? 'rad' : this.lenLabel; }
  freq_(hz) { return this.freq === 'rpm' ? hz * 60 : hz; }
  freqToHz(v) { return this.freq === 'rpm' ? v / 60 : v; }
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

/** a compact number for parameter boxes: up to `sig` significant digits, exponent for large/small */
export function fmtNum(v, sig = 5) {
  if (v === null || v === undefined || Number.isNaN(v)) return '';
  if (typeof v !== 'number') return String(v);
  if (v === 0) return '0';
  const a = Math.abs(v);
  if (a >= 1e6 || a < 1e-3) return fmtExp(Number(v.toPrecision(sig)), Math.max(0, sig - 1)).replace(/\.?0+e/, 'e');
  return String(Number(v.toPrecision(sig)));
}

export function fmtPct(frac, digits = 2) {
  if (frac === null || frac === undefined || !Number.isFinite(frac)) return '—';
  const p = frac * 100;
  return (p >= 0 ? '+' : '') + p.toFixed(digits) + ' %';
}

export function fmtKN(newton, digits = 1) {
  if (!Number.isFinite(newton)) return '—';
  return (newton / 1000).toFixed(digits);
}

/** short description pieces from an API field description: "γ, installation angle of the deck [deg]" */
export function parseDescription(desc) {
  const m = /^([^,]+),\s*(.*?)\s*(?:\[([^\]]*)\])?$/.exec(desc || '');
  if (!m) return { symbol: '', text: desc || '', unit: '' };
  return { symbol: m[1].trim(), text: m[2].trim(), unit: (m[3] || '').trim() };
}
