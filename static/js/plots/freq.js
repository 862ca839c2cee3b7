// Plots over frequency or speed beyond the paper's figures: the operating window and the run-up.

import { AXIS, COLORS, LIMIT_COLOR, REC_COLOR, RESONANCE_FILL, WINDOW_FILL, ax, bands, baseLayout, drawPlot, line, placeholder, stackedLayout, title } from './kit.js';
import { DOFS, DOF_LABEL, hzToRpm, kN, rpmToHz, seriesKey } from '../lib/units.js';

/** operating window: main-frame amplitude along the excitation line and relative amplitude vs speed, limits, window, resonance zones */
export function plotWindow(div, win, units, limits, opHz) {
  const f = (win && win.f_hz) || [];
  const x = f.map((v) => units.freq_(v));
  const L = units.lenLabel;
  const q = units.ampShort;
  const amp = (v) => units.lenAmpl(v);
  const xl = `${units.freqSym} [${units.freqLabel}]`;
  const traces = [
    { ...line(x, (win ? win.main_amplitude_mm : []).map(amp), { name: 'A, main frame along the excitation line (with impact)', color: COLORS.without, width: 1.7, ya: 1, unit: L,
      meta: { x: xl, y: `A ${q} [${L}]`, series: 'main frame A' }, uid: 'window-main' }), mode: 'lines+markers', marker: { size: 3 } },
    { ...line(x, (win ? win.relative_amplitude_mm : []).map(amp), { name: 'max(x₂, y₂), floating frame relative (with impact)', color: COLORS.with, width: 1.7, ya: 2, unit: L,
      meta: { x: xl, y: `max(x2, y2) ${q} [${L}]`, series: 'relative amplitude' }, uid: 'window-rel' }), mode: 'lines+markers', marker: { size: 3 } },
  ];
  const layout = stackedLayout(2, [`A ${q} [${L}]`, `max(x₂, y₂) ${q} [${L}]`], units.freqTitle, `window-${units.len}-${units.freq}-${units.amp}`);
  const shapes = [];
  const annotations = [];
  if (win && f.length) {
    layout.xaxis.range = [x[0], x[x.length - 1]];
    for (const ya of ['y domain', 'y2 domain']) {
      shapes.push(...bands(f, win.resonance_clear.map((c) => !c), units, 'x', ya, RESONANCE_FILL, 'resonance'));
      shapes.push(...bands(f, win.inside, units, 'x', ya, WINDOW_FILL, 'window'));
    }
    const hline = (y, ya, text) => {
      shapes.push({ type: 'line', xref: 'x domain', yref: ya, x0: 0, x1: 1, y0: y, y1: y, line: { color: LIMIT_COLOR, width: 1.3, dash: 'dash' }, name: 'limit' });
      annotations.push({ xref: 'x domain', yref: ya, x: 1, y, xanchor: 'right', yanchor: 'bottom', text, showarrow: false, font: { size: 9, color: LIMIT_COLOR } });
    };
    const given = (v) => v !== null && v !== undefined; // a limit left to the targets is drawn once the window has run
    if (given(limits.main_amplitude_min_mm)) hline(amp(limits.main_amplitude_min_mm), 'y', `A min ${units.fmtLen(amp(limits.main_amplitude_min_mm))}`);
    if (given(limits.main_amplitude_max_mm)) hline(amp(limits.main_amplitude_max_mm), 'y', `A max ${units.fmtLen(amp(limits.main_amplitude_max_mm))}`);
    if (given(limits.relative_amplitude_max_mm)) hline(amp(limits.relative_amplitude_max_mm), 'y2', `limit ${units.fmtLen(amp(limits.relative_amplitude_max_mm))}`);
    const vline = (hz, color, dash, width, text, ya) => {
      for (const y of ['y domain', 'y2 domain']) shapes.push({ type: 'line', xref: 'x', yref: y, x0: units.freq_(hz), x1: units.freq_(hz), y0: 0, y1: 1, line: { color, width, dash } });
      annotations.push({ xref: 'x', yref: ya, x: units.freq_(hz), y: 1, yanchor: 'bottom', xanchor: 'center', text, showarrow: false, font: { size: 9.5, color } });
    };
    if (opHz) vline(opHz, COLORS.op, 'solid', 1.3, `n = ${units.fmtFreq(opHz)} ${units.freqLabel}`, 'y2 domain');
    if (win.recommended_hz !== null) vline(win.recommended_hz, REC_COLOR, 'dashdot', 1.8, `recommended ${units.fmtFreq(win.recommended_hz)} ${units.freqLabel}`, 'y domain');
    (win.natural_frequencies_hz || []).forEach((fn, k) => { // the resonance bands named by their mode
      if (units.freq_(fn) >= x[0] && units.freq_(fn) <= x[x.length - 1]) {
        annotations.push({ xref: 'x', yref: 'y2 domain', x: units.freq_(fn), y: 0, yanchor: 'bottom', text: `f${k + 1}`, showarrow: false, font: { size: 9, color: COLORS.nat } });
      }
    });
    const top = (arr, lim) => Math.max(...arr.map(amp), ...lim.map(amp)) * 1.08; // a y range that keeps the limit lines in view
    layout.yaxis.range = [0, top(win.main_amplitude_mm, [limits.main_amplitude_max_mm])];
    layout.yaxis2.range = [0, top(win.relative_amplitude_mm, [limits.relative_amplitude_max_mm])];
  }
  layout.shapes = shapes;
  layout.annotations = annotations;
  if (!win) return drawPlot(div, traces, placeholder(layout, WINDOW_PLACEHOLDER));
  return drawPlot(div, traces, layout);
}

