// Parameter-study tab (/api/study): amplitude–frequency curves and the change table for a few values
// of one field; the paper's three studies one click away.

import { $, el, errText, message, option, progress } from '../lib/dom.js';
import { flag, ordered, readNumber, runnable, setValue } from '../lib/inputs.js';
import { Channel } from '../lib/request.js';
import { field, fieldSymbol, fieldUnit, limit, numericFields, paperStudies, rangeError, reqField } from '../lib/schema.js';
import { S, units, view } from '../lib/store.js';
import { app, scenarioBody } from '../lib/app.js';
import { col, tableButton } from '../lib/export.js';
import { DOFS, DOF_LABEL, LINEAR_DOFS, fmtNum, fmtPct, statKey, toPercent } from '../lib/units.js';
import { plotStudy } from '../plots/figs.js';

const ch = new Channel('study');
let shown = null; // {field, members, settings}
let shownKey = null;

const studyBody = () => {
  const st = view().study;
  return { ...scenarioBody(), field: st.field, values: st.values, f_min_hz: st.f_min_hz, f_max_hz: st.f_max_hz, n_points: st.n_points };
};

function readValues(st) {
  const text = $('#study-values').value;
  const vals = text.split(/[,;\s]+/).filter(Boolean).map(Number);
  const f = field(st.field);
  const max = limit('study_values');
  const reason = !vals.length ? 'at least one value' : vals.length > max ? `at most ${max} values`
    : vals.some((v) => !Number.isFinite(v)) ? 'comma-separated numbers' : vals.map((v) => rangeError(f, v)).find(Boolean) || null;
  flag('#study-values', reason && `${reason} (${fmtNum(f.min)} … ${fmtNum(f.max)} ${f.unit})`);
  if (!reason) st.values = vals;
  return !reason;
}

function read() {
  const u = units();
  const st = view().study;
  st.field = $('#study-field').value;
  const okValues = readValues(st);
  const hz = { toShown: (f) => u.freq_(f) };
  const fmin = readNumber('#study-fmin', reqField('study', 'f_min_hz'), hz);
  const fmax = readNumber('#study-fmax', reqField('study', 'f_max_hz'), hz);
  const range = ordered(fmin, fmax, '#study-fmax');
  if (range) { st.f_min_hz = u.freqToHz(fmin); st.f_max_hz = u.freqToHz(fmax); }
  const n = readNumber('#study-n', reqField('study', 'n_points'), { integer: true });
  if (n !== null) st.n_points = n;
  st.logy = $('#study-logy').checked;
  $('#study-unit').textContent = `[${fieldUnit(st.field)}]`;
  const ok = okValues && range && n !== null;
  runnable('#study-run', ok);
  app.syncURL();
  return ok;
}

async function ensure(force = false) {
  const st = view().study;
  const body = studyBody();
  const key = JSON.stringify(body);
  if (!force && shownKey === key) return;
  shownKey = key;
  message('#study-error', '');
  const members = [];
  shown = { field: st.field, members, settings: JSON.parse(JSON.stringify(st)) };
  progress('#study-progress', 0, `0 / ${st.values.length} values`);
  app.invalidate('study');
  try {
    const ok = await ch.run('/api/study', { body, onLine: (line) => {
      if (line.done) return;
      members.push(line);
      progress('#study-progress', members.length / st.values.length, `${members.length} / ${st.values.length} values`);
      app.invalidate('study');
    } });
    if (ok) progress('#study-progress', 1, `${members.length} values`);
  } catch (err) {
    shownKey = null;
    progress('#study-progress', null, '');
    message('#study-error', errText(err));
  }
}

function table(u) {
  const label = fieldSymbol(shown.field);
  let html = `<table class="grid study" id="study-results"><thead><tr><th rowspan="2">${label} [${fieldUnit(shown.field)}]</th><th colspan="5">amplitude change with impact at n [%]</th>` +
    `<th colspan="4">amplitude with impact (${u.ampShort}) [${u.lenLabel}]</th><th colspan="2">natural freq. [${u.freqLabel}]</th></tr><tr>` +
    DOFS.map((d) => `<th>${DOF_LABEL[d]}</th>`).join('') + LINEAR_DOFS.map((d) => `<th>${DOF_LABEL[d]}</th>`).join('') + '<th>f1</th><th>f2</th></tr></thead><tbody>';
  for (const m of shown.members) {
    html += `<tr><th scope="row">${fmtNum(m.value)}</th>` +
      DOFS.map((d) => `<td data-dof="${d}" data-q="change" data-raw="${m.amplitude_change[d] ?? ''}">${fmtPct(m.amplitude_change[d], 2)}</td>`).join('') +
      LINEAR_DOFS.map((d) => `<td>${u.fmtDisp(d, u.ampl(d, m.with_impact[d][statKey(d, 'amplitude')]))}</td>`).join('') +
      `<td>${u.fmtFreq(m.natural_frequencies_hz[0])}</td><td>${u.fmtFreq(m.natural_frequencies_hz[1])}</td></tr>`;
  }
  return `${html}</tbody></table>`;
}

