// The verdict row above the tabs: each key figure of /api/solve's design_checks.kpis with its value, unit,
// allowed band and pass / warn / fail (the server's status for the bands sent), bands editable in place.

import { $, el } from '../lib/dom.js';
import { field, kpis } from '../lib/schema.js';
import { S, units, view } from '../lib/store.js';
import { fmtNum, toPercent } from '../lib/units.js';
import { targetDoc } from './targets.js';

/** how a key figure is shown: ratios in %, lengths in the length toggle's unit; factor from the API unit */
function shownUnit(k, u) {
  if (k.unit === '-' && k.name !== 'machine_index') return { unit: '%', factor: toPercent(1) };
  if (k.unit === 'mm') return { unit: u.lenLabel, factor: u.lenFactor };
  return { unit: k.unit === '-' ? '' : k.unit, factor: 1 };
}

const bandText = (b, f) => (b[0] === null ? `≤ ${fmtNum(b[1] * f, 4)}` : b[1] === null ? `≥ ${fmtNum(b[0] * f, 4)}` : `${fmtNum(b[0] * f, 4)} – ${fmtNum(b[1] * f, 4)}`);

/** the figure's own note: the side and force, or the mode and harmonic */
function why(name, v, u) {
  if (name === 'foundation_force') return `${fmtNum(v.force_kN, 4)} kN on the ${v.side} side, of P/2`;
  if (name === 'resonance_margin') return `mode ${v.mode} (${v.dominant_dof}) vs ${v.harmonic}× n: ${v.signed >= 0 ? 'above' : 'below'}`;
  if (name === 'main_stroke') return 'p-p along the excitation line';
  if (name === 'floating_stroke') return 'p-p of x₂ (relative)';
  if (name === 'floating_accel') return 'peak, relative to the main frame';
  return `0-pk A along the excitation line = ${u.fmtLen(u.len_(S.res.design_checks.machine_index.amplitude_mm))} ${u.lenLabel}`;
}

function editor(k, v, f) {
  const input = (which, i) => {
    const b = v[which][i];
    return el('input', { type: 'number', step: 'any', value: b === null ? '' : String(Number((b * f).toPrecision(6))), 'data-band': which, 'data-end': String(i),
      'aria-label': `${k.label} ${which} ${i ? 'upper' : 'lower'} bound`, placeholder: 'open' });
  };
  return el('details', {}, el('summary', { text: `pass ${bandText(v.pass, f)} · warn ${bandText(v.warn, f)}` }),
    el('div', {}, 'pass ', input('pass', 0), ' – ', input('pass', 1)), el('div', {}, 'warn ', input('warn', 0), ' – ', input('warn', 1)));
}

/** the bands edited in a KPI's box into the view's design targets (SI, from the API unit by the schema's
 * api_factor); the next solve uses them */
function readBands(box, k, f) {
  const band = { pass: [null, null], warn: [null, null] };
  for (const input of box.querySelectorAll('input[data-band]')) {
    const t = input.value.trim();
    band[input.dataset.band][Number(input.dataset.end)] = t === '' || !Number.isFinite(Number(t)) ? null : Number(t) / f;
  }
  const inverted = bandInverted(band);
  for (const input of box.querySelectorAll('input[data-band]')) {
    input.setCustomValidity(inverted ? 'the lower end exceeds the upper end' : '');
    input.title = inverted ? 'the lower end exceeds the upper end: this band is not used' : '';
  }
  if (inverted) return;  // the server refuses inverted bands
  const t = targetDoc(k.target);
  const si = (b) => b.map((v) => (v === null ? null : v / t.api_factor));
  view().targets = { ...view().targets, [k.target]: { pass: si(band.pass), warn: si(band.warn) } };
  const { [k.name]: _old, ...rest } = view().kpi_bands;
  view().kpi_bands = rest;
}

/** a band whose lower end exceeds its upper end (the API answers 422 for it) */
export const bandInverted = (band) => ['pass', 'warn'].some((k) => band[k][0] !== null && band[k][1] !== null && band[k][0] > band[k][1]);

/** the figure's box: created once, then its value, status, note and band updated in place */
function boxOf(row, k, onBands) {
  let box = row.querySelector(`.kpi[data-kpi="${k.name}"]`);
  if (box) return box;
  box = el('div', { class: 'kpi', role: 'listitem', 'data-kpi': k.name, title: `${k.help} Band: ${k.source}.` },
    el('span', { class: 'k-mark' }), el('span', { class: 'k-label', text: k.label }), el('span', { class: 'k-value' }), el('span', { class: 'k-unit' }),
    el('span', { class: 'k-why' }));
  box.addEventListener('change', () => { readBands(box, k, Number(box.dataset.factor)); onBands(); });
  row.append(box);
  return box;
}

/** "m1 = 1 kg" of a finding: a field's symbol and unit, a key figure's label and API unit */
function findingText(x) {
  const k = x.kind === 'key_figure' ? kpis().find((q) => q.name === x.name) : null;
  const f = k ? null : field(x.name);
  const what = k ? k.label : f ? `${f.symbol} (${f.label})` : x.name;
  const unit = k ? (k.unit === '-' ? '' : ` ${k.unit}`) : f && f.unit !== '-' ? ` ${f.unit}` : '';
  return `${what} = ${fmtNum(x.value, 4)}${unit}, plausible ${fmtNum(x.min, 4)} … ${fmtNum(x.max, 4)}${unit}: ${x.reason}`;
}

/** the solve's inputs and key figures outside their plausible range (core.ranges): a line under the
 * verdicts and a mark on each key figure concerned */
function renderPlausibility(findings) {
  const box = $('#plausibility');
  box.textContent = '';
  box.hidden = !findings.length;
  if (findings.length) box.append(el('b', { text: '⚠ Not a plausible screen — ' }), findings.map(findingText).join('; '));
  const bad = new Set(findings.filter((x) => x.kind === 'key_figure').map((x) => x.name));
  for (const card of $('#kpi-row').querySelectorAll('.kpi')) {
    const on = bad.has(card.dataset.kpi);
    card.classList.toggle('implausible', on);
    let note = card.querySelector('.k-implausible');
    if (on && !note) { note = el('span', { class: 'k-implausible', text: 'implausible' }); card.querySelector('.k-why').after(note); }
    if (!on && note) note.remove();
  }
}

export function renderKpis(onBands) {
  const row = $('#kpi-row');
  const got = S.res && S.res.design_checks && S.res.design_checks.kpis;
  row.hidden = !got;
  if (!got) return;
  const u = units();
  for (const k of kpis()) {
    const v = got[k.name];
    if (!v) continue;
    const { unit, factor } = shownUnit(k, u);
    const shown = Number((v.value * factor).toPrecision(4));
    const box = boxOf(row, k, onBands);
    Object.assign(box.dataset, { status: v.status, value: String(shown), factor: String(factor) });
    box.querySelector('.k-mark').textContent = v.status;
    box.querySelector('.k-value').textContent = fmtNum(shown, 4);
    box.querySelector('.k-unit').textContent = unit;
    box.querySelector('.k-why').textContent = why(k.name, v, u);
    const old = box.querySelector('details');
    const bands = JSON.stringify([v.pass, v.warn, factor]);
    if (!old || (old.dataset.bands !== bands && !old.contains(document.activeElement))) {
      const next = editor(k, v, factor);
      next.dataset.bands = bands;
      if (old) { next.open = old.open; old.replaceWith(next); } else box.append(next);
    }
  }
  renderPlausibility(S.res.plausibility || []);
}
