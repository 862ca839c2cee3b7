// DOM helpers shared by every module: selection, the one HTML escape, element building, progress bars,
// inline field errors and page events.

export const $ = (sel, root = document) => root.querySelector(sel);
export const $$ = (sel, root = document) => [...root.querySelectorAll(sel)];

const ENTITIES = { '&': '&amp;', '<': '&lt;', '>': '&gt;', '"': '&quot;', "'": '&#39;' };
/** the one HTML escape of the dashboard */
export const esc = (s) => String(s ?? '').replace(/[&<>"']/g, (c) => ENTITIES[c]);

/** el('div', {class: 'x', text: 'y', title: 'z'}, child, ...) */
export function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (v === null || v === undefined || v === false) continue;
    if (k === 'class') e.className = v;
    else if (k === 'text') e.textContent = v;
    else e.setAttribute(k, v === true ? '' : v);
  }
  for (const c of children) if (c !== null && c !== undefined && c !== false) e.append(c);
  return e;
}

export const option = (value, text, title = '') => el('option', { value, text, title: title || null });

/** a page event (tests and the benchmark wait on them) */
export const dispatch = (name, detail) => document.dispatchEvent(new CustomEvent(name, { detail }));

/** a determinate progress bar (frac null: idle) */
export function progress(id, frac, text) {
  const p = $(id);
  p.classList.remove('busy');
  p.classList.toggle('active', frac !== null && frac < 1);
  p.querySelector('.bar').style.width = `${Math.round(100 * (frac || 0))}%`;
  p.querySelector('.ptext').textContent = text || '';
}

/** an indeterminate progress bar with a spinner, for single replies that take a while */
export function busy(id, text) {
  const p = $(id);
  p.classList.add('busy');
  const t = p.querySelector('.ptext');
  t.textContent = '';
  t.append(el('span', { class: 'spin' }), text);
}

/** "field: reason; ..." of an API error */
export const errText = (err) => (err.detail && err.detail.length
  ? err.detail.map((d) => (d.field && d.field !== 'request' ? `${d.field}: ${d.reason}` : d.reason)).join('; ') : err.message);

/** show (or clear with null) a message box */
export function message(id, text) {
  const box = $(id);
  box.hidden = !text;
  box.textContent = text || '';
}

/** mark an input invalid with its reason inline (a sibling .in-err) or clear it (reason null) */
export function markInput(input, reason) {
  input.classList.toggle('bad', !!reason);
  input.setAttribute('aria-invalid', reason ? 'true' : 'false');
  const host = input.closest('label') || input.parentElement;
  let note = host.querySelector(':scope > .in-err');
  if (reason) {
    if (!note) { note = el('span', { class: 'in-err', role: 'alert' }); host.append(note); }
    note.textContent = reason;
  } else if (note) note.remove();
}

const statusParts = {};
/** one part of the top status line (text null removes it) */
export function status(key, text) {
  if (text) statusParts[key] = text; else delete statusParts[key];
  $('#status').textContent = Object.values(statusParts).join(' · ');
}