export const WINDOW_PLACEHOLDER = 'Compute sweeps the speed range and shades the admissible window:<br>'
  + 'the speeds where the amplitudes with impact meet the limits and no mode is within the margin.';
export const RUNUP_PLACEHOLDER = 'Run ramps the speed from rest to n (or down) and plots the five DOFs<br>'
  + 'and the force on the foundation while it passes the natural frequencies.';

/** run-up / run-down: speed, x1, y1, x2, y2, phi and the vertical transmitted force vs time */
export function plotRunup(div, ru, units, natHz) {
  const t = (ru && ru.t_s) || [];
  const rows = [
    { key: 'speed', title: `${units.freqSym} [${units.freqLabel}]`, plain: `speed [${units.freqLabel}]`, w: 0.55, unit: units.freqLabel,
      y: ru ? ru.speed_rpm.map((r) => units.freq_(rpmToHz(r))) : [], color: COLORS.op },
    ...DOFS.map((d) => ({ key: d, title: `${DOF_LABEL[d]} [${units.dispUnit(d)}]`, plain: `${d} [${units.dispUnit(d)}]`, w: 1, unit: units.dispUnit(d),
      y: ru ? ru.series[seriesKey(d)].map((v) => units.disp(d, v)) : [], color: ru && ru.with_impact ? COLORS.with : COLORS.without })),
    { key: 'Ftr', title: 'F<sub>tr,y</sub> [kN]', plain: 'Ftr,y [kN]', w: 0.8, unit: 'kN', y: ru ? ru.transmitted_vertical_N.map(kN) : [], color: '#4e342e' },
  ];
  const n = rows.length;
  const gap = 0.018;
  const total = rows.reduce((a, r) => a + r.w, 0);
  const layout = baseLayout({ uirevision: `runup-${units.len}-${units.freq}`, showlegend: false });
  let top = 1;
  const usable = 1 - gap * (n - 1);
  const traces = rows.map((r, i) => {
    const h = usable * r.w / total;
    layout[`yaxis${ax(i + 1)}`] = { ...AXIS, domain: [Math.max(0, top - h), top], anchor: 'x', title: title(r.title) };
    top -= h + gap;
    return line(t, r.y, { name: r.plain, color: r.color, width: 1.1, ya: i + 1, unit: r.unit, meta: { x: 't [s]', y: r.plain, series: r.key }, uid: `runup-${r.key}` });
  });
  layout.xaxis = { ...AXIS, anchor: `y${ax(n)}`, title: title('time t [s]', 2), ...(t.length ? { range: [t[0], t[t.length - 1]] } : {}) };
  const shapes = [], annotations = [];
  if (ru && t.length) {
    (natHz || []).forEach((fn, k) => { // where the speed passes the natural frequencies
      const rpm = hzToRpm(fn);
      const i = ru.speed_rpm.findIndex((v, j) => j > 0 && (ru.speed_rpm[j - 1] - rpm) * (v - rpm) <= 0 && ru.speed_rpm[j - 1] !== v);
      if (i < 0) return;
      for (let r = 1; r <= n; r++) shapes.push({ type: 'line', xref: 'x', yref: `y${ax(r)} domain`, x0: t[i], x1: t[i], y0: 0, y1: 1, line: { color: COLORS.nat, width: 1, dash: 'dot' } });
      annotations.push({ xref: 'x', yref: 'y domain', x: t[i], y: 1, yanchor: 'bottom', text: `f${k + 1}`, showarrow: false, font: { size: 9, color: COLORS.nat } });
    });
  }
  layout.shapes = shapes;
  layout.annotations = annotations;
  layout.margin = { ...layout.margin, t: 16 };
  return drawPlot(div, traces, ru ? layout : placeholder(layout, RUNUP_PLACEHOLDER));
}
