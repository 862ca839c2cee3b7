// One definition per figure: Plotly {data, layout} from a figure spec of the server (GET /api/figures,
// or GET /api/schema "figures"), the API's JSON and the page's unit choices. The spec format is
// documented in app/figures/specs.py; its Python builder (figure_dict in app/figures/build.py) takes the same steps in the same order,
// so the report page, the dashboard and the PNG export draw the same figure.
//
//   import { buildFigure, specById } from '/static/js/figures.js';
//   const fig = buildFigure(spec, sources, units, options);   // -> {data, layout}
//   Plotly.react(div, fig.data, fig.layout, config);
//
// spec     one figure spec (an element of the served list; specById(list, 'fig10') picks one)
// sources  {impact?, steady?, transient?, sweep?, study?} in the API's shapes and units (mm, rad, N, N·m, s, Hz):
//          impact = POST /api/solve "period" ({t_s, Fx_N, Fy_N, M1_N_m}); steady = the same "period"
//          ({t_s, with_impact: {x1_mm, ..., phi_rad}, without_impact}); transient = /api/time's transient
//          lines concatenated; sweep = {f_hz, with_impact, without_impact, natural_frequencies_hz,
//          operating_frequency_hz}; study = {members: [{value, sweep}], baseline?: {value, sweep}, label?, unit?,
//          operating_frequency_hz?}; campbell = POST /api/solve design_checks.campbell. A series is an array
//          on the source's abscissa or {x: [...], y: [...]}.
//          A trace whose data is missing is left out.
// units    {len: 'mm'|'um', freq: 'Hz'|'rpm', amp: '0pk'|'pp', time: 's'|'ms'}; a units.js Units object works.
// options  {compare: case A's sources (drawn first, grey, "A · " names), title: true|false (default true),
//          xRange: [lo, hi] in s or Hz for the time/frequency axes, revision: Plotly uirevision}

const ABSCISSA = { time: 't_s', frequency: 'f_hz' };

/** the spec with this id in a served list (an Error naming the known ids otherwise) */
export function specById(specs, id) {
  const spec = specs.find((s) => s.id === id);
  if (!spec) throw new Error(`no figure ${id}; known: ${specs.map((s) => s.id).join(', ')}`);
  return spec;
}

/** [factor from the API's unit, display unit] of an axis under the unit choices: the axis carries its
 *  conversions (the server's presentation table): the toggle it follows, {choice: [factor, label]} or a
 *  fixed [factor, label], and the 0-peak / peak-to-peak factors of an amplitude */
export function unitOf(axis, units) {
  if (axis.unit) return [1, axis.unit];
  let [factor, unit] = axis.toggle ? axis.shown[units[axis.toggle]] || Object.values(axis.shown)[0] : axis.shown;
  if (axis.amplitude_factor) factor *= axis.amplitude_factor[units.amp];
  return [factor, unit];
}

/** the quantity, its symbol and the unit in brackets: "frequency f [Hz]", "speed n [rpm]", "x₁ amplitude 0-pk [mm]" */
export function axisTitle(axis, units) {
  const [, unit] = unitOf(axis, units);
  if (axis.quantity === 'amplitude') return `${axis.label} amplitude ${units.amp === 'pp' ? 'p-p' : '0-pk'} [${unit}]`;
  if (unit === 'rpm') return `${axis.rpm_name} [${unit}]`;
  return `${[axis.name, axis.label].filter(Boolean).join(' ')} [${unit}]`;
}

/** 6 significant digits (Python: format_value) */
export const formatValue = (v) => String(Number(Number(v).toPrecision(6)));

function memberLabel(spec, source, value) {
  if (typeof value === 'string') return value; // a member named by text (a sensor, a channel)
  const study = spec.study || {};
  const label = 'label' in source ? source.label : ('label' in study ? study.label : 'value');
  const unit = 'unit' in source ? source.unit : ('unit' in study ? study.unit : '');
  return `${label} = ${formatValue(value)}${unit ? ` ${unit}` : ''}`;
}

/** [object holding the series, study member value] for each line the trace draws */
function frames(source, trace) {
  if (!source) return [];
  if (trace.members === 'each') return (source.members || []).filter((m) => m.sweep).map((m) => [m.sweep, m.value]);
  if (trace.members === 'baseline') {
    const base = source.baseline;
    return base && base.sweep ? [[base.sweep, base.value]] : [];
  }
  if (trace.rows) {
    const rows = source[trace.rows] || [];
    return rows.length ? [[Object.fromEntries(Object.keys(rows[0]).map((k) => [k, rows.map((r) => r[k])])), null]] : [];
  }
  return [[source, null]];
}

