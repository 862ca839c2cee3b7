// Measurements tab (/api/measurements): a recording uploaded, dropped or the shipped example, its sensor map
// as an editable table beside a sketch of where each sensor sits; per segment the orbits measured and the
// model's (figure "orbits"), the spectra, stroke and angle against speed, a table with units, exports, and
// the orbits sent to the Calibrate tab as rows. The server computes everything (core.orbits); a share link
// names the stored result by its id.

import { $, $$, busy, el, errText, message, option, progress } from '../lib/dom.js';
import { NOTHING_PLOTTED, downloadPNG, explain, plotButton, tableButton } from '../lib/export.js';
import { getJSON, postJSON } from '../lib/request.js';
import { limit, schema } from '../lib/schema.js';
import { S, units, view } from '../lib/store.js';
import { app, scenarioBody } from '../lib/app.js';
import { fmtNum } from '../lib/units.js';
import { buildFigure, specById } from '../figures.js';
import { drawPlot } from '../plots/kit.js';
import { MEASURE_HTML } from './measure-html.js';

const mes = { recording: null, sensors: null, result: null };
const UNIT_OF_SUFFIX = { mm: 'mm', deg: '°', g: 'g', db: 'dB' };
const COLUMNS = ['stroke_mm', 'angle_deg', 'angle_from_horizontal_deg', 'minor_mm', 'peak_accel_g', 'x_amplitude_mm', 'y_amplitude_mm', 'snr_db'];
const label = (key) => { const m = key.match(/^(.*)_([a-z]+)$/); return `${m[1].replaceAll('_', ' ')} [${UNIT_OF_SUFFIX[m[2]] || m[2]}]`; };

/** the recording schema's choices of a sensor's field */
const choices = (name) => {
  const r = schema().measurements.recordings;
  return { frame: r.frames, axes: r.axes, unit: r.units }[name];
};

function sensorRow(s, i) {
  const input = (key, value, cls = 'small') => el('input', { type: key.endsWith('_m') ? 'number' : 'text', step: 'any', class: cls, 'data-key': key, value: String(value), 'aria-label': `sensor ${i + 1} ${key}` });
  const select = (key, value) => {
    const sel = el('select', { 'data-key': key, 'aria-label': `sensor ${i + 1} ${key}` }, ...choices(key).map((c) => option(c, c)));
    sel.value = value;
    return sel;
  };
  const rm = el('button', { type: 'button', class: 'tool mes-rm', text: '×', title: 'remove this sensor' });
  const cells = [input('name', s.name, 'mes-name'), select('frame', s.frame), input('x_m', s.x_m, 'tiny'), input('y_m', s.y_m, 'tiny'),
    input('ch_x', s.channels.x, 'tiny'), input('ch_y', s.channels.y, 'tiny'), select('axes', s.axes), select('unit', s.unit), rm];
  return el('tr', { 'data-row': String(i), 'data-sensor': s.name }, ...cells.map((c) => el('td', {}, c)));
}

function renderSensors() {
  const tb = $('#mes-sensors tbody');
  tb.textContent = '';
  (mes.sensors ? mes.sensors.sensors : []).forEach((s, i) => tb.append(sensorRow(s, i)));
  sketch();
}

/** the table back into the map (numbers as typed; the server validates and names a bad field) */
function readSensors() {
  if (!mes.sensors) return;
  mes.sensors.sensors = $$('#mes-sensors tbody tr').map((tr) => {
    const v = (k) => tr.querySelector(`[data-key="${k}"]`).value.trim();
    return { name: v('name'), frame: v('frame'), x_m: Number(v('x_m')), y_m: Number(v('y_m')), channels: { x: v('ch_x'), y: v('ch_y') }, axes: v('axes'), unit: v('unit') };
  });
  sketch();
}

/** the deck (tilted by γ, descending towards the discharge end) and each sensor at its place */
function sketch() {
  const svg = $('#mes-sketch');
  const list = mes.sensors ? mes.sensors.sensors : [];
  const span = Math.max(2.5, ...list.map((s) => Math.abs(s.x_m) + 0.4), ...list.map((s) => Math.abs(s.y_m) + 0.4));
  const g = (S.state.params.gamma_deg || 0) * Math.PI / 180;
  const world = (x, y) => [x * Math.cos(g) + y * Math.sin(g), -(-x * Math.sin(g) + y * Math.cos(g))]; // SVG y down
  const [x0, y0] = world(-span, 0), [x1, y1] = world(span, 0);
  let html = `<line x1="${x0}" y1="${y0}" x2="${x1}" y2="${y1}" class="mes-deck"/>`;
  for (const s of list) {
    if (!Number.isFinite(s.x_m) || !Number.isFinite(s.y_m)) continue;
    const [x, y] = world(s.x_m, s.y_m);
    html += `<circle cx="${x}" cy="${y}" r="${span / 30}" class="mes-sensor ${s.frame === 'floating' ? 'floating' : 'main'}"/>` +
      `<text x="${x}" y="${y - span / 18}" font-size="${span / 12}" text-anchor="middle">${s.name.replace(/[<>&"]/g, '')}</text>`;
  }
  svg.setAttribute('viewBox', `${-span * 1.1} ${-span * 0.6} ${span * 2.2} ${span * 1.2}`);
  svg.innerHTML = html;
}

