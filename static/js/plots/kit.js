// Plotly building blocks shared by every plot of the dashboard (colours, config, layouts, frequency
// markers, bands) and drawPlot: a full Plotly.react, or a data-only redraw when only the data changed.

/* global Plotly */
export const COLORS = { with: '#c62828', without: '#1565c0', aWith: '#424242', aWithout: '#9e9e9e', op: '#2e7d32', nat: '#8d6e63' };
export const FAMILY = ['#1565c0', '#c62828', '#2e7d32', '#6a1b9a', '#ef6c00', '#00838f', '#ad1457', '#4e342e'];
export const WINDOW_FILL = 'rgba(46,125,50,0.11)';
export const RESONANCE_FILL = 'rgba(141,110,99,0.17)';
export const LIMIT_COLOR = '#ef6c00';
export const REC_COLOR = '#6a1b9a';

export const CONFIG = {
  displaylogo: false, responsive: true,
  modeBarButtonsToRemove: ['select2d', 'lasso2d', 'autoScale2d', 'toggleSpikelines', 'hoverCompareCartesian'],
  toImageButtonOptions: { format: 'png', scale: 2 },
};

const FONT = { family: 'system-ui, -apple-system, "Segoe UI", Roboto, sans-serif', size: 10, color: '#222' };
export const AXIS = { gridcolor: '#e6e6e6', zerolinecolor: '#bdbdbd', linecolor: '#9e9e9e', mirror: true, ticks: 'outside', ticklen: 3, automargin: true,
  exponentformat: 'none', separatethousands: true }; // 15 000 µm, not 15k µm
export const title = (text, standoff = 4) => ({ text, font: { size: 10 }, standoff });

export function baseLayout(extra) {
  return {
    font: FONT, paper_bgcolor: '#fff', plot_bgcolor: '#fff',
    margin: { l: 58, r: 12, t: 26, b: 36 },
    legend: { orientation: 'h', x: 0, y: 1.0, yanchor: 'bottom', font: { size: 10 }, bgcolor: 'rgba(255,255,255,0)' },
    hovermode: 'x unified', hoverlabel: { font: { size: 10 } }, hoverdistance: -1, spikedistance: -1,
    ...extra,
  };
}

export const ax = (n) => (n === 1 ? '' : String(n));

export function line(x, y, { name, color, dash = 'solid', width = 1.4, xa = 1, ya = 1, group, show = true, meta, uid, unit = '' }) {
  return {
    type: 'scatter', mode: 'lines', x, y, name, legendgroup: group || name, showlegend: show,
    line: { color, dash, width }, xaxis: `x${ax(xa)}`, yaxis: `y${ax(ya)}`, meta, uid,
    hovertemplate: `%{y:.5g}${unit ? ` ${unit}` : ''}`,
  };
}

export function stackedLayout(n, yTitles, xTitle, revision) {
  const layout = baseLayout({ uirevision: revision, grid: { rows: n, columns: 1, subplots: [], ygap: 0.12 } });
  for (let i = 1; i <= n; i++) {
    layout.grid.subplots.push([`xy${ax(i)}`]);
    layout[`yaxis${ax(i)}`] = { ...AXIS, title: title(yTitles[i - 1]) };
  }
  layout.xaxis = { ...AXIS, title: title(xTitle, 2) };
  return layout;
}

/** shaded x-bands where flags[i] is true; each run is widened by half a grid step on both sides (clipped to the grid) */
export function bands(fHz, flags, units, xref, yref, fill, name) {
  const out = [];
  const n = fHz.length;
  const step = n > 1 ? (fHz[n - 1] - fHz[0]) / (n - 1) : 0;
  let start = null;
  for (let i = 0; i <= n; i++) {
    const on = i < n && flags[i];
    if (on && start === null) start = i;
    if (!on && start !== null) {
      const x0 = Math.max(fHz[0], fHz[start] - step / 2), x1 = Math.min(fHz[n - 1], fHz[i - 1] + step / 2);
      out.push({ type: 'rect', xref, yref, x0: units.freq_(x0), x1: units.freq_(x1), y0: 0, y1: 1, fillcolor: fill, line: { width: 0 }, layer: 'below', name });
      start = null;
    }
  }
  return out;
}

export function emptyNote(text) {
  return { text, xref: 'paper', yref: 'paper', x: 0.5, y: 0.5, showarrow: false, font: { size: 12, color: '#6a737d' } };
}

/** a figure before its first run: its (empty) traces kept, the axes hidden, a note saying what the run does */
export function placeholder(layout, text) {
  for (const k of Object.keys(layout)) if (/^[xy]axis\d*$/.test(k)) layout[k] = { ...layout[k], visible: false };
  return { ...layout, showlegend: false, shapes: [], annotations: [{ ...emptyNote(text), name: 'placeholder' }] };
}

/* ---------------------------------------------------------------- fast redraw */

const axisName = (ref) => (ref.length > 1 ? `${ref[0]}axis${ref.slice(1)}` : `${ref}axis`);
const RECONCILE_MS = 500; // after the last data-only redraw, the full figure (hover data included) follows
const HEADROOM = 0.15; // of the data's span on each side of a fast figure's axes

