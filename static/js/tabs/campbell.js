// Campbell tab: the modes of the solve against speed, the 1×, 2×, 3× speed lines, their crossings
// (n = 60·f_n/k) in a table with the distance from the operating speed, the margin band of the checks.

import { $, esc } from '../lib/dom.js';
import { S, units, view } from '../lib/store.js';
import { DOF_LABEL, fmtNum, fmtPct } from '../lib/units.js';
import { crossings, plotCampbell } from '../plots/campbell.js';

function table(res, margin, u) {
  const opRpm = res.params.speed_rpm;
  const rows = crossings(res.modes, opRpm, 2 * opRpm).sort((a, b) => Math.abs(a.distance) - Math.abs(b.distance));
  let html = `<table class="grid campbell" id="campbell-table"><thead><tr><th>mode</th><th>dominant</th><th>f<sub>n</sub> [${u.freqLabel}]</th><th>k</th>` +
    '<th>crossing n = 60·f<sub>n</sub>/k [rpm]</th><th>from the operating speed</th></tr></thead><tbody>';
  for (const c of rows) {
    const near = Math.abs(c.distance) < margin;
    html += `<tr class="${near ? 'flagged' : ''}" data-mode="${c.mode}" data-k="${c.k}"><th scope="row">${c.mode}</th><td>${esc(DOF_LABEL[c.dof] || c.dof)}</td>` +
      `<td>${u.fmtFreq(c.hz)}</td><td>${c.k}×</td><td data-q="rpm" data-raw="${c.rpm}">${fmtNum(c.rpm, 5)}</td>` +
      `<td data-q="distance" data-raw="${c.distance}">${fmtPct(c.distance, 1)}${near ? ' <span class="chk-badge bad">within the margin</span>' : ''}</td></tr>`;
  }
  return `${html}</tbody></table>`;
}

export default {
  id: 'campbell',
  init() {},
  onSolved() { return true; },
  draw() {
    if (!S.res) return null;
    const u = units();
    const margin = S.res.design_checks ? S.res.design_checks.limits.resonance_margin : view().checks.resonance_margin;
    $('#campbell-crossings').innerHTML = table(S.res, margin, u);
    return plotCampbell($('#plot-campbell'), S.res, u, margin);
  },
};
