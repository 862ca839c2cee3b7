// Campbell tab: the modes of the solve against speed, the 1×, 2×, 3× speed lines, their crossings
// (n = 60·f_n/k) in a table with the distance from the operating speed, the margin band of the checks.
// The crossings are the server's (POST /api/solve design_checks.campbell), computed once in the core.

import { $, esc } from '../lib/dom.js';
import { S, units } from '../lib/store.js';
import { DOF_LABEL, fmtNum, fmtPct } from '../lib/units.js';
import { plotCampbell } from '../plots/campbell.js';

function table(campbell, u) {
  const rows = [...campbell.crossings].sort((a, b) => Math.abs(a.relative_distance) - Math.abs(b.relative_distance));
  let html = `<table class="grid campbell" id="campbell-table"><thead><tr><th>mode</th><th>dominant</th><th>f<sub>n</sub> [${u.freqLabel}]</th><th>k</th>` +
    '<th>crossing n = 60·f<sub>n</sub>/k [rpm]</th><th>from the operating speed</th></tr></thead><tbody>';
  for (const c of rows) {
    html += `<tr class="${c.flagged ? 'flagged' : ''}" data-mode="${c.mode}" data-k="${c.harmonic}"><th scope="row">${c.mode}</th><td>${esc(DOF_LABEL[c.dominant_dof] || c.dominant_dof)}</td>` +
      `<td>${u.fmtFreq(c.natural_frequency_hz)}</td><td>${c.harmonic}×</td><td data-q="rpm" data-raw="${c.speed_rpm}">${fmtNum(c.speed_rpm, 5)}</td>` +
      `<td data-q="distance" data-raw="${c.relative_distance}">${fmtPct(c.relative_distance, 1)}${c.flagged ? ' <span class="chk-badge bad">within the margin</span>' : ''}</td></tr>`;
  }
  return `${html}</tbody></table>`;
}

export default {
  id: 'campbell',
  init() {},
  onSolved() { return true; },
  draw() {
    const campbell = S.res && S.res.design_checks ? S.res.design_checks.campbell : null;
    if (!campbell) return null;
    const u = units();
    $('#campbell-crossings').innerHTML = table(campbell, u);
    return plotCampbell($('#plot-campbell'), campbell, u);
  },
};
