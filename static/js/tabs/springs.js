// Rubber-spring designer tab (/api/springs): k2x, k2y of the floating frame's shear springs from their
// geometry and rubber (eqs 1–9); "Apply" sets them in the scenario.

import { $, $$, dispatch, el, errText, message } from '../lib/dom.js';
import { readNumber, runnable, setValue } from '../lib/inputs.js';
import { Channel } from '../lib/request.js';
import { preset, reqField } from '../lib/schema.js';
import { S, view } from '../lib/store.js';
import { app } from '../lib/app.js';
import { tableButton } from '../lib/export.js';
import { fmtNum, fmtPct, toPercent } from '../lib/units.js';
import { renderSprings, springsTables } from '../ui/checks.js';
import { solveBody } from '../solvebody.js';
import { setUseSpringH } from './checks.js';

const ch = new Channel('springs');
const preview = new Channel('springs-preview');
const matching = new Channel('springs-match');
const MISMATCH = 0.2; // a designed stiffness this far from the scenario's is pointed out
let askedKey = null;
const INPUT = { a_mm: '#sp-a', b_mm: '#sp-b', h_mm: '#sp-h', count: '#sp-count', E_MPa: '#sp-E', G_MPa: '#sp-G', shore_hs: '#sp-hs' };

function springsBody() {
  const sp = view().springs;
  const body = { a_mm: sp.a_mm, b_mm: sp.b_mm, h_mm: sp.h_mm, count: sp.count };
  if (sp.material === 'shore') body.shore_hs = sp.shore_hs;
  else { body.E_MPa = sp.E_MPa; body.G_MPa = sp.G_MPa; }
  return body;
}

/** count and block length still the schema's defaults: the designer has not been given springs */
const atDefaults = (sp) => sp.count === reqField('springs', 'count').default && sp.a_mm === reqField('springs', 'a_mm').default;
let matchedK2x = null; // the scenario k2x the designer's springs were matched to

/** the designer's first springs: the count and block length that reproduce the scenario's shear stiffness
 * k₂x (the server solves eq 4 for a); kept in the view, so a share link keeps them */
async function startFromScenario() {
  const sp = view().springs;
  const k2x = S.state.params.k2x_N_per_m;
  const res = await matching.run('/api/springs', { body: { ...springsBody(), match_k2x_N_per_m: k2x } });
  if (res === undefined || !atDefaults(sp)) { ensure(); return; } // an input typed meanwhile wins
  Object.assign(sp, { count: res.count, a_mm: res.a_mm });
  matchedK2x = k2x;
  for (const k of ['count', 'a_mm']) setValue(INPUT[k], sp[k]);
  app.syncURL();
  ensure();
}

const currentResult = () => (S.springs && S.springs.key === JSON.stringify(springsBody()) ? S.springs.res : null);

const PICKS = { k2x_N_per_m: '#sp-pick-k2x', k2y_N_per_m: '#sp-pick-k2y' };
const picked = () => Object.keys(PICKS).filter((k) => $(PICKS[k]).checked);

/** a field whose value on screen is the preset's calibrated one (or the page's own calibration) */
function calibrated(name) {
  const own = view().provenance && view().provenance[name];
  if (own && own.value === S.state.params[name]) return own.text.startsWith('calibrated');
  const p = preset(S.state.preset);
  return S.state.params[name] === p.params[name] && (p.provenance[name] || '').startsWith('calibrated');
}

function updateApply() {
  const sp = currentResult();
  const same = sp && picked().every((k) => sp[k] === S.state.params[k]);
  const invalid = Object.values(INPUT).some((id) => $(id).classList.contains('bad') && !$(id).closest('label').hidden);
  $('#springs-apply').disabled = !sp || same || invalid || !picked().length;
  $('#springs-msg').textContent = same ? 'the scenario uses these springs' : invalid ? 'fix the marked inputs first' : '';
}

/** the designed k2x, k2y against the scenario's, and what applying them would do to the nearest resonance margin */
async function showPreview(sp) {
  const box = $('#springs-preview');
  const diffs = [['k2x_N_per_m', 'k₂x'], ['k2y_N_per_m', 'k₂y']].map(([k, label]) => ({ k, label, now: S.state.params[k], want: sp[k] }))
    .map((d) => ({ ...d, rel: d.want / d.now - 1 }));
  const off = diffs.filter((d) => Math.abs(d.rel) > MISMATCH);
  box.hidden = false;
  delete box.dataset.margin; // until this preview's solve answers
  delete box.dataset.verdict;
  box.dataset.mismatch = off.map((d) => d.k).join(',');
  const sv = view().springs;
  const start = matchedK2x === S.state.params.k2x_N_per_m && S.springs && S.springs.body.count === sv.count
    ? `Started from the scenario: ${sv.count} springs of ${fmtNum(sv.a_mm, 4)} × ${fmtNum(sv.b_mm, 4)} × ${fmtNum(sv.h_mm, 4)} mm reproduce its k₂x. ` : '';
  box.textContent = start + (off.length ? `${off.map((d) => `${d.label} = ${fmtNum(d.want, 4)} N/m is ${fmtPct(d.rel, 0)} from the scenario's ${fmtNum(d.now, 4)} N/m`).join('; ')}. `
    : 'Within ±20 % of the scenario\'s k₂x and k₂y. ');
  try {
    const res = await preview.run('/api/solve', { body: solveBody(S.state.preset, { ...S.state.params, k2x_N_per_m: sp.k2x_N_per_m, k2y_N_per_m: sp.k2y_N_per_m }) });
    if (res === undefined) return;
    const m = res.design_checks.kpis.resonance_margin;
    box.dataset.margin = String(m.value);
    box.dataset.verdict = m.status; // data-status is the verdict cards' alone
    box.append(el('b', { text: `Applying them: nearest resonance margin ${fmtNum(toPercent(m.value), 3)} % (mode ${m.mode}, ${m.dominant_dof}, ${m.harmonic}× n) — ${m.status}.` }));
  } catch (err) {
    box.append(`Applying them would be refused: ${errText(err)}`);
  }
}

