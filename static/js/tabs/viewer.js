// 3D tab (viser): one page token per page load (GET /api/viewer), the viewer's iframe created when the
// tab is first shown; every solve carries the token, so the server shows the solved operating point in
// this page's scene (no second solve for the 3D view). While the tab (or the whole page) is hidden the
// server pauses the page's viewer (POST /api/viewer/shown): no frames reach the hidden iframe.

import { $, dispatch, el } from '../lib/dom.js';
import { getJSON, postJSON } from '../lib/request.js';
import { appURL } from '../lib/url.js';
import { S, view } from '../lib/store.js';

const V = { enabled: false, token: null, url: null };

function stateText(text, bad = false) {
  const e = $('#viewer-state');
  e.textContent = text;
  e.classList.toggle('err-text', bad);
}

/** the iframe, created the first time the tab is shown (a hidden WebGL canvas has no size) */
function mount() {
  if (!V.enabled || $('#viewer-body iframe')) return;
  const body = $('#viewer-body');
  body.textContent = '';
  body.append(el('iframe', { src: V.url, title: 'flipflow 3D viewer', class: 'viewer-frame', allow: 'fullscreen', 'data-token': V.token }));
}

/** the viewer animates only while its tab is on screen: tell the server when that changes */
let shownSent = null;
function followVisibility() {
  const shown = !$('#viewer-panel').hidden && document.visibilityState === 'visible';
  if (!$('#viewer-body iframe') || shown === shownSent) return;
  shownSent = shown;
  postJSON('/api/viewer/shown', { token: V.token, shown }).catch(() => { shownSent = null; });
}

function watchVisibility() {
  new MutationObserver(followVisibility).observe($('#viewer-panel'), { attributes: true, attributeFilter: ['hidden'] });
  document.addEventListener('visibilitychange', followVisibility);
}

/** the revision the viewer holds for this page */
function shown(revision, scenario) {
  const n = Object.keys(scenario.params).length;
  $('#viewer-panel').dataset.revision = String(revision);
  stateText(`scene: ${scenario.preset}${n ? ` + ${n} change${n > 1 ? 's' : ''}` : ''} · revision ${revision}`);
  dispatch('ff:viewer', { revision });
}

async function setup() {
  const body = $('#viewer-body');
  try {
    const info = await getJSON('/api/viewer');
    if (!info.enabled || !info.url) {
      body.innerHTML = '<span class="muted">The 3D viewer is not enabled on this server (start it with the viewer enabled to see the screen body move in 3D).</span>';
      return;
    }
    Object.assign(V, { enabled: true, token: info.token || null, url: appURL(info.url) });
    const p = $('#viewer-panel');
    if (V.token) p.dataset.token = V.token;
    p.dataset.url = V.url;
    $('#viewer-open').href = V.url;
    $('#viewer-open').hidden = false;
    body.innerHTML = '<span class="muted">The 3D viewer loads when this tab is shown.</span>';
    watchVisibility();
    if (view().tab === 'viewer') mount();
  } catch (err) {
    body.textContent = '';
    body.append(el('span', { class: 'muted', text: `3D viewer unavailable: ${err.message}` }));
  }
}

/** the page's token for the solve: the server shows the solved operating point in this page's 3D scene */
export const viewerToken = () => (V.enabled && V.token) || null;

/** the 3D view's settings as the viewer holds them for this page (the iframe's GUI changes them there)
 * into the page's view, so links and stored scenarios keep them */
export async function pullViewerSettings() {
  if (!viewerToken()) return;
  try {
    const state = await getJSON(`/api/viewer/scene/${encodeURIComponent(V.token)}`);
    if (state && state.settings) view().viewer = { ...state.settings };
  } catch (_) {
    // no scene for the token yet: the page's view keeps what it has
  }
}

/** a linked page's 3D settings, sent to the viewer for this page's token with its scenario */
async function pushViewerSettings() {
  const settings = view().viewer;
  if (!viewerToken() || !Object.keys(settings).length) return;
  try {
    await postJSON('/api/viewer/scene', { token: V.token, preset: S.state.preset, params: S.state.params, ...settings });
  } catch (err) {
    stateText(`3D settings not applied: ${err.message}`, true);
  }
}

export default {
  id: 'viewer',
  init() { this.ready = setup(); },
  /** the scene revision the solve's answer names */
  onSolved() {
    const v = S.res && S.res.viewer;
    if (v && v.revision != null) shown(v.revision, S.solved.scenario);
    else if (v && v.refused) stateText(`3D scene not updated: ${v.refused}`, true);
    return false;
  },
  boot() { pushViewerSettings(); },
  onShow() { mount(); followVisibility(); },
  draw() { return null; },
};