async function loadRecording(file) {
  if (file.size > limit('recording_bytes')) { message('#mes-error', `${file.name}: ${file.size} bytes, above the recording limit of ${limit('recording_bytes')} bytes`); return; }
  mes.recording = { name: file.name, format: /\.(nd)?jsonl?$|\.ndjson$/i.test(file.name) ? 'ndjson' : 'csv', text: await file.text() };
  $('#mes-file-name').textContent = `${file.name} (${file.size} bytes)`;
}

async function loadMap(file) {
  try { mes.sensors = JSON.parse(await file.text()); message('#mes-error', ''); } catch (err) { message('#mes-error', `${file.name}: not JSON (${err.message})`); return; }
  renderSensors();
}

async function loadFile(file) { return /\.json$/i.test(file.name) ? loadMap(file) : loadRecording(file); }

async function loadExample() {
  busy('#mes-progress', 'generating the example…');
  try {
    const ex = await getJSON('/api/measurements/example');
    mes.recording = ex.recording;
    mes.sensors = ex.sensors;
    $('#mes-file-name').textContent = `${ex.recording.name} (example)`;
    renderSensors();
    await run();
  } catch (err) { progress('#mes-progress', null, 'failed'); message('#mes-error', `example: ${errText(err)}`); }
}

function setStatus(s) { $('#measure-panel').dataset.runState = s; } // data-status is the verdict cards' alone

async function run() {
  readSensors();
  if (!mes.recording || !mes.sensors) { message('#mes-error', 'give a recording and its sensor map first (or load the example)'); return; }
  message('#mes-error', '');
  busy('#mes-progress', 'processing…');
  setStatus('running');
  try {
    mes.result = await postJSON('/api/measurements', { ...scenarioBody(), recording: mes.recording, sensors: mes.sensors });
    view().measure.id = mes.result.id;
    view().measure.segment = mes.result.segments.length - 1;
    progress('#mes-progress', 1, `${mes.result.segments.length} segment(s)`);
    app.syncURL();
    setStatus('done');
    await draw();
  } catch (err) {
    const d = err.detail && err.detail[0];
    message('#mes-error', d && (d.row || d.column) ? `${[d.row ? `row ${d.row}` : '', d.column ? `column ${d.column}` : ''].filter(Boolean).join(', ')}: ${d.reason}` : errText(err));
    progress('#mes-progress', null, 'failed');
    setStatus('failed');
  }
}

function segmentIndex() {
  const n = mes.result ? mes.result.segments.length : 0;
  const i = view().measure.segment;
  return i >= 0 && i < n ? i : n - 1;
}

function fill(segmentSelect) {
  segmentSelect.textContent = '';
  mes.result.segments.forEach((s, i) => segmentSelect.append(option(String(i), `${i + 1}: ${fmtNum(s.speed_rpm, 5)} rpm, ${fmtNum(s.start_s, 3)}–${fmtNum(s.end_s, 3)} s`)));
  segmentSelect.value = String(segmentIndex());
}

function table(seg) {
  const head = ['sensor', ...COLUMNS.map(label), 'model stroke [mm]', 'model angle [°]', 'stroke − model [mm]', 'angle − model [°]'];
  let html = `<table class="grid" id="mes-orbit-table"><thead><tr>${head.map((h) => `<th>${h}</th>`).join('')}</tr></thead><tbody>`;
  for (const [name, s] of Object.entries(seg.sensors)) {
    const cells = [...COLUMNS.map((k) => s[k]), s.model && s.model.stroke_mm, s.model && s.model.angle_deg, s.difference && s.difference.stroke_mm, s.difference && s.difference.angle_deg];
    html += `<tr data-sensor="${name}"><th scope="row">${name}</th>${cells.map((v) => `<td>${v === null || v === undefined ? '—' : fmtNum(v, 5)}</td>`).join('')}</tr>`;
  }
  return `${html}</tbody></table>`;
}

function tables() {
  if (!mes.result) return NOTHING_PLOTTED;
  return mes.result.segments.map((seg, i) => ({ title: `segment ${i + 1}: ${fmtNum(seg.speed_rpm, 6)} rpm (${seg.speed_source}), ${fmtNum(seg.start_s, 4)}–${fmtNum(seg.end_s, 4)} s`,
    columns: ['sensor', ...COLUMNS.map(label), ...COLUMNS.slice(0, 7).map((k) => `model ${label(k)}`)].map((c) => ({ label: c })),
    rows: Object.entries(seg.sensors).map(([n, s]) => [n, ...COLUMNS.map((k) => s[k]), ...COLUMNS.slice(0, 7).map((k) => (s.model ? s.model[k] : null))]) }));
}

