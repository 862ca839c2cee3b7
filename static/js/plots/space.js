// Design-space plots: the map of one metric over two grid fields and the Monte Carlo histograms.

import { AXIS, FAMILY, LIMIT_COLOR, ax, baseLayout, drawPlot, emptyNote } from './kit.js';

const MAP_SCALE = [[0, '#0d0887'], [0.25, '#6a00a8'], [0.5, '#b12a90'], [0.75, '#e16462'], [1, '#fca636']];

/**
 * a map of one metric over two grid fields: heatmap (display units), the user's limit as a contour line,
 * the cells that miss the limit veiled, the opened cell marked; map = {x, y, z, xTitle, yTitle, info, limit, veil, selected}
 */
export function plotSpaceMap(div, map) {
  if (!map) {
    const layout = baseLayout({ xaxis: { ...AXIS, visible: false }, yaxis: { ...AXIS, visible: false }, annotations: [emptyNote('Choose two fields and their ranges, then run the study.')] });
    return drawPlot(div, [], layout);
  }
  const { x, y, z, info } = map;
  const unit = info.unit ? ` [${info.unit}]` : '';
  const traces = [{
    type: 'heatmap', x, y, z, uid: 'space-map', name: info.short, colorscale: MAP_SCALE, zsmooth: false, hoverongaps: false,
    colorbar: { title: { text: `${info.short}${unit}`, side: 'right', font: { size: 10 } }, thickness: 12, len: 0.9, outlinewidth: 0, tickfont: { size: 9 } },
    hovertemplate: `${map.xTitle} = %{x:.5g}<br>${map.yTitle} = %{y:.5g}<br>${info.short} = %{z:.5g}${unit}<extra>click: open this scenario</extra>`,
    meta: { x: map.xTitle, y: map.yTitle, series: info.label },
  }];
  if (map.veil) {
    traces.push({ type: 'heatmap', x, y, z: map.veil, uid: 'space-veil', showscale: false, hoverinfo: 'skip', zmin: 0, zmax: 1,
      colorscale: [[0, 'rgba(255,255,255,0)'], [1, 'rgba(255,255,255,0.55)']], zsmooth: false, name: 'misses the limit' });
  }
  if (map.limit) {
    const L = map.limit.value;
    traces.push({ type: 'contour', x, y, z, uid: 'space-limit', name: `limit ${map.limit.text}`, showscale: false, hoverinfo: 'skip',
      autocontour: false, contours: { start: L, end: L, size: Math.abs(L) || 1, coloring: 'lines', showlabels: true,
        labelfont: { size: 10, color: '#fff' }, labelformat: '.4g' },
      colorscale: [[0, '#ffffff'], [1, '#ffffff']], line: { width: 2.6, smoothing: 0.6 }, connectgaps: false });
  }
  if (map.selected) {
    traces.push({ type: 'scatter', mode: 'markers', x: [map.selected.x], y: [map.selected.y], uid: 'space-sel', name: 'opened scenario', hoverinfo: 'skip',
      marker: { symbol: 'circle-open', size: 16, color: '#00e5ff', line: { width: 2.5, color: '#00e5ff' } }, showlegend: false });
  }
  const layout = baseLayout({
    hovermode: 'closest', uirevision: map.revision, showlegend: false,
    xaxis: { ...AXIS, title: { text: map.xTitle, font: { size: 10 }, standoff: 2 }, showgrid: false },
    yaxis: { ...AXIS, title: { text: map.yTitle, font: { size: 10 }, standoff: 4 }, showgrid: false },
    margin: { l: 64, r: 12, t: 28, b: 40 },
    annotations: map.note ? [{ text: map.note, xref: 'paper', yref: 'paper', x: 0, y: 1.01, xanchor: 'left', yanchor: 'bottom', showarrow: false, font: { size: 10.5, color: '#3b4452' } }] : [],
  });
  return drawPlot(div, traces, layout);
}

/** histograms of up to four metrics (display units) with the limit and P5 / P50 / P95 marked; hists = [{info, values, limit, pct}] */
export function plotSpaceHist(div, hists, revision) {
  if (!hists || !hists.length) {
    const layout = baseLayout({ xaxis: { ...AXIS, visible: false }, yaxis: { ...AXIS, visible: false }, annotations: [emptyNote('Choose the fields and their spread, then run the Monte Carlo study.')] });
    return drawPlot(div, [], layout);
  }
  const n = hists.length;
  const cols = n === 1 ? 1 : 2;
  const rows = Math.ceil(n / cols);
  const layout = baseLayout({ uirevision: revision, hovermode: 'closest', showlegend: false, bargap: 0.04,
    grid: { rows, columns: cols, pattern: 'independent', xgap: 0.1, ygap: 0.28 }, shapes: [], annotations: [] });
  const traces = [];
  hists.forEach((h, i) => {
    const k = i + 1;
    const unit = h.info.unit ? ` [${h.info.unit}]` : '';
    traces.push({ type: 'histogram', x: h.values, xaxis: `x${ax(k)}`, yaxis: `y${ax(k)}`, uid: `space-hist-${h.info.name}`, name: h.info.short,
      nbinsx: 30, marker: { color: FAMILY[i % FAMILY.length], opacity: 0.78, line: { color: '#fff', width: 0.5 } },
      hovertemplate: `${h.info.short} %{x}${unit}<br>%{y} samples<extra></extra>`, meta: { x: `${h.info.short}${unit}`, y: 'samples', series: h.info.label } });
    layout[`xaxis${ax(k)}`] = { ...AXIS, title: { text: `${h.info.label}${unit}`, font: { size: 10 }, standoff: 2 } };
    layout[`yaxis${ax(k)}`] = { ...AXIS, title: { text: i % cols === 0 ? 'samples' : '', font: { size: 10 }, standoff: 4 } };
    const vline = (xv, color, dash, width, label) => {
      layout.shapes.push({ type: 'line', xref: `x${ax(k)}`, yref: `y${ax(k)} domain`, x0: xv, x1: xv, y0: 0, y1: 1, line: { color, dash, width } });
      if (label) layout.annotations.push({ text: label, xref: `x${ax(k)}`, yref: `y${ax(k)} domain`, x: xv, y: 1, yanchor: 'bottom', showarrow: false, font: { size: 9, color } });
    };
    if (h.pct) {
      for (const [p, dash] of [['p5', 'dot'], ['p50', 'dash'], ['p95', 'dot']]) if (h.pct[p] !== null && h.pct[p] !== undefined) vline(h.pct[p], '#424242', dash, 1, p === 'p50' ? 'P50' : p.toUpperCase());
    }
    if (h.limit) vline(h.limit.value, LIMIT_COLOR, 'solid', 2, `limit ${h.limit.text}`);
  });
  return drawPlot(div, traces, layout);
}
