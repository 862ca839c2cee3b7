// The paper's figures in the dashboard (Figs 9–16 and the dashboard's period, transient, trajectory,
// sweep and study views of them), built by figures.js from the figure specs of the schema — the one
// definition of each figure — on the page's units; case A drawn as the spec's comparison.

import { buildFigure, specById } from '../figures.js';
import { schema } from '../lib/schema.js';
import { WINDOW_FILL, ax, bands, drawPlot } from './kit.js';

/** {data, layout} of a figure spec without its title and export size (the card sizes the plot) */
function build(id, sources, units, options = {}) {
  const { time = 's', ...rest } = options;
  const u = { len: units.len, freq: units.freq, amp: units.amp, time };
  const fig = buildFigure(specById(schema().figures, id), sources, u, { title: false, ...rest });
  delete fig.layout.height;
  fig.layout.hovermode = 'x unified';
  const spec = specById(schema().figures, id);
  if (spec.grid.columns === 1) { // one column: the shared time axis named once, under the last panel
    spec.panels.forEach((_, i) => { if (i < spec.panels.length - 1) fig.layout[`xaxis${ax(i + 1)}`].title = { text: '' }; });
  }
  return fig;
}

const yAxes = (layout) => Object.keys(layout).filter((k) => /^yaxis\d*$/.test(k));

/** log or linear y on every panel (the page's toggle) */
function logY(layout, on) {
  for (const k of yAxes(layout)) {
    if (on) Object.assign(layout[k], { type: 'log', exponentformat: 'power', dtick: 1 });
    else { layout[k].type = 'linear'; delete layout[k].dtick; }
  }
}

/** steady-state period of the five DOFs (the steady column of Figs 10, 11, 13) */
export function plotPeriod(div, res, units, resA) {
  const f = build('period', { steady: res.period }, units, { time: 'ms', compare: resA ? { steady: resA.period } : null, revision: `period-${units.len}` });
  return drawPlot(div, f.data, f.layout, { fast: true });
}

/** impact force Fx, Fy and moment M1 over one period (Fig 9) */
export function plotForce(div, res, units, resA) {
  const f = build('fig9', { impact: res.period }, units, { time: 'ms', compare: resA ? { impact: resA.period } : null, revision: 'force' });
  return drawPlot(div, f.data, f.layout, { fast: true });
}

/** centroid trajectories of the main and the floating frame (Fig 12) */
export function plotTrajectory(div, res, units, resA) {
  const f = build('trajectory', { steady: res.period }, units, { compare: resA ? { steady: resA.period } : null, revision: `traj-${units.len}` });
  f.layout.hovermode = 'closest';
  return drawPlot(div, f.data, f.layout, { fast: true, fill: 0.25 });
}

/** transient from rest, with and without impact (Figs 10, 11, 13) */
export function plotTransient(div, tr, units, trA, durationS) {
  const has = (t) => (t && t.t_s && t.t_s.length ? t : null);
  const f = build('transient', { transient: has(tr) }, units, { compare: has(trA) ? { transient: trA } : null, xRange: [0, durationS],
    revision: `transient-${units.len}-${durationS}` });
  return drawPlot(div, f.data, f.layout);
}

/** amplitude–frequency curves of x1, y1, x2, y2 (Figs 14–16), or the offsets with impact; the operating window shaded */
export function plotSweep(div, sw, units, swA, settings, win = null) {
  const offset = settings.quantity === 'offset';
  const pick = (s) => (s && s.f_hz && s.f_hz.length ? (offset ? { ...s, with_impact: s.offset_with_impact, without_impact: null } : s) : null);
  const marks = { natural_frequencies_hz: sw.natural_frequencies_hz, operating_frequency_hz: sw.operating_frequency_hz };
  const f = build('sweep', { sweep: { ...marks, ...(pick(sw) || { f_hz: [] }) } }, offset ? { ...units, amp: '0pk' } : units, {
    compare: pick(swA) ? { sweep: pick(swA) } : null, xRange: [settings.f_min_hz, settings.f_max_hz],
    revision: `sweep-${units.len}-${units.freq}-${units.amp}-${settings.logy}-${settings.quantity}-${settings.f_min_hz}-${settings.f_max_hz}` });
  logY(f.layout, settings.logy && !offset);
  if (offset) for (const k of yAxes(f.layout)) f.layout[k].title.text = f.layout[k].title.text.replace(/ amplitude 0-pk/, ' offset with impact');
  if (win) for (let i = 1; i <= 4; i++) f.layout.shapes.push(...bands(win.f_hz, win.inside, units, `x${ax(i)}`, `y${ax(i)} domain`, WINDOW_FILL, 'window'));
  return drawPlot(div, f.data, f.layout);
}

/** parameter study: one family of amplitude–frequency curves per value (Figs 14–16 for any field) */
export function plotStudy(div, members, units, settings, opHz, label, unit) {
  const f = build('study', { study: { members, label, unit, operating_frequency_hz: opHz } }, units, { xRange: [settings.f_min_hz, settings.f_max_hz],
    revision: `study-${units.len}-${units.freq}-${units.amp}-${settings.logy}` });
  logY(f.layout, settings.logy);
  return drawPlot(div, f.data, f.layout);
}
