// Headline figures, the per-DOF table, natural frequencies and the case A / B difference table.

import { esc } from '../lib/dom.js';
import { harmonics } from '../lib/schema.js';
import { matchModes } from './verdicts-ab.js';
import { DOFS, DOF_LABEL, fmtKN, fmtNum, fmtPct, kN, statKey as key } from '../lib/units.js';
const cell = (text, attrs = {}, cls = '') => {
  const a = Object.entries(attrs).map(([k, v]) => ` data-${k}="${esc(v)}"`).join('');
  return `<td${cls ? ` class="${cls}"` : ''}${a}>${esc(text)}</td>`;
};
const Q = ['amplitude', 'offset', 'max', 'min'];
const CASES = { without_impact: 'w/o', with_impact: 'with' };

/** a raw API value of a DOF statistic, converted for display (amplitude follows the 0-pk / p-p toggle) */
function shown(units, dof, q, raw) {
  return q === 'amplitude' ? units.ampl(dof, raw) : units.disp(dof, raw);
}

function dofRows(res, units) {
  const which = 'current';
  let html = '';
  for (const dof of DOFS) {
    html += `<tr data-dofrow="${dof}" data-which="${which}">`;
    html += `<th scope="row">${DOF_LABEL[dof]}</th>`;
    html += `<td class="u">${units.dispUnit(dof)}</td>`;
    for (const q of Q) {
      for (const c of Object.keys(CASES)) {
        const raw = res[c][dof][key(dof, q)];
        html += cell(units.fmtDisp(dof, shown(units, dof, q, raw)), { dof, case: c, q, raw, which }, c === 'with_impact' ? 'with' : '');
      }
      if (q === 'amplitude') {
        const ch = res.amplitude_change[dof];
        const cls2 = ch === null ? '' : Math.abs(ch) >= 0.5 ? 'chg big' : 'chg';
        html += cell(fmtPct(ch, 1), { dof, q: 'change', raw: ch === null ? '' : ch, which }, cls2);
      }
    }
    html += '</tr>';
  }
  return html;
}

/** a table rewritten only when its shape changes (`shape`); otherwise the texts and data-raw of its cells */
function patchOrWrite(root, kind, html) {
  const shape = `${kind}|${(html.match(/<tr[^>]*>/g) || []).join('')}`;
  if (root.dataset.shape === shape) {
    const fresh = document.createElement('template');
    fresh.innerHTML = html;
    const now = root.querySelectorAll('td');
    const next = fresh.content.querySelectorAll('td');
    if (now.length === next.length) {
      next.forEach((td, i) => {
        const old = now[i];
        if (old.textContent !== td.textContent) old.textContent = td.textContent;
        if (old.dataset.raw !== td.dataset.raw) old.dataset.raw = td.dataset.raw;
        if (old.className !== td.className) old.className = td.className;
      });
      return;
    }
  }
  root.dataset.shape = shape;
  root.innerHTML = html;
}

/** the per-DOF table of the solve on screen (case B when A is pinned: A sits in the comparison) */
export function renderHeadline(root, res, units) {
  const amp = `amplitude (${units.ampShort})`;
  let html = '<table class="grid headline" id="headline-table"><thead>';
  html += `<tr><th rowspan="2">DOF</th><th rowspan="2">unit</th><th colspan="3">${amp}</th><th colspan="2">offset (mean)</th><th colspan="2">max</th><th colspan="2">min</th></tr>`;
  html += '<tr><th>w/o</th><th class="with">with</th><th>change</th><th>w/o</th><th class="with">with</th><th>w/o</th><th class="with">with</th><th>w/o</th><th class="with">with</th></tr>';
  html += `</thead><tbody>${dofRows(res, units)}</tbody></table>`;
  html += `<div class="tnote">with = with material impact force; change = amp<sub>with</sub>/amp<sub>w/o</sub> − 1; amplitude = (max − min)/2${units.amp === 'pp' ? ' × 2 (peak-to-peak)' : ''}; offset = mean over one period.</div>`;
  patchOrWrite(root, `${units.len}-${units.amp}`, html);
}

