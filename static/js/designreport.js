// The "Design report" buttons: save a share link of the page (with case A, calibrated provenance and the
// assistant's last studies), then open GET /api/scenarios/<id>/report as HTML or PDF in the units shown.

import { $, errText, message } from './lib/dom.js';
import { appURL } from './lib/url.js';
import { S, view } from './lib/store.js';
import { saveLink } from './share.js';

const AMPLITUDE = { '0pk': '0-pk', pp: 'p-p' };

/** the report URL of a stored scenario in the page's units */
export function reportURL(id, format) {
  const u = S.state.view.units;
  const q = new URLSearchParams({ format, units: u.len, freq: u.freq, amplitude: AMPLITUDE[u.amp] || '0-pk' });
  return appURL(`/api/scenarios/${encodeURIComponent(id)}/report?${q}`);
}

async function openReport(btn) {
  const win = window.open('', '_blank'); // opened on the click, so no popup blocker stops it
  btn.disabled = true;
  $('#share-msg').textContent = 'saving the link and building the report…';
  try {
    const r = await saveLink();
    const url = reportURL(r.id, btn.dataset.format);
    if (win) win.location.href = url; else window.location.assign(url);
    $('#share-box').hidden = false;
    $('#share-link').value = appURL(r.url);
    $('#share-msg').textContent = `report of ${appURL(r.url)}`;
  } catch (err) {
    if (win) win.close();
    $('#share-box').hidden = false;
    message('#share-msg', `design report: ${errText(err)}`);
  } finally {
    btn.disabled = false;
  }
}

export function wireDesignReport() {
  for (const id of ['#design-report', '#design-report-pdf']) $(id).addEventListener('click', (e) => openReport(e.currentTarget));
  // the assistant's finished studies belong to the design's report (kept in the link's view)
  document.addEventListener('ff:assistant', (e) => { view().studies = { ...view().studies, [e.detail.kind]: e.detail.id }; });
}
