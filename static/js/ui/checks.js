// Tables of the design tools beyond the paper: resonance margins and indicators (design_checks of
// /api/solve), the operating-window summary, run-up peaks and the rubber-spring designer.
// Every number cell keeps the raw API value in data-raw (SI-ish API units), the text follows the unit toggles.

import { esc } from '../lib/dom.js';
import { col } from '../lib/export.js';
import { reqDefault } from '../lib/schema.js';
import { DOFS, DOF_LABEL, fmtKN, fmtNum, fmtPct, kN, mToMm, rpmToHz, toPercent } from '../lib/units.js';
import { bandLabel } from './targets.js';
const attrs = (a) => Object.entries(a).map(([k, v]) => ` data-${k}="${esc(v)}"`).join('');
const td = (text, a = {}, cls = '') => `<td${cls ? ` class="${cls}"` : ''}${attrs(a)}>${esc(text)}</td>`;
const HARM = { 1: '1×', 2: '2×', 3: '3×' };

/** design_checks.warnings not already said by the solve warnings (those add ": resonance risk" to the same text) */
export function mergeWarnings(solveWarnings, checkWarnings) {
  const out = [...(solveWarnings || [])];
  for (const w of checkWarnings || []) if (!out.some((s) => s === w || s.startsWith(w))) out.push(w);
  return out;
}

/** every mode against 1×, 2×, 3× the operating speed; flagged rows highlighted */
export function renderResonance(root, dc, units) {
  const m = dc.limits.resonance_margin;
  const pct = `±${fmtNum(toPercent(m), 4)} %`;
  let html = '<table class="grid resonance" id="resonance-table"><thead><tr><th>mode</th><th>dominant</th>' +
    `<th>f<sub>n</sub> [${units.freqLabel}]</th><th>vs</th><th>k·n [${units.freqLabel}]</th><th>(f<sub>n</sub> − k·n)/(k·n)</th><th>status</th></tr></thead><tbody>`;
  for (const r of dc.resonance_margins) {
    const first = r.harmonic === 1;
    html += `<tr class="${r.flagged ? 'flagged' : ''}${first ? ' first' : ''}" data-mode="${r.mode}" data-harmonic="${r.harmonic}" data-flagged="${r.flagged}">` +
      (first ? `<th scope="row">${r.mode}</th>` : '<th scope="row"></th>') +
      `<td class="dom">${first ? esc(DOF_LABEL[r.dominant_dof] || r.dominant_dof) : ''}</td>` +
      td(first ? units.fmtFreq(r.natural_frequency_hz) : '', { q: 'fn', raw: r.natural_frequency_hz }) +
      `<td class="dom">${HARM[r.harmonic] || `${r.harmonic}×`}</td>` +
      td(units.fmtFreq(r.excitation_frequency_hz), { q: 'excitation', raw: r.excitation_frequency_hz }) +
      td(fmtPct(r.relative_distance, 1), { q: 'distance', raw: r.relative_distance }, r.flagged ? 'hot' : '') +
      `<td class="st">${r.flagged ? `<span class="chk-badge bad">within ${pct}</span>` : '<span class="chk-badge clear">clear</span>'}</td></tr>`;
  }
  html += '</tbody></table>';
  html += `<div class="tnote">undamped natural frequencies f<sub>n</sub> against the operating speed n and its 2nd and 3rd harmonic (the impact force is not sinusoidal); flagged when |distance| &lt; ${pct}.</div>`;
  root.innerHTML = html;
}

const STATUS_BADGE = { pass: 'ok', warn: 'warn', fail: 'bad' };

/** an indicator row's allowed band (pass, and warn where wider) in the row's shown unit and its status under the
 * design targets (design_checks.judged: the verdict card's status); [limit text, status HTML, status] */
function judgedCells(dc, key, scale = (v) => v) {
  const j = dc.judged && dc.judged[key];
  if (!j || !j.target) return ['no target', '', ''];
  const s = (b) => b.map((v) => (v === null ? null : scale(v)));
  const same = JSON.stringify(j.pass) === JSON.stringify(j.warn);
  const text = `${bandLabel(s(j.pass))}${same ? '' : ` (warn ${bandLabel(s(j.warn))})`}`;
  return [text, `<span class="chk-badge ${STATUS_BADGE[j.status]}" data-judged="${j.status}">${j.status}</span>`, j.status];
}

