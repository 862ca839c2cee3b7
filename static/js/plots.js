// Plotly figures (updated in place with Plotly.react): steady period, impact force, centroid
// trajectories, transient from rest, amplitude–frequency sweep and the parameter study.

import { DOF_LABEL, LINEAR_DOFS, DOFS } from './units.js';

/* global Plotly */
export const COLORS = { with: '#c62828', without: '#1565c0', aWith: '#424242', aWithout: '#9e9e9e', op: '#2e7d32', nat: '#8d6e63' };
export const FAMILY = ['#1565c0', '#c62828', '#2e7d32', '#6a1b9a', '#ef6c00', '#00838f', '#ad1457', '#4e342e'];

export const CONFIG = {
  displaylogo: false, responsive: true,
  modeBarButtonsToRemove: ['select2d', 'lasso2d', 'autoScale2d', 'toggleSpikelines', 'hoverCompareCartesian'],
  toImageButtonOptions: { format: 'png', scale: 2 },
};

const FONT = { family: 'system-ui, -apple-system, "Segoe UI", Roboto, sans-serif', size: 10, color: '#222' };
const AXIS = { gridcolor: '#e6e6e6', zerolinecolor: '#bdbdbd', linecolor: '#9e9e9e', mirror: true, ticks: 'outside', ticklen: 3, automargin: true };

function baseLayout(extra) {
  return {
    font: FONT, paper_bgcolor: '#fff', plot_bgcolor: '#fff',
    margin: { l: 58, r: 12, t: 26, b: 36 },
    legend: { orientation: 'h', x: 0, y: 1.0, yanchor: 'bottom', font: { size: 10 }, bgcolor: 'rgba(255,255,255,0)' },
    hovermode: 'x unified', hoverlabel: { font: { size: 10 } },
    ...extra,
  };
}

const ax = (n) => (n === 1 ? '' : String(n));

function line(x, y, { name, color, dash = 'solid', width = 1.4, xa = 1, ya = 1, group, show = true, meta, uid }) {
  return {
    type: 'scatter', mode: 'lines', x, y, name, legendgroup: group || name, showlegend: show,
    line: { color, dash, width }, xaxis: `x${ax(xa)}`, yaxis: `y${ax(ya)}`, meta, uid,
    hovertemplate: '%{y:.5g}',
  };
}

/** traces for "with" and "without" (and case A) of one quantity per DOF */
function caseTraces(cases, x, yOf, dofs, axes, labels, uidPrefix) {
  const traces = [];
  dofs.forEach((dof, i) => {
    const { xa, ya } = axes(i);
    for (const c of cases) {
      const y = yOf(c.data, c.kind, dof);
      if (!y) continue;
      traces.push(line(c.x || x, y, {
        name: c.name, color: c.color, dash: c.dash, width: c.width, xa, ya, group: c.name, show: i === 0,
        meta: { x: labels.x, y: labels.y(dof), series: `${c.name} ${dof}` }, uid: `${uidPrefix}-${c.id}-${dof}`,
      }));
    }
  });
  return traces;
}

function stackedLayout(n, yTitles, xTitle, revision) {
  const layout = baseLayout({ uirevision: revision, grid: { rows: n, columns: 1, subplots: [], ygap: 0.12 } });
  for (let i = 1; i <= n; i++) {
    layout.grid.subplots.push([`xy${ax(i)}`]);
    layout[`yaxis${ax(i)}`] = { ...AXIS, title: { text: yTitles[i - 1], font: { size: 10 }, standoff: 4 } };
  }
  layout.xaxis = { ...AXIS, title: { text: xTitle, font: { size: 10 }, standoff: 2 } };
  return layout;
}

