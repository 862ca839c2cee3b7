// Inputs of the tabs: numbers read and checked against the schema's request bounds (in the unit
// shown), the reason shown inline, and Run/Apply buttons disabled while an input is invalid.

import { $, markInput } from './dom.js';
import { rangeError } from './schema.js';
import { fmtNum } from './units.js';

/**
 * the number in an input (null when invalid; the input shows why): meta = a request field's
 * {min, max, exclusive_*}, toShown converts its bounds to the unit of the input
 */
export function readNumber(sel, meta, { toShown = (x) => x, integer = false } = {}) {
  const input = typeof sel === 'string' ? $(sel) : sel;
  const text = input.value.trim().replace(',', '.');
  const v = Number(text);
  const reason = text === '' ? 'a value is required' : !Number.isFinite(v) ? `“${input.value}” is not a number`
    : integer && !Number.isInteger(v) ? 'must be a whole number' : meta ? rangeError(meta, v, toShown) : null;
  markInput(input, reason);
  return reason ? null : v;
}

/** an input marked with a reason (or cleared) */
export const flag = (sel, reason) => markInput(typeof sel === 'string' ? $(sel) : sel, reason);

/** "from < to" of two inputs already read; marks the second */
export function ordered(lo, hi, selHi, what = 'must be above the lower bound') {
  if (lo === null || hi === null) return false;
  if (hi > lo) return true;
  flag(selHi, `${what} (${fmtNum(lo, 6)})`);
  return false;
}

/** a Run / Apply button enabled only when its inputs are valid; the reason as its tooltip */
export function runnable(sel, ok, reason = 'fix the marked inputs first') {
  const b = $(sel);
  b.disabled = !ok;
  b.dataset.invalid = ok ? '' : '1';
  b.title = ok ? (b.dataset.title || b.title) : reason;
  if (!b.dataset.title && ok) b.dataset.title = b.title;
}

/** set an input's value only when it differs (keeps the caret of a focused box) */
export function setValue(sel, v) {
  const input = $(sel);
  const text = typeof v === 'number' ? fmtNum(v, 6) : v === null || v === undefined ? '' : String(v);
  if (input.value !== text) input.value = text;
}
