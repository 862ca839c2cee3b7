// Campbell tab: the modes of the solve against speed, the 1×, 2×, 3× speed lines, their crossings
// (n = 60·f_n/k) in a table with the distance from the operating speed, the margin band of the checks.

import { $, esc } from '../lib/dom.js';
import { S, units, view } from '../lib/store.js';
import { col, tableButton } from '../lib/export.js';
import { DOF_LABEL, fmtNum, fmtPct, toPercent } from '../lib/units.js';
import { crossings, plotCampbell } from '../plots/campbell.js';

/** the crossings up to twice the operating speed, the nearest first */
const nearest = (res) => crossings(res.modes, res.params.speed_rpm, 2 * res.params.speed_rpm).sort((a, b) => Math.abs(a.distance) - Math.abs(b.distance));

/** the crossings table as exported, in the units shown */
function tables() {
  if (!S.res) return 'no result yet: the crossings come with the first solve of valid inputs';
  const u = units();
  return [{ title: 'Campbell crossings: n = 60·f_n/k, the nearest to the operating speed first',
    columns: [col('mode'), col('dominant DOF'), col('natural frequency f_n', u.freqLabel), col('harmonic k'), col('crossing n', 'rpm'), col('from the operating speed', '%')],
    rows: nearest(S.res).map((c) => [c.mode, c.dof, u.freq_(c.hz), c.k, c.rpm, toPercent(c.distance)]) }];
}

function table(res, margin, u) {
  const rows = nearest(res);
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
  init() { tableButton($('#campbell-csv-table'), 'flipflow-campbell-crossings', tables); },
  onSolved() { return true; },
  draw() {
    if (!S.res) return null;
    const u = units();
    const margin = S.res.design_checks ? S.res.design_checks.limits.resonance_margin : view().checks.resonance_margin;
    $('#campbell-crossings').innerHTML = table(S.res, margin, u);
    return plotCampbell($('#plot-campbell'), S.res, u, margin);
  },
};
