// The figure builder (static/js/figures.js) on the served figure specs (GET /api/schema `figures`): for a
// small fixed input the traces, their numbers in the chosen units, the axes and the markers.
import { test } from 'node:test';
import assert from 'node:assert/strict';

import { buildFigure, specById, unitOf } from '../../static/js/figures.js';
import { SCHEMA, SOLVE } from './served.mjs';

const DOFS = ['x1', 'y1', 'x2', 'y2', 'phi'];
/** the API's shape ({x1_mm, ..., phi_rad}) with three values per DOF: k·(i+1)·[1, 2, 0.5] */
const series = (k) => Object.fromEntries(DOFS.map((d, i) => [d === 'phi' ? 'phi_rad' : `${d}_mm`, [1, 2, 0.5].map((v) => v * k * (i + 1))]));
const SWEEP = { f_hz: [5, 10, 20], with_impact: series(1), without_impact: series(0.5), natural_frequencies_hz: [3, 15], operating_frequency_hz: 13.55 };
const axes = (layout, prefix) => Object.keys(layout).filter((k) => k.startsWith(prefix)).sort().map((k) => layout[k]);
const close = (a, b) => a.forEach((v, i) => assert.ok(Math.abs(v - b[i]) <= 1e-9 * Math.abs(b[i]), `${a} vs ${b}`));

test('sweep: four panels of two curves; µm, rpm and peak-to-peak scale the API values', () => {
  const fig = buildFigure(specById(SCHEMA.figures, 'sweep'), { sweep: SWEEP }, { len: 'um', freq: 'rpm', amp: 'pp' });
  assert.deepEqual(fig.data.map((t) => t.name), Array(4).fill(['without impact', 'with impact']).flat());
  assert.deepEqual(fig.data.map((t) => t.yaxis), ['y', 'y', 'y2', 'y2', 'y3', 'y3', 'y4', 'y4']);
  for (const t of fig.data) close(t.x, [300, 600, 1200]);
  close(fig.data[1].y, [2000, 4000, 1000]); // x1 with impact: 1 mm 0-pk -> 2000 µm p-p
  close(fig.data[6].y, [4 * 0.5 * 2000, 4 * 2000, 4 * 0.25 * 2000]); // y2 without impact
  const ys = axes(fig.layout, 'yaxis');
  assert.deepEqual(ys.map((a) => a.title.text), ['x₁', 'y₁', 'x₂', 'y₂'].map((s) => `${s} amplitude p-p [µm]`));
  assert.ok(ys.every((a) => a.type === 'log'));
  assert.ok(axes(fig.layout, 'xaxis').every((a) => a.title.text === 'speed n [rpm]'));
  const lines = fig.layout.shapes.filter((s) => s.xref === 'x').map((s) => s.x0).sort((a, b) => a - b);
  close(lines, [180, 813, 900]); // the natural frequencies and the operating speed, in rpm
});

test('sweep in the defaults: mm, Hz, 0-peak give the API numbers unchanged', () => {
  const fig = buildFigure(specById(SCHEMA.figures, 'sweep'), { sweep: SWEEP });
  close(fig.data[1].x, SWEEP.f_hz);
  close(fig.data[1].y, SWEEP.with_impact.x1_mm);
  assert.equal(axes(fig.layout, 'yaxis')[0].title.text, 'x₁ amplitude 0-pk [mm]');
});

test('period: five panels; φ stays in rad whatever the length unit', () => {
  const fig = buildFigure(specById(SCHEMA.figures, 'period'), { steady: SOLVE.period }, { len: 'um', freq: 'Hz', amp: '0pk' });
  assert.equal(fig.data.length, 10);
  const ys = axes(fig.layout, 'yaxis').map((a) => a.title.text);
  assert.deepEqual(ys, ['x₁ [µm]', 'y₁ [µm]', 'x₂ [µm]', 'y₂ [µm]', 'φ [rad]']);
  const phiWith = fig.data.find((t) => t.yaxis === 'y5' && t.name === 'with impact');
  close(phiWith.y, SOLVE.period.with_impact.phi_rad);
  const x1With = fig.data.find((t) => t.yaxis === 'y' && t.name === 'with impact');
  close(x1With.y, SOLVE.period.with_impact.x1_mm.map((v) => v * 1000));
  close(x1With.x, SOLVE.period.t_s);
});

test('fig9 shows forces in kN and moments in kN·m; milliseconds scale the time axis', () => {
  const fig = buildFigure(specById(SCHEMA.figures, 'fig9'), { impact: SOLVE.period }, { time: 'ms' });
  assert.deepEqual(fig.data.map((t) => t.name), ['F_x', 'F_y', 'M_1']);
  close(fig.data[0].y, SOLVE.period.Fx_N.map((v) => v / 1000));
  close(fig.data[2].x, SOLVE.period.t_s.map((v) => v * 1000));
  assert.deepEqual(axes(fig.layout, 'yaxis').map((a) => a.title.text.split(' ').pop()), ['[kN]', '[kN]', '[kN·m]']);
});

test('unitOf reads the conversions the axis carries: a fixed unit wins, an amplitude doubles for p-p', () => {
  const sweep = specById(SCHEMA.figures, 'sweep');
  const y = sweep.panels[0].y;
  assert.deepEqual(unitOf(y, { len: 'um', amp: 'pp' }), [2000, 'µm']);
  assert.deepEqual(unitOf(y, { len: 'mm', amp: '0pk' }), [1, 'mm']);
  assert.deepEqual(unitOf({ ...y, unit: '°' }, { len: 'um', amp: 'pp' }), [1, '°']);
});