function extent(values) {
  let lo = Infinity, hi = -Infinity;
  for (const v of values) { if (v < lo) lo = v; if (v > hi) hi = v; }
  return [lo, hi];
}

/** the shape of a figure without its data: same shape -> a data-only redraw may do */
const shapeOf = (traces, layout) => JSON.stringify([traces.map((t) => [t.uid, t.xaxis, t.yaxis, t.name, t.line]), layout]);

/** the data's extent on every axis the traces use: {x: [lo, hi], y2: [lo, hi], ...} */
function extents(traces) {
  const ext = {};
  for (const t of traces) {
    for (const [ref, vals] of [[t.xaxis, t.x], [t.yaxis, t.y]]) {
      const [lo, hi] = extent(vals);
      const e = ext[ref] || (ext[ref] = [Infinity, -Infinity]);
      e[0] = Math.min(e[0], lo); e[1] = Math.max(e[1], hi);
    }
  }
  return ext;
}

/** do the data stay inside the drawn axes and fill at least `fill` of each? */
function fitsAxes(div, traces, fill) {
  const fl = div._fullLayout;
  return Object.entries(extents(traces)).every(([ref, [lo, hi]]) => {
    const a = fl[axisName(ref)];
    if (!a || a.type !== 'linear' || !Number.isFinite(lo) || !Number.isFinite(hi)) return false;
    const [r0, r1] = a.range;
    return lo >= r0 && hi <= r1 && hi - lo >= fill * (r1 - r0);
  });
}

/** is this x axis an abscissa (time, frequency): every trace on it ascending? */
function isAbscissa(ref, traces) {
  return ref[0] === 'x' && traces.every((t) => t.xaxis !== ref || Array.prototype.every.call(t.x, (v, i, a) => i === 0 || v >= a[i - 1]));
}

/** every axis on the data's extent with headroom (an extent starting at 0 keeps 0), so nearby data fit it;
 * an abscissa (time over one period, frequency) spans its data exactly */
function withHeadroom(layout, traces) {
  const out = { ...layout };
  for (const [ref, [lo, hi]] of Object.entries(extents(traces))) {
    if (!Number.isFinite(lo) || !Number.isFinite(hi)) continue;
    const pad = isAbscissa(ref, traces) ? 0 : HEADROOM * (hi - lo || Math.abs(hi) || 1);
    out[axisName(ref)] = { ...layout[axisName(ref)], range: [lo === 0 ? 0 : lo - pad, hi + pad] };
  }
  return out;
}

/** the drawn line of every trace, by uid (null when the figure is not drawn as expected) */
function linePaths(div) {
  const out = {};
  for (const g of div.querySelectorAll('.scatterlayer .trace')) {
    const cd = g.__data__;
    const path = g.querySelector('path.js-line');
    if (!cd || !cd[0] || !cd[0].trace || !path) return null;
    out[cd[0].trace.uid] = path;
  }
  return out;
}

/** new data into the drawn lines' paths, on the drawn axes; false when that cannot be done */
function redrawLines(div, traces) {
  const paths = linePaths(div);
  if (!paths) return false;
  const fl = div._fullLayout;
  const d = [];
  for (const t of traces) {
    const path = paths[t.uid];
    if (!path) return false;
    const xa = fl[axisName(t.xaxis)], ya = fl[axisName(t.yaxis)];
    const pts = new Array(t.x.length);
    for (let i = 0; i < t.x.length; i++) pts[i] = `${xa.l2p(t.x[i]).toFixed(2)},${ya.l2p(t.y[i]).toFixed(2)}`;
    d.push([path, `M${pts.join('L')}`]);
  }
  for (const [path, text] of d) path.setAttribute('d', text);
  traces.forEach((t, i) => { div.data[i].x = t.x; div.data[i].y = t.y; });
  return true;
}

let dragging = false;
/** while a slider is dragged, fast figures redraw their lines on the drawn axes even when the data leave them */
export function setDragging(on) { dragging = on; }

/**
 * draw a figure: Plotly.react, or with opts.fast, when only the data changed and they fit the drawn
 * axes (filling at least opts.fill of each), the lines' paths redrawn on those axes at once and the
 * full figure (hover data, line simplification) drawn once the data stop changing; a fast figure's
 * full draws give its axes some headroom
 */
export function drawPlot(div, traces, layout, { fast = false, fill = 0.5 } = {}) {
  const shape = shapeOf(traces, layout);
  clearTimeout(div._ffReconcile);
  const fits = fast && div._ffShape === shape && div.data && div.data.length === traces.length && fitsAxes(div, traces, fill);
  if (fast && div._ffShape === shape && div.data && div.data.length === traces.length && (fits || dragging) && redrawLines(div, traces)) {
    const drawn = { ...layout };
    for (const k of Object.keys(div.layout)) if (/^[xy]axis\d*$/.test(k)) drawn[k] = { ...layout[k], range: div.layout[k].range };
    div._ffReconcile = setTimeout(() => Plotly.react(div, traces, fits ? drawn : withHeadroom(layout, traces), CONFIG), RECONCILE_MS);
    return Promise.resolve(div);
  }
  div._ffShape = shape;
  return Plotly.react(div, traces, fast ? withHeadroom(layout, traces) : layout, CONFIG);
}
