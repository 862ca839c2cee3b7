// The body of POST /api/solve: the scenario, the design-check inputs and the page's design targets (kpi_bands:
// an old link's bands, a view of the targets).

import { S } from './lib/store.js';
import { scenarioBody } from './lib/app.js';
import { checksBody } from './tabs/checks.js';
import { targetsBody } from './ui/targets.js';

export function solveBody(name = S.state.preset, params = S.state.params) {
  const bands = S.state.view.kpi_bands;
  return { ...scenarioBody(name, params), checks: checksBody(), ...(Object.keys(bands).length ? { kpi_bands: bands } : {}), ...targetsBody() };
}
