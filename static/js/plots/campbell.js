// The Campbell diagram: the "campbell" figure spec of the schema (app/figures/specs.py) drawn by figures.js
// from the solve's design_checks.campbell, where the core computed the crossings (n = 60·f_n/k), their
// distances from the operating speed and the diagram's speed range.

import { buildFigure, specById } from '../figures.js';
import { schema } from '../lib/schema.js';
import { drawPlot } from './kit.js';

/** the diagram of one solve's `design_checks.campbell` block, on the page's units, without title or export size */
export function plotCampbell(div, campbell, units) {
  const fig = buildFigure(specById(schema().figures, 'campbell'), { campbell }, { len: units.len, freq: units.freq, amp: units.amp },
    { title: false, xRange: campbell.speed_range_hz, revision: `campbell-${units.freq}` });
  delete fig.layout.height;
  return drawPlot(div, fig.data, fig.layout);
}
