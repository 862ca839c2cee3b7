// The steady-state period (x1, y1, x2, y2, φ), the impact force over one period, the centroid
// trajectories and the transient from rest; case A in grey when pinned.

import { AXIS, COLORS, baseLayout, drawPlot, line, stackedLayout, title } from './kit.js';
import { DOFS, DOF_LABEL, kN, seriesKey } from '../lib/units.js';

const ms = (p) => p.t_s.map((t) => t * 1000);

/** "with" and "without" (and case A) of one quantity per DOF */
function caseTraces(cases, yOf, dofs, axes, labels, uidPrefix, unitOf) {
  const traces = [];
  dofs.forEach((dof, i) => {
    const { xa, ya } = axes(i);
    for (const c of cases) {
      const y = yOf(c.data, c.kind, dof);
      if (!y) continue;
      traces.push(line(c.x, y, {
        name: c.name, color: c.color, dash: c.dash, width: c.width, xa, ya, group: c.name, show: i === 0, unit: unitOf(dof),
        meta: { x: labels.x, y: labels.y(dof), series: `${c.name} ${dof}` }, uid: `${uidPrefix}-${c.id}-${dof}`,
      }));
    }
  });
  return traces;
}

export function casesFor(current, caseA, extract) {
  const cases = [
    { id: 'without', name: 'without impact', kind: 'without_impact', color: COLORS.without, dash: 'dash', width: 1.3, data: extract(current) },
    { id: 'with', name: 'with impact', kind: 'with_impact', color: COLORS.with, dash: 'solid', width: 1.6, data: extract(current) },
  ];
  const d = caseA ? extract(caseA) : null;
  if (d) {
    cases.unshift(
      { id: 'A-without', name: 'A · without impact', kind: 'without_impact', color: COLORS.aWithout, dash: 'dot', width: 1.2, data: d },
      { id: 'A-with', name: 'A · with impact', kind: 'with_impact', color: COLORS.aWith, dash: 'dot', width: 1.2, data: d },
    );
  }
  return cases.filter((c) => c.data);
}

/** steady-state period of the five DOFs (Figs 10, 11, 13 at steady state) */
export function plotPeriod(div, res, units, resA) {
  const cases = casesFor(res, resA, (r) => r && r.period);
  for (const c of cases) c.x = ms(c.data);
  const traces = caseTraces(cases, (p, kind, dof) => p[kind][seriesKey(dof)].map((v) => units.disp(dof, v)),
    DOFS, (i) => ({ xa: 1, ya: i + 1 }), { x: 't [ms]', y: (d) => `${d} [${units.dispUnit(d)}]` }, 'period', (d) => units.dispUnit(d));
  const layout = stackedLayout(5, DOFS.map((d) => `${DOF_LABEL[d]} [${units.dispUnit(d)}]`), 'time t [ms] (one period)', `period-${units.len}`);
  return drawPlot(div, traces, layout, { fast: true });
}

/** impact force Fx, Fy and moment M1 over one period (Fig 9) */
export function plotForce(div, res, units, resA) {
  const rows = [['Fx_N', 'F<sub>x</sub> [kN]', 'Fx [kN]', 'kN'], ['Fy_N', 'F<sub>y</sub> [kN]', 'Fy [kN]', 'kN'], ['M1_N_m', 'M₁ [kN·m]', 'M1 [kN·m]', 'kN·m']];
  const traces = [];
  const sets = [];
  if (resA && resA.period) sets.push({ p: resA.period, name: 'A · impact', color: COLORS.aWith, dash: 'dot', id: 'A' });
  sets.push({ p: res.period, name: 'impact force', color: COLORS.with, dash: 'solid', id: 'cur' });
  rows.forEach(([k, , plain, unit], i) => {
    for (const s of sets) {
      traces.push(line(ms(s.p), s.p[k].map(kN), {
        name: s.name, color: s.color, dash: s.dash, ya: i + 1, show: i === 0, group: s.name, unit,
        meta: { x: 't [ms]', y: plain, series: `${s.name} ${k}` }, uid: `force-${s.id}-${k}`,
      }));
    }
  });
  const layout = stackedLayout(3, rows.map((r) => r[1]), 'time t [ms] (one period, launch-time booking)', 'force');
  return drawPlot(div, traces, layout, { fast: true });
}