/** machine index, panel acceleration, relative stroke, rubber strains, transmitted force, isolation ratio
 * (total and per side: rocking shows per side, the sides' forces partly cancel in the total); P the excitation force [N];
 * every row with its allowed band and status under the design targets */
export function renderIndicators(root, dc, units, P) {
  const mi = dc.machine_index, rs = dc.relative_stroke, ss = dc.spring_strain, tf = dc.transmitted_force, lim = dc.limits;
  const L = units.lenLabel;
  const len = (mm) => units.fmtLen(units.len_(mm));
  const mm = (v) => units.len_(v);
  const row = (key, label, value, unit, raw, scale = (v) => v, title = '') => {
    const [limit, status, word] = judgedCells(dc, key, scale);
    return `<tr data-key="${key}"${word ? ` data-judged="${word}"` : ''}${title ? ` title="${esc(title)}"` : ''}><th scope="row">${label}</th>` +
      td(value, { key, raw }) + `<td class="u">${unit}</td><td class="lim">${esc(limit)}</td><td class="st">${status}</td></tr>`;
  };
  let html = '<table class="grid indicators" id="indicators-table"><thead><tr><th>indicator</th><th>value</th><th>unit</th><th>allowed</th><th>status</th></tr></thead><tbody>';
  const margin = dc.kpis ? dc.kpis.resonance_margin.value : null;
  html += row('machine_index', 'machine index K = A·ω²/g', mi.K.toFixed(3), '–', mi.K, undefined, 'throw number of the main frame along the excitation line');
  html += row('amplitude', 'A, main frame along the excitation line (0-pk)', len(mi.amplitude_mm), L, mi.amplitude_mm, mm,
    'amplitude of x1·cos β + y1·sin β, with impact; allowed: the main-frame stroke band halved');
  html += row('panel_accel_g', 'panel acceleration T/g', fmtNum(mi.panel_accel_g, 4), 'g', mi.panel_accel_g);
  html += row('x2_pp', 'relative stroke x₂ (p-p)', len(rs.x2_pp_mm), L, rs.x2_pp_mm, mm, 'floating frame relative to the main frame, peak-to-peak');
  html += row('y2_pp', 'relative stroke y₂ (p-p)', len(rs.y2_pp_mm), L, rs.y2_pp_mm);
  html += row('floating_accel', 'floating-frame acceleration, peak (relative)', fmtNum(dc.floating_accel_g, 4), 'g', dc.floating_accel_g);
  html += row('shear', 'rubber shear strain x₂/h', ss.shear.toFixed(3), '–', ss.shear, undefined, `x2 amplitude / h, h = ${fmtNum(mToMm(lim.rubber_height_m))} mm`);
  html += row('compression', 'rubber compression strain y₂/h', ss.compression.toFixed(3), '–', ss.compression, undefined,
    `y2 amplitude / h, h = ${fmtNum(mToMm(lim.rubber_height_m))} mm`);
  html += row('isolation_ratio', 'isolation ratio max|F<sub>tr</sub> − mean|/P', tf.isolation_ratio.toFixed(4), '–', tf.isolation_ratio, undefined,
    'dynamic force of the isolation springs on the foundation (both sides together) relative to the excitation force');
  html += row('foundation_force', 'foundation force, larger side, vertical (0-pk)', fmtKN(tf.foundation_force_N, 2), 'kN', tf.foundation_force_N, undefined,
    "dynamic vertical force amplitude of the larger side's isolation springs on the foundation");
  html += row('foundation_force_ratio', 'foundation force / (P/2)', tf.foundation_force_ratio.toFixed(4), '–', tf.foundation_force_ratio, undefined,
    "the larger side's vertical force amplitude relative to its share P/2 of the excitation force");
  if (margin !== null) html += row('resonance_margin', 'nearest resonance margin', fmtNum(margin, 4), '–', margin, undefined,
    'the smallest |f_n − k·n|/(k·n) over the modes and k = 1, 2, 3 (the table above)');
  html += '</tbody></table>';
  html += '<table class="grid transmitted" id="transmitted-table"><thead><tr><th rowspan="2">side</th><th colspan="2">horizontal [kN]</th><th colspan="3">vertical</th>' +
    '<th rowspan="2" title="max |F_side − mean| / (P/2), horizontal and vertical together">isolation ratio<br>|F − mean|/(P/2)</th></tr>' +
    '<tr><th>amplitude</th><th>mean</th><th>amplitude [kN]</th><th>mean [kN]</th><th>amplitude/(P/2)</th></tr></thead><tbody>';
  for (const s of tf.sides) {
    const a = { side: s.side };
    html += `<tr data-side="${esc(s.side)}"><th scope="row">${esc(s.side)}${s.side === 'feed' ? ' (+l₂)' : s.side === 'discharge' ? ' (−l₂)' : ''}</th>` +
      ['horizontal_amplitude_N', 'horizontal_mean_N', 'vertical_amplitude_N', 'vertical_mean_N'].map((k) => td(fmtKN(s[k], 2), { ...a, q: k, raw: s[k] })).join('') +
      td((s.vertical_amplitude_N / (P / 2)).toFixed(4), { ...a, q: 'vertical_ratio', raw: s.vertical_amplitude_N / (P / 2) }) +
      td(s.isolation_ratio.toFixed(4), { ...a, q: 'isolation_ratio', raw: s.isolation_ratio }) + '</tr>';
  }
  html += `<tr data-total="1"><th scope="row">total (both sides)</th><td colspan="5" class="muted">|F − mean|/P of the sum</td>${td(tf.isolation_ratio.toFixed(4), { q: 'total_isolation_ratio', raw: tf.isolation_ratio })}</tr>`;
  html += '</tbody></table>';
  html += `<div class="tnote">transmitted force = force of the isolation springs (k₁, c₁) on the foundation per side, screen axes, with impact; amplitude 0-peak, mean over one period; P = ${fmtKN(P, 2)} kN, P/2 each side's share. The sides' forces partly cancel in the total when the screen rocks (φ): the per-side ratios show what each foundation side carries. Strains use h = ${fmtNum(mToMm(lim.rubber_height_m))} mm.</div>`;
  root.innerHTML = html;
}

