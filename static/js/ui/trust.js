// The first screen's line on how far the model is validated: the verdict counts of the validation
// report's reproduction table (GET /api/report/summary, computed by the server from the report's own
// data), linking to the report's summary.

import { $ } from '../lib/dom.js';
import { getJSON } from '../lib/request.js';

/** "9 of the paper's 71 figures reproduce, 22 contradict the model" into #trust-line, once */
export async function showTrustLine() {
  const box = $('#trust-line');
  try {
    const s = await getJSON('/api/report/summary');
    const c = s.counts;
    box.href = `report#${s.section}`;
    box.dataset.reproduced = String(c.reproduced);
    box.dataset.contradicts = String(c['contradicts the model']);
    box.dataset.figures = String(s.figures);
    box.textContent = `Validation: ${c.reproduced} of the paper's ${s.figures} figures reproduce, `
      + `${c['contradicts the model']} contradict the model (${s.preset}) — see the report`;
    box.hidden = false;
  } catch (_) {
    box.hidden = true; // the report's link in the top bar stays
  }
}
