// CSV cells that a spreadsheet reads as data, never as a formula: a text cell that starts with
// = + - @, a tab or a carriage return gets a leading ' (OWASP's CSV-injection rule), and a cell with a
// comma, quote or line break is quoted. Numbers are written as numbers.

const FORMULA_START = /^[=+\-@\t\r]/;
const NEEDS_QUOTES = /[",\n\r]/;

/** one text cell, neutralised and quoted where needed */
export function textCell(value) {
  const s = String(value);
  const safe = FORMULA_START.test(s) ? `'${s}` : s;
  return NEEDS_QUOTES.test(safe) ? `"${safe.replace(/"/g, '""')}"` : safe;
}

/** one cell: a number as written by `formatNumber`, anything else as text */
export const cell = (value, formatNumber) => (typeof value === 'number' ? formatNumber(value) : textCell(value ?? ''));

/** a '#' context line as one quoted cell, so that a comma in it (a crafted link) cannot start a new cell */
export const commentLine = (text) => `"# ${String(text).replace(/[\r\n]+/g, ' ').replace(/"/g, '""')}"`;