function fig(label, value, unit, keyName, raw, title = '') {
  return `<div class="kf" data-key="${keyName}" data-raw="${esc(raw)}"${title ? ` title="${esc(title)}"` : ''}>` +
    `<span class="kl">${label}</span><span class="kv">${esc(value)}</span><span class="ku">${unit}</span></div>`;
}

export function renderKeyFigures(root, res, units) {
  const f = res.impact_force;
  const fop = res.operating_frequency_hz;
  let html = '';
  html += fig('n', fmtNum(res.params.speed_rpm), 'rpm', 'speed_rpm', res.params.speed_rpm, 'operating speed');
  html += fig('f', units.fmtFreq(fop), units.freqLabel, 'operating_frequency', fop, 'operating frequency');
  html += fig('P', fmtKN(res.excitation_force_N), 'kN', 'excitation_force_N', res.excitation_force_N, 'excitation force amplitude P = m0e·ω²');
  html += fig('B', units.fmtLen(units.lenOfM(res.B_m)), units.lenLabel, 'B_m', res.B_m, 'B = |S|, amplitude along the excitation line used by the impact model');
  html += fig('ψ', res.psi_rad.toFixed(4), 'rad', 'psi_rad', res.psi_rad, 'ψ = arg S');
  html += fig('max|Fx|/P', f.Fx_max_over_P.toFixed(3), '', 'Fx_max_over_P', f.Fx_max_over_P, 'peak impact force along the screen, relative to P');
  html += fig('max|Fy|/P', f.Fy_max_over_P.toFixed(3), '', 'Fy_max_over_P', f.Fy_max_over_P, 'peak impact force normal to the screen, relative to P');
  html += fig('Fx', `${fmtKN(f.Fx_min_N)} … ${fmtKN(f.Fx_max_N)}`, 'kN', 'Fx_range', f.Fx_max_N, `mean ${fmtKN(f.Fx_mean_N)} kN`);
  html += fig('Fy', `${fmtKN(f.Fy_min_N)} … ${fmtKN(f.Fy_max_N)}`, 'kN', 'Fy_range', f.Fy_max_N, `mean ${fmtKN(f.Fy_mean_N)} kN`);
  html += fig('M1', `${fmtKN(f.M1_min_N_m)} … ${fmtKN(f.M1_max_N_m)}`, 'kN·m', 'M1_range', f.M1_max_N_m, `mean ${fmtKN(f.M1_mean_N_m)} kN·m`);
  html += fig('flying', (f.mean_flying_fraction * 100).toFixed(1), '%', 'mean_flying_fraction', f.mean_flying_fraction, 'mean flying fraction of the arc');
  html += fig('feedback', `${res.impact_feedback.method}${res.impact_feedback.iterations ? ` (${res.impact_feedback.iterations} it.)` : ''}`, '', 'impact_feedback', res.impact_feedback.method);
  root.innerHTML = html;
}

export function renderModes(root, res, units, caseA, margin) {
  const fop = res.operating_frequency_hz;
  const matched = caseA && caseA.solve ? matchModes(caseA.solve.modes, res.modes) : [];
  let html = `<table class="grid modes" id="modes-table"><thead><tr><th>mode</th><th>f [${units.freqLabel}]</th>` +
    `${caseA && caseA.solve ? `<th>A [${units.freqLabel}]</th>` : ''}<th>f / f<sub>op</sub></th><th>ζ</th><th>dominant</th></tr></thead><tbody>`;
  res.modes.forEach((m, i) => {
    const ratio = m.frequency_hz / fop;
    let near = '';
    for (const k of harmonics()) if (Math.abs(m.frequency_hz / (k * fop) - 1) < margin) near = k === 1 ? 'near' : 'near-h';
    html += `<tr class="${near}"><th scope="row">${i + 1}</th>` +
      cell(units.fmtFreq(m.frequency_hz), { mode: i, raw: m.frequency_hz }) +
      (caseA && caseA.solve ? cell(units.fmtFreq(caseA.solve.modes[matched[i]].frequency_hz), { mode: i, which: 'A', raw: caseA.solve.modes[matched[i]].frequency_hz }, 'case-a') : '') +
      cell(ratio.toFixed(3), {}) + cell(m.damping_ratio.toFixed(4), {}) + cell(DOF_LABEL[m.dominant_dof] || m.dominant_dof, {}) + '</tr>';
  });
  html += `</tbody></table><div class="tnote">undamped natural frequencies; rows within ${fmtNum(margin * 100, 4)} % of the operating speed (or 2×, 3×) are highlighted.</div>`;
  patchOrWrite(root, `${units.freq}-${!!(caseA && caseA.solve)}-${margin}`, html);
}