function series(frame, kase, key) {
  const holder = kase ? frame[kase] : frame;
  return holder && holder[key] !== undefined ? holder[key] : null;
}

function summed(parts) {
  let out = Array.from(parts[0]);
  for (const part of parts.slice(1)) out = out.map((a, i) => a + part[i]);
  return out;
}

function xyOf(frame, trace, abscissa) {
  const ys = trace.y.map((k) => series(frame, trace.case, k));
  if (ys.some((y) => y === null)) return null;
  if (trace.x) {
    const xs = trace.x.map((k) => series(frame, trace.case, k));
    return xs.some((x) => x === null) ? null : [summed(xs), summed(ys)];
  }
  if (!Array.isArray(ys[0])) return [Array.from(ys[0].x), Array.from(ys[0].y)];
  const x = abscissa ? frame[abscissa] : undefined;
  return x === undefined || x === null ? null : [Array.from(x), summed(ys)];
}

const scaled = (values, factor) => (factor === 1 ? Array.from(values) : values.map((v) => v * factor));
const unitInterval = (v) => Math.min(1, Math.max(0, Math.round(v * 1e6) / 1e6));
const axisSuffix = (i) => (i === 0 ? '' : String(i + 1));

/** [x domain, y domain] of panel `index` (row-major) in the figure's grid */
export function panelDomains(grid, index) {
  const rows = grid.rows, cols = grid.columns;
  const row = Math.floor(index / cols), col = index % cols;
  const widths = grid.column_widths || Array(cols).fill(1);
  const total = widths.reduce((s, w) => s + w, 0);
  const usableW = 1 - grid.horizontal_gap * (cols - 1);
  const x0 = widths.slice(0, col).reduce((s, w) => s + w, 0) / total * usableW + col * grid.horizontal_gap;
  const height = (1 - grid.vertical_gap * (rows - 1)) / rows;
  const y1 = 1 - row * (height + grid.vertical_gap);
  return [[unitInterval(x0), unitInterval(x0 + widths[col] / total * usableW)], [unitInterval(y1 - height), unitInterval(y1)]];
}

function lineStyle(trace, member, compare) {
  if (compare) return { ...trace.compare_style };
  if (trace.palette) return { ...trace.style, color: trace.palette[member % trace.palette.length] };
  return { ...trace.style };
}

/** the Plotly traces of one panel (case A's when `compare`: named "A · ...", uid "A-...") */
function traceDicts(spec, pIndex, panel, sources, units, compare) {
  const [fx] = unitOf(panel.x, units);
  const [fy] = unitOf(panel.y, units);
  const a = axisSuffix(pIndex);
  const metaX = axisTitle(panel.x, units), metaY = axisTitle(panel.y, units);
  const out = [];
  panel.traces.forEach((trace, tIndex) => {
    const source = sources[trace.source];
    frames(source, trace).forEach(([frame, value], k) => {
      const xy = xyOf(frame, trace, ABSCISSA[panel.x.quantity]);
      if (!xy) return;
      let name = value === null ? trace.name : trace.name.replace('{member}', memberLabel(spec, source, value));
      let uid = `${spec.id}-${pIndex}-${tIndex}` + (trace.members === 'each' ? `-${k}` : '');
      if (compare) { name = `A · ${name}`; uid = `A-${uid}`; }
      out.push({ type: 'scatter', mode: 'lines', x: scaled(xy[0], fx), y: scaled(xy[1], fy),
        name, legendgroup: name, line: lineStyle(trace, k, compare),
        xaxis: `x${a}`, yaxis: `y${a}`, uid,
        meta: { x: metaX, y: metaY, series: name }, hovertemplate: '%{y:.5g}' });
      if (trace.points) Object.assign(out[out.length - 1], points(trace, frame, compare, metaX));
    });
  });
  return out;
}

/** labelled markers instead of a line, in the flagged colour where the frame's flag is set; a label the
 * frame's `shown` field leaves out is only in the hover */
function points(trace, frame, compare, metaX) {
  const p = trace.points;
  const colors = frame[p.flag].map((flag) => (compare ? trace.compare_style.color : p.colors[flag ? 1 : 0]));
  const labels = Array.from(frame[p.text]);
  const shown = (p.shown && frame[p.shown]) || labels.map(() => true); // a source without the field: every label
  return { mode: 'markers+text', text: labels.map((t, i) => (shown[i] ? t : '')), customdata: labels,
    textposition: 'top left', textfont: { size: 9 },
    marker: { symbol: p.symbol, size: p.size, line: { width: p.line_width }, color: colors },
    hovertemplate: `%{customdata}<br>${metaX}: %{x:.5g}<extra></extra>` };
}

