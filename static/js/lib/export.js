// Exports: CSV of the series a plot shows, JSON of scenario + results, PNG of a plot; every file saved through download().

/* global Plotly */

/** save text as a file (the object URL is released after the click) */
export function download(name, text, type = 'text/csv') {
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

const q = (s) => (/[",\n]/.test(s) ? `"${s.replace(/"/g, '""')}"` : s);
const sameArray = (a, b) => a && b && a.length === b.length && a.every((v, i) => v === b[i]);

/** the plotted series of a Plotly graph div as CSV columns; an x column is shared by consecutive traces with the same x */
export function plotCSV(gd) {
  const cols = [];
  let lastX = null;
  for (const t of gd.data || []) {
    const meta = t.meta || {};
    const x = Array.from(t.x || []);
    if (!sameArray(x, lastX)) {
      cols.push({ head: meta.x || 'x', values: x });
      lastX = x;
    }
    cols.push({ head: `${meta.series || t.name} · ${meta.y || 'y'}`, values: Array.from(t.y || []) });
  }
  const n = Math.max(0, ...cols.map((c) => c.values.length));
  const lines = [cols.map((c) => q(c.head)).join(',')];
  for (let i = 0; i < n; i++) lines.push(cols.map((c) => (i < c.values.length ? String(c.values[i]) : '')).join(','));
  return lines.join('\n') + '\n';
}

export function downloadCSV(gd, name) { download(`${name}.csv`, plotCSV(gd), 'text/csv'); }

export function downloadJSON(obj, name) { download(`${name}.json`, JSON.stringify(obj, null, 1), 'application/json'); }

export function downloadPNG(gd, name) {
  return Plotly.downloadImage(gd, { format: 'png', filename: name, scale: 2, width: gd.clientWidth || 900, height: gd.clientHeight || 600 });
}
