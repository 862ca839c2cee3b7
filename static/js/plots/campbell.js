// The Campbell diagram: natural frequencies against speed with the 1×, 2×, 3× speed lines. In this model
// M and K do not depend on speed, so the modes are horizontal lines; what matters are the crossings,
// at n = 60·f_n/k, each labelled with its mode, k and distance from the operating speed.

import { AXIS, COLORS, FAMILY, baseLayout, drawPlot, title } from './kit.js';
import { harmonics } from '../lib/schema.js';
import { DOF_LABEL, fmtPct, hzToRpm, rpmToHz } from '../lib/units.js';

/** every crossing of a mode with a speed line inside [0, maxRpm]: {mode, dof, k, rpm, hz, distance} */
export function crossings(modes, opRpm, maxRpm) {
  const out = [];
  modes.forEach((m, i) => {
    for (const k of harmonics()) {
      const rpm = hzToRpm(m.frequency_hz) / k;
      if (rpm <= maxRpm) out.push({ mode: i + 1, dof: m.dominant_dof, k, rpm, hz: m.frequency_hz, distance: (rpm - opRpm) / opRpm });
    }
  });
  return out;
}

export function plotCampbell(div, res, units, margin) {
  const opRpm = res.params.speed_rpm;
  const maxRpm = 2 * opRpm;
  const sx = (rpm) => units.freq_(rpmToHz(rpm)); // a speed on the axis (rpm, or Hz of the shaft)
  const cross = crossings(res.modes, opRpm, maxRpm);
  const U = units.freqLabel;
  const traces = res.modes.map((m, i) => ({
    type: 'scatter', mode: 'lines', x: [0, sx(maxRpm)], y: [units.freq_(m.frequency_hz), units.freq_(m.frequency_hz)], uid: `campbell-mode-${i + 1}`,
    name: `f${i + 1} (${DOF_LABEL[m.dominant_dof] || m.dominant_dof})`, line: { color: FAMILY[i % FAMILY.length], width: 1.6 },
    hovertemplate: `f${i + 1} = %{y:.4g} ${U}<extra></extra>`, meta: { x: `speed [${U}]`, y: `frequency [${U}]`, series: `f${i + 1}` },
  }));
  for (const k of harmonics()) {
    traces.push({ type: 'scatter', mode: 'lines', x: [0, sx(maxRpm)], y: [0, k * sx(maxRpm)], uid: `campbell-order-${k}`, name: `${k}× speed`,
      line: { color: '#616161', width: 1, dash: k === 1 ? 'solid' : k === 2 ? 'dash' : 'dot' }, hovertemplate: `${k}× n: %{y:.4g} ${U}<extra></extra>`,
      meta: { x: `speed [${U}]`, y: `frequency [${U}]`, series: `${k}x speed` } });
  }
  traces.push({ type: 'scatter', mode: 'markers+text', uid: 'campbell-crossings', name: 'crossings', x: cross.map((c) => sx(c.rpm)), y: cross.map((c) => units.freq_(c.hz)),
    text: cross.map((c) => `f${c.mode}·${c.k}×`), textposition: 'top left', textfont: { size: 9 }, customdata: cross.map((c) => [c.rpm, c.distance]),
    marker: { size: 7, color: cross.map((c) => (Math.abs(c.distance) < margin ? COLORS.with : '#424242')), symbol: 'circle-open', line: { width: 2 } },
    hovertemplate: `%{text}: n = %{customdata[0]:.4g} rpm, %{customdata[1]:+.1%} from the operating speed<extra></extra>`,
    meta: { x: `speed [${U}]`, y: `frequency [${U}]`, series: 'crossings' } });
  const op = sx(opRpm);
  const layout = baseLayout({
    hovermode: 'closest', uirevision: `campbell-${units.freq}`,
    xaxis: { ...AXIS, title: title(`speed ${units.freq === 'rpm' ? 'n [rpm]' : 'f = n/60 [Hz]'}`, 2), range: [0, sx(maxRpm)] },
    yaxis: { ...AXIS, title: title(`frequency [${U}]`), range: [0, Math.max(3 * sx(maxRpm) * 0.55, ...res.modes.map((m) => units.freq_(m.frequency_hz) * 1.1))] },
    shapes: [
      { type: 'rect', xref: 'x', yref: 'y domain', x0: op * (1 - margin), x1: op * (1 + margin), y0: 0, y1: 1, fillcolor: 'rgba(46,125,50,0.10)', line: { width: 0 }, layer: 'below', name: 'margin' },
      { type: 'line', xref: 'x', yref: 'y domain', x0: op, x1: op, y0: 0, y1: 1, line: { color: COLORS.op, width: 1.6 }, name: 'operating' },
    ],
    annotations: [{ xref: 'x', yref: 'y domain', x: op, y: 1, yanchor: 'bottom', text: `n = ${units.fmtFreq(opRpm / 60)} ${U} ± ${fmtPct(margin, 0).replace('+', '')}`,
      showarrow: false, font: { size: 9.5, color: COLORS.op } }],
  });
  return drawPlot(div, traces, layout);
}