function grid2x2Layout(yTitles, xTitle, revision, logy) {
  const layout = baseLayout({ uirevision: revision, grid: { rows: 2, columns: 2, pattern: 'independent', xgap: 0.1, ygap: 0.2 }, hovermode: 'closest' });
  for (let i = 1; i <= 4; i++) {
    layout[`xaxis${ax(i)}`] = { ...AXIS, title: { text: i > 2 ? xTitle : '', font: { size: 10 }, standoff: 2 } };
    layout[`yaxis${ax(i)}`] = { ...AXIS, type: logy ? 'log' : 'linear', exponentformat: 'power', ...(logy ? { dtick: 1 } : {}), title: { text: yTitles[i - 1], font: { size: 10 }, standoff: 4 } };
  }
  return layout;
}

function casesFor(current, caseA, extract) {
  const cases = [
    { id: 'without', name: 'without impact', kind: 'without_impact', color: COLORS.without, dash: 'dash', width: 1.3, data: extract(current) },
    { id: 'with', name: 'with impact', kind: 'with_impact', color: COLORS.with, dash: 'solid', width: 1.6, data: extract(current) },
  ];
  if (caseA) {
    const d = extract(caseA);
    if (d) {
      cases.unshift(
        { id: 'A-without', name: 'A · without', kind: 'without_impact', color: COLORS.aWithout, dash: 'dot', width: 1.2, data: d },
        { id: 'A-with', name: 'A · with', kind: 'with_impact', color: COLORS.aWith, dash: 'solid', width: 1.1, data: d },
      );
    }
  }
  return cases.filter((c) => c.data);
}

const seriesKey = (dof) => (dof === 'phi' ? 'phi_rad' : `${dof}_mm`);

/** steady-state period of the five DOFs (Figs 10, 11, 13 at steady state) */
export function plotPeriod(div, res, units, resA) {
  const ms = (p) => p.t_s.map((t) => t * 1000);
  const cases = casesFor(res, resA, (r) => r && r.period);
  for (const c of cases) c.x = ms(c.data);
  const traces = caseTraces(cases, null, (p, kind, dof) => p[kind][seriesKey(dof)].map((v) => units.disp(dof, v)),
    DOFS, (i) => ({ xa: 1, ya: i + 1 }), { x: 't [ms]', y: (d) => `${d} [${units.dispUnit(d)}]` }, 'period');
  const layout = stackedLayout(5, DOFS.map((d) => `${DOF_LABEL[d]} [${units.dispUnit(d)}]`), 't [ms] (one period)', `period-${units.len}`);
  return Plotly.react(div, traces, layout, CONFIG);
}

/** impact force Fx, Fy and moment M1 over one period (Fig 9) */
export function plotForce(div, res, units, resA) {
  const rows = [['Fx_N', 'F<sub>x</sub> [kN]', 'Fx [kN]'], ['Fy_N', 'F<sub>y</sub> [kN]', 'Fy [kN]'], ['M1_N_m', 'M₁ [kN·m]', 'M1 [kN·m]']];
  const traces = [];
  const sets = [];
  if (resA && resA.period) sets.push({ p: resA.period, name: 'A · impact', color: COLORS.aWith, dash: 'dot', id: 'A' });
  sets.push({ p: res.period, name: 'impact force', color: COLORS.with, dash: 'solid', id: 'cur' });
  rows.forEach(([k, , plain], i) => {
    for (const s of sets) {
      traces.push(line(s.p.t_s.map((t) => t * 1000), s.p[k].map((v) => v / 1000), {
        name: s.name, color: s.color, dash: s.dash, ya: i + 1, show: i === 0, group: s.name,
        meta: { x: 't [ms]', y: plain, series: `${s.name} ${k}` }, uid: `force-${s.id}-${k}`,
      }));
    }
  });
  const layout = stackedLayout(3, rows.map((r) => r[1]), 't [ms] (one period, launch-time booking)', 'force');
  return Plotly.react(div, traces, layout, CONFIG);
}