/** one-line verdict above the tables */
export function checksSummary(dc) {
  const n = dc.resonance_margins.filter((r) => r.flagged).length;
  const ss = dc.spring_strain;
  const parts = [];
  parts.push(n ? `<span class="chk-badge bad">${n} resonance${n > 1 ? 's' : ''} within ±${fmtNum(toPercent(dc.limits.resonance_margin), 4)} %</span>`
    : '<span class="chk-badge ok">no resonance within the margin</span>');
  parts.push(ss.shear_ok ? '<span class="chk-badge ok">shear strain ok</span>' : '<span class="chk-badge bad">shear strain exceeded</span>');
  parts.push(ss.compression_ok ? '<span class="chk-badge ok">compression strain ok</span>' : '<span class="chk-badge bad">compression strain exceeded</span>');
  parts.push(`<span class="muted">K = ${dc.machine_index.K.toFixed(2)}</span>`);
  return parts.join(' ');
}

/** the design-check tables as exported: the units and texts shown ([{title, columns, rows}] for tablesCSV) */
export function checksTables(dc, units, P) {
  const F = units.freqLabel, L = units.lenLabel, len = (mm) => units.len_(mm);
  const mi = dc.machine_index, rs = dc.relative_stroke, ss = dc.spring_strain, tf = dc.transmitted_force, lim = dc.limits;
  const judged = (key, scale) => judgedCells(dc, key, scale);
  const r = (label, key, value, unit, scale) => { const [limit, , word] = judged(key, scale); return [label, value, unit, limit, word]; };
  const resonance = { title: 'resonance margins: every mode vs 1×, 2×, 3× the operating speed',
    columns: [col('mode'), col('dominant DOF'), col('natural frequency f_n', F), col('harmonic k'), col('k·n', F), col('(f_n − k·n)/(k·n)', '%'), col('flagged')],
    rows: dc.resonance_margins.map((r) => [r.mode, r.dominant_dof, units.freq_(r.natural_frequency_hz), r.harmonic, units.freq_(r.excitation_frequency_hz),
      toPercent(r.relative_distance), r.flagged]) };
  const indicators = { title: 'indicators (steady state with impact)', columns: [col('indicator'), col('value'), col('unit'), col('allowed'), col('status')],
    rows: [r('machine index K = A·ω²/g', 'machine_index', mi.K, '–'), r('A, main frame along the excitation line (0-pk)', 'amplitude', len(mi.amplitude_mm), L, len),
      r('panel acceleration T/g', 'panel_accel_g', mi.panel_accel_g, 'g'), r('relative stroke x2 (p-p)', 'x2_pp', len(rs.x2_pp_mm), L, len),
      r('relative stroke y2 (p-p)', 'y2_pp', len(rs.y2_pp_mm), L), r('floating-frame acceleration, peak (relative)', 'floating_accel', dc.floating_accel_g, 'g'),
      r('rubber shear strain x2/h', 'shear', ss.shear, '–'), r('rubber compression strain y2/h', 'compression', ss.compression, '–'),
      r('isolation ratio max|F_tr − mean|/P', 'isolation_ratio', tf.isolation_ratio, '–'),
      r('foundation force, larger side, vertical (0-pk)', 'foundation_force', kN(tf.foundation_force_N), 'kN'),
      r('foundation force / (P/2)', 'foundation_force_ratio', tf.foundation_force_ratio, '–'),
      ...(dc.kpis ? [r('nearest resonance margin', 'resonance_margin', dc.kpis.resonance_margin.value, '–')] : [])] };
  const sides = { title: 'transmitted force per side (0-pk amplitude, mean over one period)',
    columns: [col('side'), col('horizontal amplitude', 'kN'), col('horizontal mean', 'kN'), col('vertical amplitude', 'kN'), col('vertical mean', 'kN'),
      col('vertical amplitude/(P/2)'), col('isolation ratio |F − mean|/(P/2)')],
    rows: [...tf.sides.map((s) => [s.side, kN(s.horizontal_amplitude_N), kN(s.horizontal_mean_N), kN(s.vertical_amplitude_N), kN(s.vertical_mean_N),
      s.vertical_amplitude_N / (P / 2), s.isolation_ratio]), ['total (both sides), |F − mean|/P', '', '', '', '', '', tf.isolation_ratio]] };
  const limits = { title: 'limits', columns: [col('limit'), col('value'), col('unit')],
    rows: [['resonance margin ±', toPercent(lim.resonance_margin), '%'], ['rubber height h', mToMm(lim.rubber_height_m), 'mm'],
      ['allowed shear strain', lim.allowed_shear_strain, '–'], ['allowed compression strain', lim.allowed_compression_strain, '–']] };
  return [resonance, indicators, sides, limits];
}

