// Exports: CSV of the series a plot shows, JSON of scenario + results, PNG of a plot with a title and
// caption. Every CSV starts with '#' lines naming the preset, the changed inputs, the page's link and
// the units shown (length, 0-pk or p-p); values are written with 6 significant digits.

/* global Plotly */
import { S, units } from './store.js';
import { presetParams } from './app.js';
import { paramDiff } from './view.js';
import { fmtExport, fmtNum } from './units.js';
import { cell, commentLine, textCell } from './csv.js';

/** save text as a file (the object URL is released after the click) */
function save(name, text, type) {
  const blob = new Blob([text], { type });
  const url = URL.createObjectURL(blob);
  const a = document.createElement('a');
  a.href = url;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 5000);
}

const changedText = () => Object.entries(paramDiff(S.state.params, presetParams())).map(([k, v]) => `${k}=${typeof v === 'number' ? fmtNum(v, 6) : v}`).join('; ') || 'none';

/** what every export says about itself: the preset, the changed inputs, the link, the units */
export function context() {
  const u = units();
  return [`preset: ${S.state.preset}`, `changed inputs: ${changedText()}`, `link: ${location.href}`,
    `units: lengths in ${u.lenLabel}, amplitudes ${u.ampLabel} (${u.ampShort}), frequencies in ${u.freqLabel}`];
}

/** a CSV file: the context lines, then the table */
export function download(name, text) {
  save(name, context().map(commentLine).join('\n') + '\n' + text, 'text/csv');
}

const q = textCell;
const sameArray = (a, b) => a && b && a.length === b.length && a.every((v, i) => v === b[i]);

/**
 * the plotted series of a Plotly graph div as CSV columns; an x column is shared by consecutive traces with the
 * same x, and named after its first series when another x column has the same quantity (each head once)
 */
export function plotCSV(gd) {
  const cols = [];
  let lastX = null;
  for (const t of gd.data || []) {
    const meta = t.meta || {};
    const x = Array.from(t.x || []);
    const series = meta.series || t.name;
    if (!sameArray(x, lastX)) {
      cols.push({ head: meta.x || 'x', values: x, series });
      lastX = x;
    }
    cols.push({ head: `${series} · ${meta.y || 'y'}`, values: Array.from(t.y || []) });
  }
  const count = (h) => cols.filter((c) => c.head === h).length;
  for (const c of cols.filter((k) => k.series && count(k.head) > 1)) c.head = `${c.series} · ${c.head}`;
  const n = Math.max(0, ...cols.map((c) => c.values.length));
  const lines = [cols.map((c) => q(c.head)).join(',')];
  for (let i = 0; i < n; i++) lines.push(cols.map((c) => (i < c.values.length ? cell(c.values[i], fmtExport) : '')).join(','));
  return lines.join('\n') + '\n';
}

export function downloadCSV(gd, name) { download(`${name}.csv`, plotCSV(gd)); }

/** a column of an exported table: the quantity and its unit, named once in the head as "quantity [unit]" */
export const col = (name, unit = '') => ({ name, unit });

/**
 * tables as CSV, each [{title, columns, rows}]: a '# title' line, the head (one "quantity [unit]" per column),
 * then the rows, values at 6 significant digits; every table of the dashboard is exported through here
 */
export function tablesCSV(tables) {
  const head = (c) => q(c.unit && c.unit !== '–' && c.unit !== '-' ? `${c.name} [${c.unit}]` : c.name);
  return tables.map(({ title, columns, rows }) => [...(title ? [`# ${title}`] : []), columns.map(head).join(','),
    ...rows.map((r) => r.map((v) => cell(v, fmtExport)).join(','))].join('\n')).join('\n') + '\n';
}

/** why an export button gave no file, said next to it (and cleared by its next export) */
export function explain(button, text) {
  const tools = button.closest('.card-tools') || button.parentElement;
  let msg = tools.querySelector('.tool-msg');
  if (!msg) {
    msg = Object.assign(document.createElement('span'), { className: 'tool-msg' });
    msg.setAttribute('role', 'status');
    tools.prepend(msg);
  }
  msg.textContent = text;
  msg.hidden = !text;
}

/**
 * wire a table export button: tables() gives the tables in the units shown, or a string saying why there is
 * nothing to export yet (shown next to the button); name: the file's name (without .csv), or a function giving it
 */