/** centroid trajectories of the main and the floating frame in screen axes (Fig 12) */
export function plotTrajectory(div, res, units, resA) {
  const traces = [];
  const close = (a) => (a.length ? [...a, a[0]] : a);
  const sets = [];
  if (resA && resA.period) {
    sets.push({ p: resA.period, kind: 'with_impact', name: 'A · with', color: COLORS.aWith, dash: 'dot', id: 'A-with' });
  }
  sets.push({ p: res.period, kind: 'without_impact', name: 'without impact', color: COLORS.without, dash: 'dash', id: 'without' });
  sets.push({ p: res.period, kind: 'with_impact', name: 'with impact', color: COLORS.with, dash: 'solid', id: 'with' });
  const L = units.lenLabel;
  for (const s of sets) {
    const q = s.p[s.kind];
    const f = units.lenFactor;
    const x1 = q.x1_mm.map((v) => v * f), y1 = q.y1_mm.map((v) => v * f);
    const x2 = q.x2_mm.map((v, i) => (q.x1_mm[i] + v) * f), y2 = q.y2_mm.map((v, i) => (q.y1_mm[i] + v) * f);
    traces.push({ ...line(close(x1), close(y1), { name: s.name, color: s.color, dash: s.dash, xa: 1, ya: 1, group: s.name,
      meta: { x: `x1 [${L}]`, y: `y1 [${L}]`, series: `${s.name} main` }, uid: `traj-main-${s.id}` }), hovertemplate: '(%{x:.4g}, %{y:.4g})' });
    traces.push({ ...line(close(x2), close(y2), { name: s.name, color: s.color, dash: s.dash, xa: 2, ya: 2, group: s.name, show: false,
      meta: { x: `x1+x2 [${L}]`, y: `y1+y2 [${L}]`, series: `${s.name} floating` }, uid: `traj-float-${s.id}` }), hovertemplate: '(%{x:.4g}, %{y:.4g})' });
  }
  const layout = baseLayout({ uirevision: `traj-${units.len}`, hovermode: 'closest', grid: { rows: 1, columns: 2, pattern: 'independent', xgap: 0.2 },
    xaxis: { ...AXIS, title: { text: `main frame x₁ [${L}]`, font: { size: 10 }, standoff: 2 } },
    yaxis: { ...AXIS, title: { text: `y₁ [${L}]`, font: { size: 10 }, standoff: 4 }, scaleanchor: 'x', scaleratio: 1 },
    xaxis2: { ...AXIS, title: { text: `floating frame x₁+x₂ [${L}]`, font: { size: 10 }, standoff: 2 } },
    yaxis2: { ...AXIS, title: { text: `y₁+y₂ [${L}]`, font: { size: 10 }, standoff: 4 }, scaleanchor: 'x2', scaleratio: 1 },
  });
  return Plotly.react(div, traces, layout, CONFIG);
}

/** transient from rest, with and without impact (Figs 10, 11, 13) */
export function plotTransient(div, tr, units, trA, durationS) {
  const cases = casesFor(tr, trA, (t) => t && t.t_s && t.t_s.length ? t : null);
  for (const c of cases) c.x = c.data.t_s;
  const traces = caseTraces(cases, null, (t, kind, dof) => t[kind][seriesKey(dof)].map((v) => units.disp(dof, v)),
    DOFS, (i) => ({ xa: 1, ya: i + 1 }), { x: 't [s]', y: (d) => `${d} [${units.dispUnit(d)}]` }, 'transient');
  const layout = stackedLayout(5, DOFS.map((d) => `${DOF_LABEL[d]} [${units.dispUnit(d)}]`), 't [s] (from rest)', `transient-${units.len}-${durationS}`);
  layout.xaxis.range = [0, durationS];
  return Plotly.react(div, traces, layout, CONFIG);
}