/** contiguous runs of true in flags: [[i0, i1], ...] (inclusive) */
export function runsOf(flags) {
  const out = [];
  let start = null;
  flags.forEach((f, i) => {
    if (f && start === null) start = i;
    if (!f && start !== null) { out.push([start, i - 1]); start = null; }
  });
  if (start !== null) out.push([start, flags.length - 1]);
  return out;
}

/** operating-window verdict: recommended speed and the admissible ranges */
export function windowSummary(win, units) {
  if (!win) return '';
  const runs = runsOf(win.inside);
  const range = ([a, b]) => (a === b ? units.fmtFreq(win.f_hz[a]) : `${units.fmtFreq(win.f_hz[a])} – ${units.fmtFreq(win.f_hz[b])}`);
  if (win.recommended_hz === null) return '<span class="chk-badge bad">no admissible speed in the scanned range</span> <span class="muted">widen the amplitude band, the speed range or lower the resonance margin</span>';
  const rpm = `${fmtNum(win.recommended_rpm, 6)} rpm`;
  const rec = units.freq === 'rpm' ? rpm : `${units.fmtFreq(win.recommended_hz)} Hz <span class="muted">(${rpm})</span>`;
  return `<span class="rec" id="window-recommended" data-raw-rpm="${win.recommended_rpm}" data-raw-hz="${win.recommended_hz}">recommended: <b>${rec}</b></span>` +
    `<span class="muted">admissible ${units.freqLabel}: ${runs.map(range).join(', ')}</span>`;
}