/** centroid trajectories of the main and the floating frame in screen axes (Fig 12) */
export function plotTrajectory(div, res, units, resA) {
  const traces = [];
  const close = (a) => (a.length ? [...a, a[0]] : a);
  const sets = [];
  if (resA && resA.period) sets.push({ p: resA.period, kind: 'with_impact', name: 'A · with impact', color: COLORS.aWith, dash: 'dot', id: 'A-with' });
  sets.push({ p: res.period, kind: 'without_impact', name: 'without impact', color: COLORS.without, dash: 'dash', id: 'without' });
  sets.push({ p: res.period, kind: 'with_impact', name: 'with impact', color: COLORS.with, dash: 'solid', id: 'with' });
  const L = units.lenLabel;
  const f = units.lenFactor;
  const hover = `(%{x:.4g}, %{y:.4g}) ${L}`;
  for (const s of sets) {
    const q = s.p[s.kind];
    const x1 = q.x1_mm.map((v) => v * f), y1 = q.y1_mm.map((v) => v * f);
    const x2 = q.x2_mm.map((v, i) => (q.x1_mm[i] + v) * f), y2 = q.y2_mm.map((v, i) => (q.y1_mm[i] + v) * f);
    traces.push({ ...line(close(x1), close(y1), { name: s.name, color: s.color, dash: s.dash, group: s.name,
      meta: { x: `x1 [${L}]`, y: `y1 [${L}]`, series: `${s.name} main` }, uid: `traj-main-${s.id}` }), hovertemplate: hover });
    traces.push({ ...line(close(x2), close(y2), { name: s.name, color: s.color, dash: s.dash, xa: 2, ya: 2, group: s.name, show: false,
      meta: { x: `x1+x2 [${L}]`, y: `y1+y2 [${L}]`, series: `${s.name} floating` }, uid: `traj-float-${s.id}` }), hovertemplate: hover });
  }
  const layout = baseLayout({ uirevision: `traj-${units.len}`, hovermode: 'closest', grid: { rows: 1, columns: 2, pattern: 'independent', xgap: 0.2 },
    xaxis: { ...AXIS, title: title(`main frame x₁ [${L}]`, 2) },
    yaxis: { ...AXIS, title: title(`y₁ [${L}]`), scaleanchor: 'x', scaleratio: 1 },
    xaxis2: { ...AXIS, title: title(`floating frame x₁+x₂ [${L}]`, 2) },
    yaxis2: { ...AXIS, title: title(`y₁+y₂ [${L}]`), scaleanchor: 'x2', scaleratio: 1 },
  });
  return drawPlot(div, traces, layout, { fast: true, fill: 0.25 });
}

/** transient from rest, with and without impact (Figs 10, 11, 13) */
export function plotTransient(div, tr, units, trA, durationS) {
  const cases = casesFor(tr, trA, (t) => (t && t.t_s && t.t_s.length ? t : null));
  for (const c of cases) c.x = c.data.t_s;
  const traces = caseTraces(cases, (t, kind, dof) => t[kind][seriesKey(dof)].map((v) => units.disp(dof, v)),
    DOFS, (i) => ({ xa: 1, ya: i + 1 }), { x: 't [s]', y: (d) => `${d} [${units.dispUnit(d)}]` }, 'transient', (d) => units.dispUnit(d));
  const layout = stackedLayout(5, DOFS.map((d) => `${DOF_LABEL[d]} [${units.dispUnit(d)}]`), 'time t [s] (from rest)', `transient-${units.len}-${durationS}`);
  layout.xaxis.range = [0, durationS];
  return drawPlot(div, traces, layout);
}