/** a paper study's values: the paper's, or its factors of the scenario's value */
export const paperValues = (p, params) => p.values || p.factors.map((k) => k * params[p.field]); // the exact products, as core.study forms them

/** one button per paper study of the schema: "m = 5000 / 6000 / 7000 kg  Fig 14" */
function quickButtons() {
  for (const p of paperStudies()) {
    const list = (p.values || p.factors).map((v) => fmtNum(v, 6)).join(' / ');
    const unit = fieldUnit(p.field) && fieldUnit(p.field) !== '-' ? ` ${fieldUnit(p.field)}` : '';
    const b = el('button', { type: 'button', class: 'quick', 'data-study': p.field, title: field(p.field).help },
      `${fieldSymbol(p.field)} = ${list}${p.values ? unit : ' × current'} `, el('span', { class: 'ref', text: p.figure ? `Fig ${p.figure}` : 'section 5' }));
    b.addEventListener('click', () => quick(p));
    $('#study-quick').append(b);
  }
}

function quick(p) {
  const st = view().study;
  st.field = p.field;
  st.values = paperValues(p, S.state.params);
  st.ran = true;
  writeInputs();
  read();
  app.syncURL();
  ensure(true);
}

function writeInputs() {
  const u = units();
  const st = view().study;
  setValue('#study-fmin', u.freq_(st.f_min_hz));
  setValue('#study-fmax', u.freq_(st.f_max_hz));
  setValue('#study-n', st.n_points);
  $('#study-logy').checked = !!st.logy;
  $('#study-field').value = st.field;
  $('#study-values').value = st.values.map((v) => fmtNum(v, 6)).join(', ');
  $('#study-unit').textContent = `[${fieldUnit(st.field)}]`;
}

/** the table as exported: the columns and units shown */
function tables() {
  if (!shown || !shown.members.length) return 'run the study first: the table CSV holds its rows';
  const u = units();
  const amp = `${u.lenLabel} ${u.ampShort}`;
  const columns = [col(`${fieldSymbol(shown.field)} (${shown.field})`, fieldUnit(shown.field)), ...DOFS.map((d) => col(`amplitude change with impact at n, ${d}`, '%')),
    ...LINEAR_DOFS.map((d) => col(`amplitude with impact, ${d}`, amp)), col('natural frequency f1', u.freqLabel), col('natural frequency f2', u.freqLabel)];
  const rows = shown.members.map((m) => [m.value, ...DOFS.map((d) => (m.amplitude_change[d] === null ? null : toPercent(m.amplitude_change[d]))),
    ...LINEAR_DOFS.map((d) => u.ampl(d, m.with_impact[d][statKey(d, 'amplitude')])), ...m.natural_frequencies_hz.slice(0, 2).map((f) => u.freq_(f))]);
  return [{ title: `parameter study of ${shown.field}: steady state at the operating speed`, columns, rows }];
}

export const studyShown = () => shown;

export default {
  id: 'study',
  init() {
    const sel = $('#study-field');
    for (const name of numericFields()) sel.append(option(name, `${fieldSymbol(name)} · ${field(name).label}`, field(name).help));
    for (const id of ['#study-field', '#study-values', '#study-fmin', '#study-fmax', '#study-n']) $(id).addEventListener('change', read);
    $('#study-logy').addEventListener('change', () => { read(); if (shown) shown.settings.logy = view().study.logy; app.invalidate('study'); });
    $('#study-run').addEventListener('click', () => { if (!read()) return; view().study.ran = true; app.syncURL(); ensure(true); });
    quickButtons();
    tableButton($('#study-csv-table'), () => `flipflow-study-${shown.field}`, tables);
  },
  writeInputs,
  settle() { if (view().study.ran && S.state.view.tab === 'study') ensure(); },
  onShow() { if (view().study.ran) ensure(); },
  draw() {
    const u = units();
    const opHz = S.res && S.res.operating_frequency_hz;
    if (!shown) {
      $('#study-table').innerHTML = '<div class="muted pad">Choose a field and values, or one of the paper\'s studies, then run.</div>';
      return plotStudy($('#plot-study'), [], u, view().study, opHz, '');
    }
    $('#study-table').innerHTML = table(u);
    return plotStudy($('#plot-study'), shown.members, u, shown.settings, opHz, fieldSymbol(shown.field), fieldUnit(shown.field));
  },
};