/** the window's scan as exported: speeds and amplitudes in the units shown */
export function windowTables(win, units) {
  const A = `${units.lenLabel} ${units.ampShort}`;
  const rec = win.recommended_hz === null ? 'none' : `${fmtNum(units.freq_(win.recommended_hz), 6)} ${units.freqLabel}`;
  return [{ title: `operating window: recommended speed ${rec}`,
    columns: [col(units.freqSym === 'n' ? 'speed n' : 'frequency f', units.freqLabel), col('main frame amplitude along the excitation line', A),
      col('relative amplitude max(x2, y2)', A), col('resonance clear'), col('inside the window')],
    rows: win.f_hz.map((f, i) => [units.freq_(f), units.lenAmpl(win.main_amplitude_mm[i]), units.lenAmpl(win.relative_amplitude_mm[i]),
      win.resonance_clear[i], win.inside[i]]) }];
}

/** the speed (rpm) at the largest |value| of a series */
function speedAtPeak(values, speedRpm) {
  let k = 0;
  values.forEach((v, i) => { if (Math.abs(v) > Math.abs(values[k])) k = i; });
  return speedRpm[k];
}

/** peak |q| per DOF over the run and the speed where it occurs; peak vertical transmitted force */
export function renderRunupPeaks(root, ru, units) {
  if (!ru) { root.innerHTML = '<div class="muted pad">Set the ramp and run.</div>'; return; }
  const fq = (rpm) => units.fmtFreq(rpmToHz(rpm));
  let html = `<table class="grid runup-peaks" id="runup-peaks"><thead><tr><th>DOF</th><th>unit</th><th>max |q|</th><th>at speed [${units.freqLabel}]</th></tr></thead><tbody>`;
  for (const d of DOFS) {
    html += `<tr data-dof="${d}"><th scope="row">${DOF_LABEL[d]}</th><td class="u">${units.dispUnit(d)}</td>` +
      td(units.fmtDisp(d, units.disp(d, ru.peak_amplitude[d])), { dof: d, q: 'peak', raw: ru.peak_amplitude[d] }) +
      td(fq(ru.peak_speed_rpm[d]), { dof: d, q: 'speed', raw: ru.peak_speed_rpm[d] }) + '</tr>';
  }
  const atF = speedAtPeak(ru.transmitted_vertical_N, ru.speed_rpm);
  html += `<tr data-dof="force" class="sepline"><th scope="row">F<sub>tr,y</sub></th><td class="u">kN</td>` +
    td(fmtKN(ru.peak_transmitted_vertical_N, 1), { q: 'peak_force', raw: ru.peak_transmitted_vertical_N }) +
    td(fq(atF), { q: 'force_speed', raw: atF }) + '</tr>';
  html += '</tbody></table>';
  html += `<div class="tnote">max |q| over the whole run (displacement from the static position, not an amplitude); F<sub>tr,y</sub> = total vertical force of the isolation springs k₁y·y₁ + c₁y·ẏ₁. ${ru.direction === 'up' ? 'Run-up 0 → n' : 'Run-down n → 0'}, ${ru.with_impact ? 'with the quasi-steady impact force' : 'without impact'}.</div>`;
  root.innerHTML = html;
}

/** the run-up peaks as exported: the DOFs' units and the speed unit shown */
export function runupTables(ru, units) {
  const F = units.freqLabel;
  const rows = DOFS.map((d) => [d, units.dispUnit(d), units.disp(d, ru.peak_amplitude[d]), units.freq_(rpmToHz(ru.peak_speed_rpm[d]))]);
  rows.push(['F_tr,y (vertical force of the isolation springs)', 'kN', kN(ru.peak_transmitted_vertical_N), units.freq_(rpmToHz(speedAtPeak(ru.transmitted_vertical_N, ru.speed_rpm)))]);
  return [{ title: `${ru.direction === 'up' ? 'run-up 0 → n' : 'run-down n → 0'}, ${ru.with_impact ? 'with' : 'without'} impact: max |q| over the run (displacement from the static position, not an amplitude)`,
    columns: [col('DOF'), col('unit'), col('max |q|'), col('at speed', F)], rows }];
}