async function ensure(force = false) {
  const body = springsBody();
  const key = JSON.stringify(body);
  if (!force && askedKey === key) return;
  askedKey = key;
  $('#springs-apply').disabled = true;
  try {
    const res = await ch.run('/api/springs', { body });
    if (res === undefined) return;
    S.springs = { key, body, res };
    message('#springs-error', '');
    renderSprings($('#springs-out'), res, S.state.params);
    updateApply();
    if (view().tab === 'springs') showPreview(res);
    dispatch('ff:springs', { key });
  } catch (err) {
    askedKey = null;
    for (const d of err.detail || []) if (INPUT[d.field]) $(INPUT[d.field]).classList.add('bad');
    message('#springs-error', `springs: ${errText(err)}`);
  }
}

function showMaterial(material) {
  for (const e of $$('.sp-mod')) e.hidden = material === 'shore';
  for (const e of $$('.sp-shore')) e.hidden = material !== 'shore';
}

function read() {
  const sp = view().springs;
  const hBefore = sp.h_mm;
  sp.material = $('#sp-material').value === 'shore' ? 'shore' : 'modulus';
  showMaterial(sp.material);
  let ok = true;
  for (const [k, id] of Object.entries(INPUT)) {
    const used = k === 'shore_hs' ? sp.material === 'shore' : k === 'E_MPa' || k === 'G_MPa' ? sp.material !== 'shore' : true;
    const v = readNumber(id, reqField('springs', k), { integer: k === 'count' });
    if (v !== null && v !== sp[k] && (k === 'count' || k === 'a_mm')) matchedK2x = null; // the user's springs now
    if (v !== null) sp[k] = v;
    else if (used) ok = false;
  }
  app.syncURL();
  if (ok) ensure();
  else { runnable('#springs-apply', false); updateApply(); }
  if (view().checks.use_spring_h && sp.h_mm !== hBefore) setUseSpringH(true);
  return ok;
}

/** the ticked stiffnesses into the scenario, after asking before a calibrated value is replaced */
function apply() {
  const sp = currentResult();
  if (!sp) return;
  const names = picked();
  const replaced = names.filter((k) => calibrated(k) && sp[k] !== S.state.params[k]);
  if (replaced.length && !window.confirm(`Replace the calibrated ${replaced.join(', ')} (${replaced.map((k) => `${fmtNum(S.state.params[k], 4)} → ${fmtNum(sp[k], 4)} N/m`).join(', ')})?`)) return;
  app.setParams(Object.fromEntries(names.map((k) => [k, sp[k]])), { live: false });
  renderSprings($('#springs-out'), sp, S.state.params);
  updateApply();
  showPreview(sp); // the preview follows the scenario it now compares with
}

export default {
  id: 'springs',
  init() {
    for (const id of [...Object.values(INPUT), '#sp-material']) $(id).addEventListener('change', read);
    $('#springs-apply').addEventListener('click', apply);
    for (const id of Object.values(PICKS)) $(id).addEventListener('change', updateApply);
    tableButton($('#springs-csv'), 'flipflow-springs', () => (S.springs ? springsTables(S.springs.res, S.state.params)
      : 'no spring result yet: it is computed when this tab shows valid inputs'));
  },
  writeInputs() {
    const sp = view().springs;
    for (const [k, id] of Object.entries(INPUT)) setValue(id, sp[k]);
    $('#sp-material').value = sp.material;
    showMaterial(sp.material);
  },
  onSolved() { return !!S.springs; }, // the "scenario now" column follows
  onParams() { updateApply(); },
  onShow() { if (S.springs) showPreview(S.springs.res); if (!atDefaults(view().springs)) ensure(); },
  boot() {
    $('#sp-pick-k2y').checked = !calibrated('k2y_N_per_m');
    if (atDefaults(view().springs)) startFromScenario().catch(() => ensure());
    else ensure();
  },
  draw() {
    if (S.springs) { renderSprings($('#springs-out'), S.springs.res, S.state.params); updateApply(); }
    return null;
  },
};