/** the frequency span [Hz] the panel shows: the requested range, else the source's f_hz, else the markers' */
function markerSpan(source, lines, xRange) {
  if (xRange) return xRange[1] - xRange[0];
  const f = source.f_hz && source.f_hz.length ? source.f_hz : lines.map((l) => l[1]);
  return f.length > 1 ? f.reduce((a, b) => Math.max(a, b)) - f.reduce((a, b) => Math.min(a, b)) : 1.0;
}

/** per sorted marker, the row of its label: the first row whose last label is at least the spec's
 * marker_labels.gap of the span away (closer labels would overlap); rows beyond the last (marker_labels.rows) alternate */
function labelLevels(freqs, span, { gap, rows }) {
  const last = [];
  return freqs.map((f, i) => {
    let level = last.findIndex((g) => Math.abs(f - g) >= gap * span);
    if (level < 0) level = last.length < rows ? last.length : i % rows;
    last[level] = f;
    return level;
  });
}

/** shapes and their labels (annotations): the margin band, the vertical lines at the natural frequencies /
 * operating speed, the horizontal lines at the natural frequencies */
function markers(spec, pIndex, panel, sources, units, xRange) {
  if (!panel.markers.length || !panel.traces.length) return [[], []];
  const source = sources[panel.traces[0].source] || {};
  const a = axisSuffix(pIndex);
  const band = marginBand(spec, panel, source, units, a);
  const lines = verticalMarkers(spec, panel, source, units, a, xRange);
  const levels = frequencyLevels(spec, panel, source, units, a);
  return [[...band[0], ...lines[0], ...levels[0]], [...band[1], ...lines[1], ...levels[1]]];
}

const given = (v) => v !== undefined && v !== null;

/** the shaded bands n·(1 ± margin) around the operating speed: the fail threshold's and, wider, the pass
 * threshold's (resonance_pass_margin, where given); each labelled "±10 %" inside its top right (app/figures/build.py) */
function marginBand(spec, panel, source, units, a) {
  const fHz = source.operating_frequency_hz, margin = source.resonance_margin;
  if (!panel.markers.includes('margin_band') || !given(fHz) || !given(margin)) return [[], []];
  const [fx] = unitOf(panel.x, units);
  const style = spec.marker_styles.margin_band;
  const margins = [margin, ...[source.resonance_pass_margin].filter((m) => given(m) && m > margin)];
  const shapes = [], notes = [];
  margins.forEach((m, row) => {
    const x0 = fHz * (1 - m) * fx, x1 = fHz * (1 + m) * fx;
    shapes.push({ type: 'rect', xref: `x${a}`, yref: `y${a} domain`, x0, x1, y0: 0, y1: 1,
      fillcolor: style.fill, line: { width: 0 }, layer: 'below' });
    notes.push({ text: `±${formatValue(100 * m)} %`, xref: `x${a}`, yref: `y${a} domain`, x: x1, y: 1 - spec.margin_label_step * row,
      xanchor: 'left', yanchor: 'top', showarrow: false, font: { size: 9, color: style.color } });
  });
  return [shapes, notes];
}

/** horizontal lines at the natural frequencies, labelled "f1 (x₁)" at the right edge; labels of levels closer
 * than marker_labels.gap of the frequency range are moved left, row by row */
function frequencyLevels(spec, panel, source, units, a) {
  const freqs = source.natural_frequencies_hz || [];
  if (!panel.markers.includes('natural_frequency_levels') || !freqs.length) return [[], []];
  const [fy] = unitOf(panel.y, units);
  const style = spec.marker_styles.natural_frequency_levels;
  const dofs = source.dominant_dofs || [];
  const span = source.frequency_range_hz || [Math.min(...freqs), Math.max(...freqs)];
  const levels = labelLevels(freqs, span[1] - span[0], spec.marker_labels);
  const shapes = [], notes = [];
  freqs.forEach((fHz, k) => {
    const y = fHz * fy;
    const text = `f${k + 1}` + (k < dofs.length ? ` (${spec.dof_symbols[dofs[k]]})` : '');
    shapes.push({ type: 'line', xref: `x${a} domain`, yref: `y${a}`, x0: 0, x1: 1, y0: y, y1: y, line: { ...style } });
    notes.push({ text, xref: `x${a} domain`, yref: `y${a}`, x: 1, y, xanchor: 'right', yanchor: 'bottom',
      xshift: -spec.level_label_shift_px * levels[k], bgcolor: spec.marker_labels.background, showarrow: false,
      font: { size: 9, color: style.color } });
  });
  return [shapes, notes];
}

