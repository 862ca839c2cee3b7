// The Targets panel: every design target of GET /api/schema's `targets` (its unit, default bands and
// provenance), editable in the API's unit (mm, g). A change goes into the view (`view.targets`, SI, only the
// targets changed from their defaults; share links keep it) and re-judges every tab: the solve, the checks,
// the window and the optimiser all send it. The bands shown are the last solve's (design_checks.targets).

import { $, el, esc } from '../lib/dom.js';
import { schema } from '../lib/schema.js';
import { S, view } from '../lib/store.js';
import { fmtNum } from '../lib/units.js';

/** the schema's targets: [{name, label, unit, api_unit, api_factor, default: {pass, warn}, provenance, help}] */
export const targetDocs = () => (schema() && schema().targets) || [];
export const targetDoc = (name) => targetDocs().find((t) => t.name === name) || null;

const ordered = (b) => b[0] === null || b[1] === null || b[0] <= b[1];
const bandOk = (b) => Array.isArray(b) && b.length === 2 && b.every((x) => x === null || (typeof x === 'number' && Number.isFinite(x)));

/** a stored view's targets kept only where they name a target and hold two ordered bands (SI) */
export function saneTargets(targets) {
  const out = {};
  for (const [name, v] of Object.entries(targets || {})) {
    if (!targetDoc(name) || !v || !bandOk(v.pass) || !bandOk(v.warn) || !ordered(v.pass) || !ordered(v.warn)) continue;
    out[name] = { pass: v.pass, warn: v.warn };
  }
  return out;
}

/** the targets a request of this page sends (only those changed), or {} */
export const targetsBody = () => (Object.keys(view().targets || {}).length ? { targets: view().targets } : {});

/** the band of a target in effect: the last solve's, the view's, or the default (SI) */
function current(t) {
  const solved = S.res && S.res.design_checks && S.res.design_checks.targets;
  return (view().targets || {})[t.name] || (solved && solved[t.name]) || t.default;
}

/** one end of a band in the API unit (12 significant digits) */
const shown = (v, f) => (v === null ? '' : String(Number((v * f).toPrecision(12))));

/** a band written into view.targets (SI) from the row's inputs; false when inverted (the inputs say so) */
function readRow(tr, t) {
  const f = t.api_factor;
  const band = { pass: [null, null], warn: [null, null] };
  let bad = false;
  for (const input of tr.querySelectorAll('input[data-band]')) {
    const text = input.value.trim();
    const v = Number(text);
    if (text !== '' && !Number.isFinite(v)) bad = true;
    band[input.dataset.band][Number(input.dataset.end)] = text === '' || !Number.isFinite(v) ? null : v / f;
  }
  const inverted = !ordered(band.pass) || !ordered(band.warn);
  for (const input of tr.querySelectorAll('input[data-band]')) {
    input.setCustomValidity(bad ? 'not a number' : inverted ? 'the lower end exceeds the upper end' : '');
    input.title = inverted ? 'the lower end exceeds the upper end: this band is not used' : '';
  }
  if (bad || inverted) return false;
  const same = JSON.stringify(band) === JSON.stringify({ pass: t.default.pass, warn: t.default.warn });
  const next = { ...view().targets };
  if (same) delete next[t.name]; else next[t.name] = band;
  view().targets = next;
  return true;
}

function row(t) {
  const b = current(t);
  const input = (which, i) => el('input', { type: 'number', step: 'any', class: 'small', value: shown(b[which][i], t.api_factor),
    placeholder: 'open', 'data-band': which, 'data-end': String(i), 'aria-label': `${t.label} ${which} ${i ? 'upper' : 'lower'} end` });
  const tr = el('tr', { 'data-target': t.name, title: `${t.help} Default: ${t.provenance}.` },
    el('th', { scope: 'row', text: t.label }), el('td', { class: 'u', text: t.api_unit === '-' ? '–' : t.api_unit }),
    el('td', {}, input('pass', 0), ' – ', input('pass', 1)), el('td', {}, input('warn', 0), ' – ', input('warn', 1)),
    el('td', { class: 'muted small-text', text: t.provenance }));
  tr.dataset.changed = t.name in (view().targets || {}) ? '1' : '';
  return tr;
}

/** build the panel (once) and refresh its values; onChange() re-judges the page */
export function renderTargets(root, onChange) {
  if (!root || !targetDocs().length) return;
  if (!root.dataset.built) {
    root.dataset.built = '1';
    root.innerHTML = `<table class="grid targets" id="targets-table"><thead><tr><th>target</th><th>unit</th><th>pass</th><th>warn</th><th>default from</th></tr></thead><tbody></tbody></table>
      <div class="controls"><button type="button" id="targets-reset" class="tool">Default targets</button>
      <span class="muted">SI bands in the API's units (mm, g; ratios as fractions); an empty end is open. The resonance margin's warn end is the fail threshold that flags resonances; the operating window's 0-peak limits are the stroke bands halved.</span></div>`;
    root.addEventListener('change', (e) => {
      const tr = e.target.closest('tr[data-target]');
      if (tr && readRow(tr, targetDoc(tr.dataset.target))) { view().kpi_bands = {}; onChange(); }
    });
    root.querySelector('#targets-reset').addEventListener('click', () => { view().targets = {}; view().kpi_bands = {}; refresh(root, true); onChange(); });
  }
  refresh(root, false);
}

/** the rows' values from the bands in effect, except in a row being edited */
function refresh(root, force) {
  const body = root.querySelector('tbody');
  for (const t of targetDocs()) {
    const old = body.querySelector(`tr[data-target="${esc(t.name)}"]`);
    if (old && !force && old.contains(document.activeElement)) continue;
    const next = row(t);
    if (old) old.replaceWith(next); else body.append(next);
  }
}

/** a band's text in the API unit ("3 – 5", "≥ 0.15") */
export const bandLabel = (b, f = 1, digits = 4) => (b[0] === null && b[1] === null ? 'any'
  : b[0] === null ? `≤ ${fmtNum(b[1] * f, digits)}` : b[1] === null ? `≥ ${fmtNum(b[0] * f, digits)}` : `${fmtNum(b[0] * f, digits)} – ${fmtNum(b[1] * f, digits)}`);