export function renderWarnings(root, warnings) {
  if (!warnings || !warnings.length) { root.hidden = true; root.innerHTML = ''; return; }
  root.hidden = false;
  const html = warnings.map((w) => `<div class="warn-item"><span class="warn-ico">⚠</span>${esc(w)}</div>`).join('');
  if (root.innerHTML !== html) root.innerHTML = html;
}

/** case A / B in one table: amplitudes with and without impact per DOF, then f1…f5 and P; A, B and Δ columns */
export function renderDiff(root, a, b, units) {
  const amp = (r, c, dof) => units.ampl(dof, r[c][dof][key(dof, 'amplitude')]);
  const rel = (va, vb) => (va !== 0 && Number.isFinite(va) ? fmtPct((vb - va) / Math.abs(va), 1) : '');
  const triple = (va, vb, f, attrs, cls = '') => cell(f(va), { ...attrs, which: 'A', raw: va }, `${cls} case-a`) + cell(f(vb), { ...attrs, which: 'B', raw: vb }, cls) +
    cell(rel(va, vb), { ...attrs, which: 'delta', raw: vb - va }, `${cls} dcol`);
  let html = '<table class="grid diff" id="diff-table"><thead>' +
    `<tr><th rowspan="2"></th><th rowspan="2">unit</th><th colspan="3" class="with">amplitude with impact (${units.ampShort})</th><th colspan="3">without (${units.ampShort})</th></tr>` +
    '<tr><th class="with">A</th><th class="with">B</th><th class="with">Δ</th><th>A</th><th>B</th><th>Δ</th></tr></thead><tbody>';
  for (const dof of DOFS) {
    const fd = (v) => units.fmtDisp(dof, v);
    html += `<tr><th scope="row">${DOF_LABEL[dof]}</th><td class="u">${units.dispUnit(dof)}</td>` +
      triple(amp(a, 'with_impact', dof), amp(b, 'with_impact', dof), fd, { dof, q: 'amplitude_with' }, 'with') +
      triple(amp(a, 'without_impact', dof), amp(b, 'without_impact', dof), fd, { dof, q: 'amplitude_without' }) + '</tr>';
  }
  const fq = (v) => v.toFixed(units.freq === 'rpm' ? 1 : 3);
  const match = matchModes(a.modes, b.modes); // B's mode i is A's mode match[i] (by shape)
  const rows = b.natural_frequencies_hz.map((fb, i) => [`f${i + 1} (${DOF_LABEL[b.modes[i].dominant_dof] || b.modes[i].dominant_dof}${match[i] !== i ? `; A: f${match[i] + 1}` : ''})`,
    units.freqLabel, units.freq_(a.natural_frequencies_hz[match[i]]), units.freq_(fb), fq, `f${i + 1}`]);
  rows.push(['P', 'kN', kN(a.excitation_force_N), kN(b.excitation_force_N), (v) => v.toFixed(1), 'P']);
  for (const [label, unit, va, vb, f, q] of rows) {
    html += `<tr class="glob"><th scope="row">${label}</th><td class="u">${unit}</td>${triple(va, vb, f, { q })}<td colspan="3"></td></tr>`;
  }
  root.innerHTML = `${html}</tbody></table>`;
}