export function tableButton(button, name, tables) {
  button.addEventListener('click', () => {
    const t = tables();
    explain(button, typeof t === 'string' ? t : '');
    if (typeof t !== 'string') download(`${typeof name === 'function' ? name() : name}.csv`, tablesCSV(t));
  });
}

export const NOTHING_PLOTTED = 'nothing plotted yet: compute or run first';

/** wire a plot's CSV button: the plotted series, or why there are none yet */
export function plotButton(button, gd, name, missing = NOTHING_PLOTTED) {
  button.addEventListener('click', () => {
    const has = gd.data && gd.data.some((t) => t.x && t.x.length);
    explain(button, has ? '' : missing);
    if (has) downloadCSV(gd, name);
  });
}

export function downloadJSON(obj, name) { save(`${name}.json`, JSON.stringify(obj, null, 1), 'application/json'); }

const PNG_TITLE_PX = 13, PNG_FOOTER_FONT_PX = 9, PNG_FOOTER_LINE_PX = 12, PNG_HEADER_PX = 34;
const CHAR_EM = 0.56; // a character's mean width in em of the sans-serif font (a line of the title fits the width)

/** the words of `text` in lines of at most `chars` characters, joined by <br> (Plotly does not wrap a title);
 * a longer word (a link) is cut into pieces of `chars` */
export function wrapped(text, chars) {
  const lines = [];
  const pieces = (w) => (w.length <= chars ? [w] : w.match(new RegExp(`.{1,${chars}}`, 'g')));
  for (const word of String(text).split(/\s+/).filter(Boolean).flatMap(pieces)) {
    const last = lines.length ? lines[lines.length - 1] : null;
    if (last !== null && (last + ' ' + word).length <= chars) lines[lines.length - 1] = last + ' ' + word;
    else lines.push(word);
  }
  return lines.join('<br>');
}

/** the layout of a plot's PNG: the card's title on top (wrapped to the width; Plotly anchors a title of
 * several lines by its first, so it moves down by the others), the legend where it was
 * under the axes and the context lines below it (the image grows by their height) */
export function pngLayout(gd, heading) {
  const width = gd.clientWidth || 900;
  const margin = { ...(gd.layout.margin || {}) };
  const title = wrapped(heading, Math.floor((width - 24) / (CHAR_EM * PNG_TITLE_PX)));
  const moreLines = (title.split('<br>').length - 1) * (PNG_TITLE_PX + 4);
  const extraTop = PNG_HEADER_PX + moreLines;
  const footerChars = Math.floor((width - (margin.l || 64) - 12) / (CHAR_EM * PNG_FOOTER_FONT_PX)); // from the plot's left edge
  const footer = context().map((line) => wrapped(line, footerChars)).join('<br>');
  const footerPx = PNG_FOOTER_LINE_PX * footer.split('<br>').length + 28;
  const height = (gd.clientHeight || 600) + extraTop + footerPx;
  const legend = { ...(gd.layout.legend || {}), yref: 'container', y: footerPx / height, yanchor: 'bottom' };
  return { ...gd.layout, width, height, legend,
    title: { text: title, x: 0.01, xanchor: 'left', yref: 'container', y: 1 - (10 + moreLines) / height, yanchor: 'top', font: { size: PNG_TITLE_PX } },
    margin: { ...margin, t: (margin.t || 30) + extraTop, b: (margin.b || 40) + footerPx },
    annotations: [...(gd.layout.annotations || []), { text: footer, name: 'png-footer', xref: 'paper', yref: 'paper',
      x: 0, y: 0, xanchor: 'left', yanchor: 'top', yshift: -((margin.b || 40) + 6), showarrow: false, align: 'left',
      font: { size: PNG_FOOTER_FONT_PX, color: '#3b4452' } }] };
}

/** a PNG of the plot with its card's title above and the context as caption below */
export async function downloadPNG(gd, name, heading) {
  const layout = pngLayout(gd, heading);
  const { width, height } = layout;
  const div = document.createElement('div');
  div.style.cssText = `position: fixed; left: -10000px; top: 0; width: ${width}px; height: ${height}px`;
  document.body.append(div);
  try {
    await Plotly.newPlot(div, gd.data, layout, { staticPlot: true });
    await Plotly.downloadImage(div, { format: 'png', filename: name, scale: 2, width, height });
  } finally {
    Plotly.purge(div);
    div.remove();
  }
}
