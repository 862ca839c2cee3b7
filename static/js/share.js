// Share links (/s/<id> with the #preset=… hash), the page's URL kept in step with its state, the JSON
// export and the headline CSV.

import { $ } from './lib/dom.js';
import { getJSON, postJSON } from './lib/request.js';
import { appPath, appURL } from './lib/url.js';
import { preset } from './lib/schema.js';
import { S, units } from './lib/store.js';
import { presetParams } from './lib/app.js';
import { clone, decodeHash, encodeHash, mergeView, paramDiff } from './lib/view.js';
import { col, downloadJSON, tableButton } from './lib/export.js';
import { DOFS, kN, statKey, toPercent } from './lib/units.js';
import { showErrors } from './live.js';
import { studyShown } from './tabs/study.js';
import { pullViewerSettings } from './tabs/viewer.js';

/** the view with case A as {preset, changed params} (what links and stored scenarios keep) */
function viewForLink() {
  const A = S.caseA;
  return { ...S.state.view, caseA: A ? { preset: A.preset, params: paramDiff(A.params, presetParams(A.preset)) } : null };
}

let urlTimer = null;
export function syncURL() {
  clearTimeout(urlTimer);
  urlTimer = setTimeout(() => {
    if (!S.state.preset) return; // before the page has its state
    const v = viewForLink();
    S.state.view.caseA = v.caseA;
    history.replaceState(null, '', location.pathname + location.search + encodeHash({ ...S.state, view: v }, presetParams(), S.defaults)); // keeps ?study=
  }, 120);
}

async function copyLink(link) {
  const msg = $('#share-msg');
  try {
    if (!navigator.clipboard || !window.isSecureContext) throw new Error('no clipboard');
    await navigator.clipboard.writeText(link);
    msg.textContent = 'copied to the clipboard';
  } catch (_) {
    $('#share-link').select();
    let ok = false;
    try { ok = document.execCommand('copy'); } catch (_e) { ok = false; }
    msg.textContent = ok ? 'copied to the clipboard' : 'select the link and copy it (Ctrl+C)';
  }
}

/** store the page's scenario and view (POST /api/scenarios): {id, url} and the view stored */
export async function saveLink() {
  await pullViewerSettings();
  syncURL();
  const view = clone(viewForLink());
  const n = Object.keys(paramDiff(S.state.params, presetParams())).length;
  const title = `${S.state.preset}${n ? ` + ${n} change${n > 1 ? 's' : ''}` : ''}`;
  const r = await postJSON('/api/scenarios', { preset: S.state.preset, params: S.state.params, title, view });
  return { ...r, view };
}

async function share() {
  const btn = $('#share-btn');
  btn.disabled = true;
  try {
    const r = await saveLink();
    const view = r.view;
    const link = appURL(r.url);
    $('#share-box').hidden = false;
    $('#share-link').value = link;
    $('#share-link').select();
    history.replaceState(null, '', appURL(r.url) + encodeHash({ ...S.state, view }, presetParams(), S.defaults));
    await copyLink(link);
  } catch (err) {
    showErrors(err, 'share');
  } finally {
    btn.disabled = false;
  }
}

function exportJSON() {
  const space = S.space && S.space.final ? { id: S.space.id, spec: S.space.spec, samples: S.space.samples, metrics: S.space.metrics,
    units: S.space.units, percentiles: S.space.percentiles } : null;
  const data = {
    flipflow: 'dashboard export', exported_at: new Date().toISOString(), page: location.href,
    scenario: { preset: S.state.preset, params: S.state.params, changed: paramDiff(S.state.params, presetParams()) },
    view: S.state.view,
    results: { solve: S.res, sweep: S.sweep, time: S.time, study: studyShown(), design_space: space,
      window: S.window && S.window.res, runup: S.runup && S.runup.res, springs: S.springs && S.springs.res },
    case_A: S.caseA ? { preset: S.caseA.preset, params: S.caseA.params, solve: S.caseA.solve, sweep: S.caseA.sweep } : null,
  };
  downloadJSON(data, `flipflow-${S.state.preset}`);
}

/** the headline tables as exported, in the units shown (case A's rows too when pinned) */
function headlineTables() {
  if (!S.res) return 'no result yet: the headline comes with the first solve of valid inputs';
  const u = units();
  const rows = [];
  const put = (res, label) => {
    for (const d of DOFS) {
      for (const c of ['without_impact', 'with_impact']) {
        const s = res[c][d], v = (q) => s[statKey(d, q)], ch = res.amplitude_change[d];
        rows.push([d, `${label}${c}`, u.ampl(d, v('amplitude')), u.disp(d, v('offset')), u.disp(d, v('max')), u.disp(d, v('min')), u.dispUnit(d),
          c === 'with_impact' && ch !== null ? toPercent(ch) : null]);
      }
    }
  };
  put(S.res, '');
  if (S.caseA && S.caseA.solve) put(S.caseA.solve, 'A:');
  const steady = { title: 'steady state at the operating speed, one period', rows,
    columns: [col('dof'), col('case'), col(`amplitude ${u.ampShort}`), col('offset (mean)'), col('max'), col('min'), col('unit'), col('amplitude change with/without impact', '%')] };
  const point = { title: 'operating point and natural frequencies', columns: [col('quantity'), col('value'), col('unit')],
    rows: [['operating frequency', u.freq_(S.res.operating_frequency_hz), u.freqLabel], ['excitation force P', kN(S.res.excitation_force_N), 'kN'],
      ...S.res.natural_frequencies_hz.map((f, i) => [`natural frequency f${i + 1}`, u.freq_(f), u.freqLabel])] };
  return [steady, point];
}

export function wireShare() {
  $('#share-btn').addEventListener('click', share);
  $('#share-copy').addEventListener('click', () => copyLink($('#share-link').value));
  $('#share-close').addEventListener('click', () => { $('#share-box').hidden = true; });
  $('#export-json').addEventListener('click', exportJSON);
  tableButton($('#headline-csv'), 'flipflow-headline', headlineTables);
}

/** the state a page opens with: a stored scenario (/s/<id>), the URL hash, ?study=<id>, else the defaults */
export async function initialState(defaultPreset) {
  let st = { preset: defaultPreset, params: clone(preset(defaultPreset).params), view: mergeView({}, S.defaults) };
  const m = /^\/s\/([^/]+)\/?$/.exec(appPath());
  if (m) {
    try {
      const sc = await getJSON(`/api/scenarios/${encodeURIComponent(m[1])}`);
      if (preset(sc.preset)) st = { preset: sc.preset, params: { ...clone(preset(sc.preset).params), ...sc.params }, view: mergeView(sc.view, S.defaults) };
    } catch (err) {
      showErrors(err.status === 404 ? { message: `shared scenario ${m[1]} is not on this server; showing the default preset` } : err, 'shared scenario');
    }
  }
  const fromHash = decodeHash(location.hash, S.defaults);
  const out = fromHash || st;
  const study = new URLSearchParams(location.search).get('study'); // the link POST /api/studies answers: /?study=<id>
  if (study && /^[A-Za-z0-9_-]{1,64}$/.test(study)) {
    out.view.space = { ...out.view.space, id: study };
    if (!fromHash) out.view.tab = 'space';
  }
  return out;
}
