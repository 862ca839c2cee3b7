// Steady-state tab: the period of the five DOFs, the impact force and the centroid trajectories of
// the solve on screen (case A grey). Redrawn with every solve while shown; data-only redraws while dragging.

import { $ } from '../lib/dom.js';
import { S, units } from '../lib/store.js';
import { plotForce, plotPeriod, plotTrajectory } from '../plots/figs.js';

export default {
  id: 'steady',
  init() {},
  onSolved() { return true; },
  draw() {
    if (!S.res) return null;
    const u = units();
    const a = S.caseA && S.caseA.solve;
    return Promise.all([plotPeriod($('#plot-period'), S.res, u, a), plotForce($('#plot-force'), S.res, u, a), plotTrajectory($('#plot-traj'), S.res, u, a)]);
  },
};