function plot(div, id, sources) {
  const u = units();
  const fig = buildFigure(specById(schema().figures, id), sources, { len: u.len, freq: u.freq, amp: u.amp }, { title: false, revision: `${id}-${view().measure.id}-${segmentIndex()}-${u.len}-${u.freq}` });
  delete fig.layout.height;
  return drawPlot(div, fig.data, fig.layout);
}

async function draw() {
  const res = mes.result;
  $('#mes-to-cal').disabled = !res;
  if (!res) return null;
  fill($('#mes-segment'));
  const i = segmentIndex();
  const seg = res.segments[i];
  $('#mes-table').innerHTML = table(seg);
  const warn = $('#mes-warnings');
  warn.textContent = '';
  for (const w of res.warnings) warn.append(el('li', { text: w }));
  const figs = res.figures.segments[i];
  return Promise.all([plot($('#plot-mes-orbits'), 'orbits', { orbits: figs.orbits }),
    plot($('#plot-mes-trend'), 'orbit_trend', { trend: res.figures.trend }),
    plot($('#plot-mes-spectra'), 'recording_spectra', { spectra: figs.spectra })]);
}

/** the orbits as rows of the Calibrate tab's data (a JSON upload with the sensors' points) */
function sendToCalibrate() {
  if (!mes.result) return;
  view().calibrate.dataset = '';
  view().calibrate.name = (mes.result.recording.name || 'recording').replace(/\.[a-z]+$/i, '');
  $('#cal-text').value = JSON.stringify(mes.result.calibration);
  $('.tabs button[data-tab="calibrate"]').click();
  $('#cal-source').value = 'file';
  $('#cal-source').dispatchEvent(new Event('change')); // the Calibrate tab reads its inputs and previews the rows
}

/** a share link naming a stored measurement: fetch and draw it */
async function boot() {
  const id = view().measure.id;
  if (!id || mes.result) return;
  try {
    mes.result = await getJSON(`/api/measurements/${encodeURIComponent(id)}`);
    mes.sensors = mes.result.sensors;
    renderSensors();
    setStatus('done');
    await draw();
  } catch (err) { message('#mes-error', `measurement ${id}: ${errText(err)}`); }
}

function init() {
  $('#measure-panel').innerHTML = MEASURE_HTML;
  $('#mes-file').addEventListener('change', (e) => { if (e.target.files[0]) loadRecording(e.target.files[0]); });
  $('#mes-map-file').addEventListener('change', (e) => { if (e.target.files[0]) loadMap(e.target.files[0]); });
  const drop = $('#mes-drop');
  drop.addEventListener('dragover', (e) => { e.preventDefault(); drop.classList.add('drop'); });
  drop.addEventListener('dragleave', () => drop.classList.remove('drop'));
  drop.addEventListener('drop', (e) => { e.preventDefault(); drop.classList.remove('drop'); for (const f of e.dataTransfer.files) loadFile(f); });
  $('#mes-example').addEventListener('click', loadExample);
  $('#mes-run').addEventListener('click', run);
  $('#mes-sensors tbody').addEventListener('change', readSensors);
  $('#mes-sensors tbody').addEventListener('click', (e) => {
    if (!e.target.closest('.mes-rm') || !mes.sensors) return;
    mes.sensors.sensors.splice(Number(e.target.closest('tr').dataset.row), 1);
    renderSensors();
  });
  $('#mes-add').addEventListener('click', () => {
    mes.sensors = mes.sensors || { sensors: [] };
    const n = mes.sensors.sensors.length;
    mes.sensors.sensors.push({ name: `sensor_${n + 1}`, frame: 'main', x_m: 0, y_m: 0, channels: { x: `ch${2 * n + 1}`, y: `ch${2 * n + 2}` }, axes: 'screen', unit: 'g' });
    renderSensors();
  });
  $('#mes-segment').addEventListener('change', (e) => { view().measure.segment = Number(e.target.value); app.syncURL(); draw(); });
  $('#mes-to-cal').addEventListener('click', sendToCalibrate);
  tableButton($('#mes-csv-table'), 'flipflow-measurements', tables);
  for (const b of $$('[data-mes-csv]')) plotButton(b, $(`#${b.dataset.mesCsv}`), `flipflow-${b.dataset.mesCsv.replace('plot-', '')}`);
  for (const b of $$('[data-mes-png]')) {
    b.addEventListener('click', () => {
      const gd = $(`#${b.dataset.mesPng}`);
      explain(b, gd.data ? '' : NOTHING_PLOTTED);
      if (gd.data) downloadPNG(gd, `flipflow-${b.dataset.mesPng.replace('plot-', '')}`, b.closest('.card').querySelector('.card-title').textContent);
    });
  }
  renderSensors();
}

export default {
  id: 'measure',
  init,
  boot,
  onParams: sketch,
  onSolved() { return false; },
  draw,
};
