// Campbell tab: the modes of the solve against speed, the 1×, 2×, 3× speed lines, their crossings
// (n = 60·f_n/k; in Hz the shaft's n/60 = f_n/k, the axis's unit) in a table with the distance from the operating speed, the margin band of the checks.
// The crossings are the server's (POST /api/solve design_checks.campbell), computed once in the core.

import { $, esc } from '../lib/dom.js';
import { S, units } from '../lib/store.js';
import { col, tableButton } from '../lib/export.js';
import { DOF_LABEL, fmtPct, toPercent } from '../lib/units.js';
import { plotCampbell } from '../plots/campbell.js';

const served = () => (S.res && S.res.design_checks ? S.res.design_checks.campbell : null);

/** the served crossings, the nearest to the operating speed first */
const nearest = (campbell) => [...campbell.crossings].sort((a, b) => Math.abs(a.relative_distance) - Math.abs(b.relative_distance));

/** the crossings table as exported, in the units shown */
function tables() {
  const campbell = served();
  if (!campbell) return 'no result yet: the crossings come with the first solve of valid inputs';
  const u = units();
  return [{ title: 'Campbell crossings: n = 60·f_n/k, the nearest to the operating speed first',
    columns: [col('mode'), col('dominant DOF'), col('natural frequency f_n', u.freqLabel), col('harmonic k'), col(u.freq === 'rpm' ? 'crossing n' : 'crossing n/60', u.freqLabel), col('from the operating speed', '%')],
    rows: nearest(campbell).map((c) => [c.mode, c.dominant_dof, u.freq_(c.natural_frequency_hz), c.harmonic, u.freq_(c.speed_hz), toPercent(c.relative_distance)]) }];
}

/** the crossing speed's column head in the unit shown: n = 60·f_n/k [rpm], or the shaft's n/60 = f_n/k [Hz] */
const crossingHead = (u) => (u.freq === 'rpm' ? 'n = 60·f<sub>n</sub>/k' : 'n/60 = f<sub>n</sub>/k');

function table(campbell, u) {
  const rows = nearest(campbell);
  let html = `<table class="grid campbell" id="campbell-table"><thead><tr><th>mode</th><th title="dominant degree of freedom">DOF</th><th>f<sub>n</sub> [${u.freqLabel}]</th><th>k</th>` +
    `<th>crossing <span class="nowrap">${crossingHead(u)}</span> [${u.freqLabel}]</th><th title="distance of the crossing from the operating speed n">from n</th></tr></thead><tbody>`;
  for (const c of rows) {
    html += `<tr class="${c.flagged ? 'flagged' : ''}" data-mode="${c.mode}" data-k="${c.harmonic}"><th scope="row">${c.mode}</th><td>${esc(DOF_LABEL[c.dominant_dof] || c.dominant_dof)}</td>` +
      `<td>${u.fmtFreq(c.natural_frequency_hz)}</td><td>${c.harmonic}×</td><td data-q="rpm" data-raw="${c.speed_rpm}" data-unit="${u.freqLabel}">${u.fmtFreq(c.speed_hz)}</td>` +
      `<td data-q="distance" data-raw="${c.relative_distance}">${fmtPct(c.relative_distance, 1)}${c.flagged ? '<br><span class="chk-badge bad" title="inside the resonance margin of the design checks">in margin</span>' : ''}</td></tr>`;
  }
  return `${html}</tbody></table>`;
}

export default {
  id: 'campbell',
  init() { tableButton($('#campbell-csv-table'), 'flipflow-campbell-crossings', tables); },
  onSolved() { return true; },
  draw() {
    const campbell = served();
    if (!campbell) return null;
    const u = units();
    $('#campbell-crossings').innerHTML = table(campbell, u);
    return plotCampbell($('#plot-campbell'), campbell, u);
  },
};