function freqMarkers(layout, natHz, opHz, units, nAxes, label = true) {
  const shapes = [];
  const annotations = [];
  for (let i = 1; i <= nAxes; i++) {
    for (const f of natHz || []) {
      shapes.push({ type: 'line', xref: `x${ax(i)}`, yref: `y${ax(i)} domain`, x0: units.freq_(f), x1: units.freq_(f), y0: 0, y1: 1,
        line: { color: COLORS.nat, width: 1, dash: 'dot' } });
    }
    if (opHz) {
      shapes.push({ type: 'line', xref: `x${ax(i)}`, yref: `y${ax(i)} domain`, x0: units.freq_(opHz), x1: units.freq_(opHz), y0: 0, y1: 1,
        line: { color: COLORS.op, width: 1.5 } });
    }
  }
  if (label) {
    for (let i = 1; i <= Math.min(2, nAxes); i++) {
      (natHz || []).forEach((f, k) => annotations.push({ xref: `x${ax(i)}`, yref: `y${ax(i)} domain`, x: units.freq_(f), y: 1, yanchor: 'bottom',
        text: `f${k + 1}`, showarrow: false, font: { size: 9, color: COLORS.nat } }));
      if (opHz) annotations.push({ xref: `x${ax(i)}`, yref: `y${ax(i)} domain`, x: units.freq_(opHz), y: 0.99, yanchor: 'top', xanchor: 'left',
        text: ' n', showarrow: false, font: { size: 9, color: COLORS.op } });
    }
  }
  layout.shapes = shapes;
  layout.annotations = annotations;
}

/** amplitude–frequency curves of x1, y1, x2, y2 (Figs 14-16) */
export function plotSweep(div, sw, units, swA, settings, win = null) {
  const offset = settings.quantity === 'offset';
  const extract = (s) => (s && s.f_hz && s.f_hz.length ? s : null);
  const cases = casesFor(sw, swA, extract).filter((c) => !(offset && c.kind === 'without_impact'));
  for (const c of cases) c.x = c.data.f_hz.map((f) => units.freq_(f));
  const yOf = (s, kind, dof) => {
    const src = offset ? s.offset_with_impact : s[kind];
    if (!src) return null;
    return src[seriesKey(dof)].map((v) => (offset ? units.disp(dof, v) : units.ampl(dof, v)));
  };
  const q = offset ? 'offset' : `amplitude ${units.ampShort}`;
  const traces = caseTraces(cases, null, yOf, LINEAR_DOFS, (i) => ({ xa: i + 1, ya: i + 1 }),
    { x: `f [${units.freqLabel}]`, y: (d) => `${d} ${q} [${units.lenLabel}]` }, 'sweep');
  const layout = grid2x2Layout(LINEAR_DOFS.map((d) => `${DOF_LABEL[d]} ${q} [${units.lenLabel}]`), `f [${units.freqLabel}]`,
    `sweep-${units.len}-${units.freq}-${units.amp}-${settings.logy}-${settings.quantity}-${settings.f_min_hz}-${settings.f_max_hz}`, settings.logy && !offset);
  const range = [units.freq_(settings.f_min_hz), units.freq_(settings.f_max_hz)];
  for (let i = 1; i <= 4; i++) layout[`xaxis${ax(i)}`].range = range;
  freqMarkers(layout, sw && sw.natural_frequencies_hz, sw && sw.operating_frequency_hz, units, 4);
  if (win) for (let i = 1; i <= 4; i++) layout.shapes.push(...bands(win.f_hz, win.inside, units, `x${ax(i)}`, `y${ax(i)} domain`, WINDOW_FILL, 'window'));
  return Plotly.react(div, traces, layout, CONFIG);
}

const WINDOW_FILL = 'rgba(46,125,50,0.11)';
const RESONANCE_FILL = 'rgba(141,110,99,0.17)';
const LIMIT_COLOR = '#ef6c00';
const REC_COLOR = '#6a1b9a';

/** shaded x-bands where flags[i] is true; each run is widened by half a grid step on both sides (clipped to the grid) */
function bands(fHz, flags, units, xref, yref, fill, name) {
  const out = [];
  const n = fHz.length;
  const step = n > 1 ? (fHz[n - 1] - fHz[0]) / (n - 1) : 0;
  let start = null;
  for (let i = 0; i <= n; i++) {
    const on = i < n && flags[i];
    if (on && start === null) start = i;
    if (!on && start !== null) {
      const x0 = Math.max(fHz[0], fHz[start] - step / 2), x1 = Math.min(fHz[n - 1], fHz[i - 1] + step / 2);
      out.push({ type: 'rect', xref, yref, x0: units.freq_(x0), x1: units.freq_(x1), y0: 0, y1: 1, fillcolor: fill, line: { width: 0 },
        layer: 'below', name });
      start = null;
    }
  }
  return out;
}

