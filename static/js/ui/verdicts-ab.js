// Case A vs B, decisions first: the six verdicts side by side (value, status, band, what changed) and
// the modes of B matched to A's by shape (MAC), so a mode whose frequency order swaps stays itself.

import { esc } from '../lib/dom.js';
import { field, kpis } from '../lib/schema.js';
import { fmtNum, toPercent } from '../lib/units.js';

/** the modal assurance criterion |φa·φb|² / ((φa·φa)(φb·φb)) of two mode shapes */
export function mac(a, b) {
  const dot = (x, y) => x.reduce((s, v, i) => s + v * y[i], 0);
  const den = dot(a, a) * dot(b, b);
  return den > 0 ? dot(a, b) ** 2 / den : 0;
}

/** for each mode of B, the index of A's mode of the most similar shape (by index when shapes are missing) */
export function matchModes(modesA, modesB) {
  return modesB.map((mb, i) => {
    if (!mb.shape || !modesA.every((m) => m.shape)) return i;
    let best = i, score = -1;
    modesA.forEach((ma, j) => { const s = mac(ma.shape, mb.shape); if (s > score) { score = s; best = j; } });
    return best;
  });
}

const shownValue = (k, v, u) => (k.unit === 'mm' ? u.lenFactor * v : k.unit === '-' && k.name !== 'machine_index' ? toPercent(v) : v);
const shownUnit = (k, u) => (k.unit === 'mm' ? u.lenLabel : k.unit === '-' ? (k.name === 'machine_index' ? '' : '%') : k.unit);
const bandText = (b, f) => (b[0] === null ? `≤ ${fmtNum(f(b[1]), 3)}` : b[1] === null ? `≥ ${fmtNum(f(b[0]), 3)}` : `${fmtNum(f(b[0]), 3)}–${fmtNum(f(b[1]), 3)}`);

/** the six verdicts of A and B (data-verdict-kpi, data-which, data-verdict: not the verdict row's data-kpi/data-status) */
export function verdictTable(a, b, u) {
  const ka = (a.design_checks || {}).kpis || {}, kb = (b.design_checks || {}).kpis || {};
  let html = '<table class="grid verdict-diff" id="verdict-diff"><thead><tr><th>verdict</th><th>A</th><th>B</th><th>band (pass)</th><th>A → B</th></tr></thead><tbody>';
  for (const k of kpis()) {
    const va = ka[k.name], vb = kb[k.name];
    if (!va || !vb) continue;
    const f = (v) => shownValue(k, v, u);
    const td = (v, which) => `<td class="v-${v.status}" data-verdict-kpi="${k.name}" data-which="${which}" data-verdict="${v.status}" data-raw="${v.value}">`
      + `${esc(fmtNum(f(v.value), 4))} <span class="v-mark">${v.status}</span></td>`;
    const change = va.status === vb.status ? (Math.abs(vb.value - va.value) <= 1e-9 * Math.abs(va.value) ? '=' : `${va.status}, ${fmtNum(f(vb.value) - f(va.value), 3)}`)
      : `${va.status} → ${vb.status}`;
    html += `<tr class="${va.status !== vb.status ? 'turned' : ''}"><th scope="row">${esc(k.label)}${shownUnit(k, u) ? ` [${esc(shownUnit(k, u))}]` : ''}</th>`
      + `${td(va, 'A')}${td(vb, 'B')}<td class="lim">${esc(bandText(vb.pass, f))}</td><td class="chg">${esc(change)}</td></tr>`;
  }
  return `${html}</tbody></table>`;
}

/** "k2x 3.51e6 → 2.1e6 N/m" of an input that differs between A and B */
export function inputChange(name, va, vb) {
  const f = field(name);
  if (!f) return `${name} ${va} → ${vb}`;
  return `${f.symbol} ${fmtNum(va)} → ${fmtNum(vb)}${f.unit && f.unit !== '-' ? ` ${f.unit}` : ''}`;
}
