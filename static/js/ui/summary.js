// The summary above the tabs: the verdict row, warnings, key figures, the headline table, natural frequencies and the
// case A / B comparison, redrawn with every solve.

import { $, esc } from '../lib/dom.js';
import { S, units } from '../lib/store.js';
import { app } from '../lib/app.js';
import { mergeWarnings } from './checks.js';
import { renderKpis } from './kpis.js';
import { renderTargets } from './targets.js';
import { renderDiff, renderHeadline, renderKeyFigures, renderModes, renderWarnings } from './tables.js';
import { inputChange, verdictTable } from './verdicts-ab.js';

/** " · springs: 12 → 8 springs" when the rubber-spring designer's count differs between A and B */
function springsChange() {
  const a = S.caseA.springs, b = S.state.view.springs;
  if (!a || !b || a.count === b.count) return '';
  return ` · <span class="chg" data-springs-change="1">${a.count} → ${b.count} springs</span>`;
}

export function renderCompare() {
  const on = !!(S.caseA && S.caseA.solve && S.res);
  $('#compare-panel').hidden = !on;
  $('.modes-card').hidden = on; // the comparison takes its place, A's frequencies in it
  $('#compare-bar').hidden = !S.caseA;
  $('#clear-a').hidden = !S.caseA;
  $('#pin-a').textContent = S.caseA ? 'Re-pin A' : 'Pin as A';
  if (!S.caseA) return;
  const changed = Object.keys(S.state.params).filter((k) => S.caseA.params[k] !== S.state.params[k]);
  $('#compare-bar').innerHTML = `<span class="case-tag case-A">A</span> pinned: preset <b>${esc(S.caseA.preset)}</b>` +
    `${changed.length ? ` · <span class="case-tag case-B">B</span> (current) differs in ${changed.length} input${changed.length > 1 ? 's' : ''}: ${changed.map((k) => `<code title="${esc(k)}">${esc(k)}</code> <span class="chg">${esc(inputChange(k, S.caseA.params[k], S.state.params[k]))}</span>`).join(', ')}` : ' · B = A (change inputs to compare)'}${springsChange()}` +
    ' · A is drawn grey dotted in every plot, B in colour';
  if (on) { $('#verdict-ab').innerHTML = verdictTable(S.caseA.solve, S.res, units()); renderDiff($('#diff'), S.caseA.solve, S.res, units()); }
}

export function renderSummary() {
  const res = S.res;
  if (!res) return;
  const u = units();
  renderKpis(() => app.retarget());
  renderTargets($('#targets-panel'), () => app.retarget());
  renderWarnings($('#warnings'), mergeWarnings(res.warnings, res.design_checks && res.design_checks.warnings));
  renderKeyFigures($('#key-figures'), res, u);
  renderHeadline($('#headline'), res, u);
  renderModes($('#modes'), res, u, S.caseA, res.design_checks ? res.design_checks.limits.resonance_margin : S.state.view.checks.resonance_margin);
  renderCompare();
}