/** operating window: main-frame amplitude along the excitation line and relative amplitude vs speed, limits, window, resonance zones */
export function plotWindow(div, win, units, limits, opHz) {
  const f = (win && win.f_hz) || [];
  const x = f.map((v) => units.freq_(v));
  const L = units.lenLabel;
  const q = `${units.ampShort}`;
  const amp = (v) => units.ampl('x1', v);
  const xl = `${units.freq === 'rpm' ? 'n' : 'f'} [${units.freqLabel}]`;
  const traces = [
    { ...line(x, (win ? win.main_amplitude_mm : []).map(amp), { name: 'A, main frame along the excitation line (with impact)', color: COLORS.without, width: 1.7, ya: 1,
      meta: { x: xl, y: `A ${q} [${L}]`, series: 'main frame A' }, uid: 'window-main' }), mode: 'lines+markers', marker: { size: 3 } },
    { ...line(x, (win ? win.relative_amplitude_mm : []).map(amp), { name: 'max(x₂, y₂), floating frame relative (with impact)', color: COLORS.with, width: 1.7, ya: 2,
      meta: { x: xl, y: `max(x2, y2) ${q} [${L}]`, series: 'relative amplitude' }, uid: 'window-rel' }), mode: 'lines+markers', marker: { size: 3 } },
  ];
  const layout = stackedLayout(2, [`A ${q} [${L}]`, `max(x₂, y₂) ${q} [${L}]`], `${units.freq === 'rpm' ? 'speed n' : 'frequency f'} [${units.freqLabel}]`,
    `window-${units.len}-${units.freq}-${units.amp}`);
  layout.hovermode = 'x unified';
  const shapes = [];
  const annotations = [];
  if (win && f.length) {
    layout.xaxis.range = [x[0], x[x.length - 1]];
    for (const [xa, ya] of [['x', 'y domain'], ['x', 'y2 domain']]) {
      shapes.push(...bands(f, win.resonance_clear.map((c) => !c), units, xa, ya, RESONANCE_FILL, 'resonance'));
      shapes.push(...bands(f, win.inside, units, xa, ya, WINDOW_FILL, 'window'));
    }
    const hline = (y, ya, text) => {
      shapes.push({ type: 'line', xref: 'x domain', yref: ya, x0: 0, x1: 1, y0: y, y1: y, line: { color: LIMIT_COLOR, width: 1.3, dash: 'dash' }, name: 'limit' });
      annotations.push({ xref: 'x domain', yref: ya, x: 1, y, xanchor: 'right', yanchor: 'bottom', text, showarrow: false, font: { size: 9, color: LIMIT_COLOR } });
    };
    hline(amp(limits.main_amplitude_min_mm), 'y', `A min ${units.fmtDisp('x1', amp(limits.main_amplitude_min_mm))}`);
    hline(amp(limits.main_amplitude_max_mm), 'y', `A max ${units.fmtDisp('x1', amp(limits.main_amplitude_max_mm))}`);
    hline(amp(limits.relative_amplitude_max_mm), 'y2', `limit ${units.fmtDisp('x2', amp(limits.relative_amplitude_max_mm))}`);
    const vline = (hz, color, dash, width, text, ya) => {
      for (const y of ['y domain', 'y2 domain']) shapes.push({ type: 'line', xref: 'x', yref: y, x0: units.freq_(hz), x1: units.freq_(hz), y0: 0, y1: 1, line: { color, width, dash } });
      annotations.push({ xref: 'x', yref: ya, x: units.freq_(hz), y: 1, yanchor: 'bottom', xanchor: 'center', text, showarrow: false, font: { size: 9.5, color } });
    };
    if (opHz) vline(opHz, COLORS.op, 'solid', 1.3, `n = ${units.fmtFreq(opHz)} ${units.freqLabel}`, 'y2 domain');
    if (win.recommended_hz !== null) vline(win.recommended_hz, REC_COLOR, 'dashdot', 1.8, `recommended ${units.fmtFreq(win.recommended_hz)} ${units.freqLabel}`, 'y domain');
    // a y range that keeps the limit lines in view
    const top = (arr, lim) => Math.max(...arr.map(amp), ...lim.map(amp)) * 1.08;
    layout.yaxis.range = [0, top(win.main_amplitude_mm, [limits.main_amplitude_max_mm])];
    layout.yaxis2.range = [0, top(win.relative_amplitude_mm, [limits.relative_amplitude_max_mm])];
  }
  layout.shapes = shapes;
  layout.annotations = annotations;
  return Plotly.react(div, traces, layout, CONFIG);
}