/** the rows of the spring designer's table: [key, label (HTML), text, unit, paper prints, scenario now] */
function springRows(sp, params) {
  const pp = sp.paper_printed;
  return [
    ['E_MPa', 'E, tensile modulus', fmtNum(sp.E_MPa, 5), 'MPa', '', ''],
    ['G_MPa', 'G, shear modulus', fmtNum(sp.G_MPa, 5), 'MPa', '', ''],
    ['shape_coefficient_q', 'q, shear shape coefficient (eq 3)', sp.shape_coefficient_q.toFixed(4), '–', '', ''],
    ['area_ratio_phi', 'φ, loaded / free area (eq 7)', sp.area_ratio_phi.toFixed(4), '–', '', ''],
    ['compression_factor_K', 'K, compression shape factor (eq 6)', sp.compression_factor_K.toFixed(4), '–', '', ''],
    ['kx_one_kN_per_m', 'K<sub>x</sub>, one spring, shear (eq 4)', sp.kx_one_kN_per_m.toFixed(2), 'kN/m', pp.kx_one_kN_per_m, ''],
    ['ky_one_kN_per_m', 'K<sub>y</sub>, one spring, compression (eq 9)', sp.ky_one_kN_per_m.toFixed(1), 'kN/m', pp.ky_one_kN_per_m, ''],
    ['ratio_ky_over_kx', 'K<sub>y</sub> / K<sub>x</sub>', sp.ratio_ky_over_kx.toFixed(3), '–', pp.ratio_ky_over_kx, ''],
    ['count', 'n, springs in parallel', String(sp.count), '', '', ''],
    ['k2x_N_per_m', 'k<sub>2x</sub> = n·K<sub>x</sub>', fmtNum(sp.k2x_N_per_m, 5), 'N/m', '', params ? params.k2x_N_per_m : ''],
    ['k2y_N_per_m', 'k<sub>2y</sub> = n·K<sub>y</sub>', fmtNum(sp.k2y_N_per_m, 5), 'N/m', '', params ? params.k2y_N_per_m : ''],
  ];
}

/** the spring designer's result next to the paper's printed values and the scenario's current k2x, k2y */
export function renderSprings(root, sp, params) {
  if (!sp) { root.innerHTML = ''; return; }
  const rows = springRows(sp, params);
  let html = '<table class="grid springs" id="springs-table"><thead><tr><th>quantity</th><th>eqs 1–9</th><th>unit</th><th>paper prints</th><th>scenario now</th></tr></thead><tbody>';
  for (const [key, label, text, unit, paper, now] of rows) {
    const same = now !== '' && Math.abs(now - sp[key]) <= 1e-9 * Math.abs(now);
    html += `<tr data-key="${key}"><th scope="row">${label}</th>` + td(text, { key, raw: sp[key] }) + `<td class="u">${unit}</td>` +
      td(paper === '' ? '' : fmtNum(paper, 6), paper === '' ? {} : { key, q: 'paper', raw: paper }, 'paper') +
      td(now === '' ? '' : fmtNum(now, 5), now === '' ? {} : { key, q: 'scenario', raw: now }, same ? 'same' : '') + '</tr>';
  }
  html += '</tbody></table>';
  const pp = sp.paper_printed, d = (k) => fmtNum(reqDefault('springs', k), 6);
  html += `<div class="tnote">K<sub>x</sub>, K<sub>y</sub> from eqs 3–9 at zero pre-compression; the paper prints ${fmtNum(pp.kx_one_kN_per_m, 6)} kN/m, ${fmtNum(pp.ky_one_kN_per_m, 6)} kN/m and ${fmtNum(pp.ratio_ky_over_kx, 6)} for a = ${d('a_mm')}, b = ${d('b_mm')}, h = ${d('h_mm')} mm, E = ${d('E_MPa')}, G = ${d('G_MPa')} MPa (this tab's defaults), which no reading of eqs 3–9 reproduces; this designer follows the equations as printed.</div>`;
  root.innerHTML = html;
}

/** the spring designer's table as exported: the quantities and units shown */
export function springsTables(sp, params) {
  const rows = springRows(sp, params).map(([key, label, , unit, paper, now]) => [label.replace(/<[^>]+>/g, ''), sp[key], unit, paper, now]);
  return [{ title: 'rubber shear springs, eqs 1–9', columns: [col('quantity'), col('eqs 1–9'), col('unit'), col('paper prints'), col('scenario now')], rows }];
}