/** vertical lines at the natural frequencies / operating speed, their labels staggered in rows */
function verticalMarkers(spec, panel, source, units, a, xRange) {
  const [fx] = unitOf(panel.x, units);
  const lines = [];
  if (panel.markers.includes('natural_frequencies')) {
    (source.natural_frequencies_hz || []).forEach((f, k) => lines.push(['natural_frequencies', f, `f${k + 1}`]));
  }
  if (panel.markers.includes('operating_speed') && source.operating_frequency_hz !== undefined && source.operating_frequency_hz !== null) {
    lines.push(['operating_speed', source.operating_frequency_hz, 'n']);
  }
  lines.sort((p, q) => p[1] - q[1]);
  const levels = labelLevels(lines.map((l) => l[1]), markerSpan(source, lines, xRange), spec.marker_labels);
  const shapes = [], notes = [];
  lines.forEach(([kind, fHz, text], i) => {
    const style = spec.marker_styles[kind];
    const x = fHz * fx;
    shapes.push({ type: 'line', xref: `x${a}`, yref: `y${a} domain`, x0: x, x1: x, y0: 0, y1: 1, line: { ...style } });
    notes.push({ text, xref: `x${a}`, yref: `y${a} domain`, x, y: 1, yanchor: levels[i] ? 'top' : 'bottom',
      bgcolor: spec.marker_labels.background, showarrow: false, font: { size: 9, color: style.color } });
  });
  return [shapes, notes];
}

/** Plotly {data, layout} of `spec` from API-shaped `sources` (see the header for the arguments) */
export function buildFigure(spec, sources, units = spec.default_units, options = {}) {
  const u = { ...spec.default_units };
  for (const k of Object.keys(spec.default_units)) if (units && units[k] !== undefined) u[k] = units[k];
  const { compare = null, title = true, xRange = null, revision = null } = options;
  const layout = { ...spec.layout, height: spec.size.height, annotations: [], shapes: [] };
  layout.margin = { ...spec.layout.margin };
  if (title) {
    const number = spec.paper_figure ? `Fig. ${spec.paper_figure} — ` : '';
    layout.title = { text: number + spec.title, x: 0.01, xanchor: 'left' };
    layout.margin.t = spec.title_margin_top;
  }
  if (revision !== null) layout.uirevision = revision;
  let data = [];
  spec.panels.forEach((panel, i) => {
    if (compare) data = data.concat(traceDicts(spec, i, panel, compare, u, true));
    data = data.concat(traceDicts(spec, i, panel, sources || {}, u, false));
    const a = axisSuffix(i);
    const [xDom, yDom] = panelDomains(spec.grid, i);
    const xAxis = { ...spec.axis, domain: xDom, anchor: `y${a}`, title: { text: axisTitle(panel.x, u) } };
    const yAxis = { ...spec.axis, domain: yDom, anchor: `x${a}`, title: { text: axisTitle(panel.y, u) } };
    for (const [axis, specAxis] of [[xAxis, panel.x], [yAxis, panel.y]]) {
      if (specAxis.rangemode) axis.rangemode = specAxis.rangemode;
    }
    if (xRange && panel.x.quantity in ABSCISSA) {
      const [fx] = unitOf(panel.x, u);
      xAxis.range = [xRange[0] * fx, xRange[1] * fx];
    }
    if (panel.log_y) Object.assign(yAxis, { type: 'log', exponentformat: 'power', dtick: 1 });
    if (panel.equal_aspect) Object.assign(yAxis, { scaleanchor: `x${a}`, scaleratio: 1 });
    layout[`xaxis${a}`] = xAxis;
    layout[`yaxis${a}`] = yAxis;
    if (panel.title) {
      layout.annotations.push({ text: panel.title, xref: `x${a} domain`, yref: `y${a} domain`, ...spec.panel_title });
    }
    const [shapes, notes] = markers(spec, i, panel, sources || {}, u, xRange);
    layout.shapes.push(...shapes);
    layout.annotations.push(...notes);
  });
  const seen = new Set();
  for (const trace of data) {
    trace.showlegend = !seen.has(trace.name);
    seen.add(trace.name);
  }
  return { data, layout };
}