/** run-up / run-down: speed, x1, y1, x2, y2, phi and the vertical transmitted force vs time */
export function plotRunup(div, ru, units, natHz) {
  const t = (ru && ru.t_s) || [];
  const rows = [
    { key: 'speed', title: `${units.freq === 'rpm' ? 'n' : 'f'} [${units.freqLabel}]`, plain: `speed [${units.freqLabel}]`, w: 0.55,
      y: ru ? ru.speed_rpm.map((r) => units.freq_(r / 60)) : [], color: COLORS.op },
    ...DOFS.map((d) => ({ key: d, title: `${DOF_LABEL[d]} [${units.dispUnit(d)}]`, plain: `${d} [${units.dispUnit(d)}]`, w: 1,
      y: ru ? ru.series[seriesKey(d)].map((v) => units.disp(d, v)) : [], color: ru && ru.with_impact ? COLORS.with : COLORS.without })),
    { key: 'Ftr', title: 'F<sub>tr,y</sub> [kN]', plain: 'Ftr,y [kN]', w: 0.8, y: ru ? ru.transmitted_vertical_N.map((v) => v / 1000) : [], color: '#4e342e' },
  ];
  const n = rows.length;
  const gap = 0.018;
  const total = rows.reduce((a, r) => a + r.w, 0);
  const layout = baseLayout({ uirevision: `runup-${units.len}-${units.freq}`, showlegend: false, hovermode: 'x unified' });
  let top = 1;
  const usable = 1 - gap * (n - 1);
  const traces = rows.map((r, i) => {
    const h = usable * r.w / total;
    layout[`yaxis${ax(i + 1)}`] = { ...AXIS, domain: [Math.max(0, top - h), top], anchor: 'x', title: { text: r.title, font: { size: 10 }, standoff: 4 } };
    top -= h + gap;
    return line(t, r.y, { name: r.plain, color: r.color, width: 1.1, ya: i + 1, meta: { x: 't [s]', y: r.plain, series: r.key }, uid: `runup-${r.key}` });
  });
  layout.xaxis = { ...AXIS, anchor: `y${ax(n)}`, title: { text: 't [s]', font: { size: 10 }, standoff: 2 }, ...(t.length ? { range: [t[0], t[t.length - 1]] } : {}) };
  const shapes = [], annotations = [];
  if (ru && t.length) {
    // where the speed passes the natural frequencies
    (natHz || []).forEach((fn, k) => {
      const rpm = fn * 60;
      const i = ru.speed_rpm.findIndex((v, j) => j > 0 && (ru.speed_rpm[j - 1] - rpm) * (v - rpm) <= 0 && ru.speed_rpm[j - 1] !== v);
      if (i < 0) return;
      for (let r = 1; r <= n; r++) shapes.push({ type: 'line', xref: 'x', yref: `y${ax(r)} domain`, x0: t[i], x1: t[i], y0: 0, y1: 1, line: { color: COLORS.nat, width: 1, dash: 'dot' } });
      annotations.push({ xref: 'x', yref: 'y domain', x: t[i], y: 1, yanchor: 'bottom', text: `f${k + 1}`, showarrow: false, font: { size: 9, color: COLORS.nat } });
    });
  }
  layout.shapes = shapes;
  layout.annotations = annotations;
  layout.margin = { ...layout.margin, t: 16 };
  return Plotly.react(div, traces, layout, CONFIG);
}

/** parameter study: one family of curves per value (section 5) */
export function plotStudy(div, members, units, settings, opHz, fieldLabel) {
  const traces = [];
  members.forEach((m, k) => {
    const color = FAMILY[k % FAMILY.length];
    const x = m.sweep.f_hz.map((f) => units.freq_(f));
    LINEAR_DOFS.forEach((dof, i) => {
      for (const [kind, dash, width, suffix] of [['with_impact', 'solid', 1.5, 'with'], ['without_impact', 'dash', 1, 'w/o']]) {
        if (!m.sweep[kind]) continue;
        traces.push(line(x, m.sweep[kind][seriesKey(dof)].map((v) => units.ampl(dof, v)), {
          name: `${fieldLabel} = ${m.value} (${suffix})`, color, dash, width, xa: i + 1, ya: i + 1, show: i === 0,
          group: `${m.value}-${suffix}`, meta: { x: `f [${units.freqLabel}]`, y: `${dof} amplitude ${units.ampShort} [${units.lenLabel}]`, series: `${m.value} ${suffix} ${dof}` },
          uid: `study-${k}-${suffix}-${dof}`,
        }));
      }
    });
  });
  const layout = grid2x2Layout(LINEAR_DOFS.map((d) => `${DOF_LABEL[d]} amplitude ${units.ampShort} [${units.lenLabel}]`), `f [${units.freqLabel}]`,
    `study-${units.len}-${units.freq}-${units.amp}-${settings.logy}`, settings.logy);
  const range = [units.freq_(settings.f_min_hz), units.freq_(settings.f_max_hz)];
  for (let i = 1; i <= 4; i++) layout[`xaxis${ax(i)}`].range = range;
  freqMarkers(layout, [], opHz, units, 4);
  return Plotly.react(div, traces, layout, CONFIG);
}

export function purge(div) { if (div && div.data) Plotly.purge(div); }

/* ------------------------------------------------------------------ design-space studies */

const MAP_SCALE = [[0, '#0d0887'], [0.25, '#6a00a8'], [0.5, '#b12a90'], [0.75, '#e16462'], [1, '#fca636']];

function emptyNote(text) {
  return { text, xref: 'paper', yref: 'paper', x: 0.5, y: 0.5, showarrow: false, font: { size: 12, color: '#6a737d' } };
}

/**
 * a map of one metric over two grid fields: heatmap (display units), the user's limit as a contour line,
 * the cells that miss the limit veiled, the opened cell marked; map = {x, y, z, xTitle, yTitle, info, limit, veil, selected}
 */
export function plotSpaceMap(div, map) {
  if (!map) {
    const layout = baseLayout({ xaxis: { ...AXIS, visible: false }, yaxis: { ...AXIS, visible: false }, annotations: [emptyNote('Choose two fields and their ranges, then run the study.')] });
    return Plotly.react(div, [], layout, CONFIG);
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
  return Plotly.react(div, traces, layout, CONFIG);
}

/** histograms of up to four metrics (display units) with the limit and P5 / P50 / P95 marked; hists = [{info, values, limit, pct}] */
export function plotSpaceHist(div, hists, revision) {
  if (!hists || !hists.length) {
    const layout = baseLayout({ xaxis: { ...AXIS, visible: false }, yaxis: { ...AXIS, visible: false }, annotations: [emptyNote('Choose the fields and their spread, then run the Monte Carlo study.')] });
    return Plotly.react(div, [], layout, CONFIG);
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
  return Plotly.react(div, traces, layout, CONFIG);
}
