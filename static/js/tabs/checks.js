// Design-checks tab: resonance margins and indicators of /api/solve's design_checks; its inputs
// (margin, rubber height, allowed strains) go with every solve.

import { $ } from '../lib/dom.js';
import { flag, readNumber, setValue } from '../lib/inputs.js';
import { reqField } from '../lib/schema.js';
import { S, units, view } from '../lib/store.js';
import { app } from '../lib/app.js';
import { clone } from '../lib/view.js';
import { tableButton } from '../lib/export.js';
import { fromPercent, mToMm, mmToM, toPercent } from '../lib/units.js';
import { checksTables, checksSummary, renderIndicators, renderResonance } from '../ui/checks.js';

const INPUTS = ['#chk-margin', '#chk-h', '#chk-shear', '#chk-comp'];

/** the design-check inputs of /api/solve; h from the spring designer when asked */
export function checksBody() {
  const c = view().checks;
  return { resonance_margin: c.resonance_margin, rubber_height_m: c.use_spring_h ? mmToM(view().springs.h_mm) : c.rubber_height_m,
    allowed_shear_strain: c.allowed_shear_strain, allowed_compression_strain: c.allowed_compression_strain };
}

function writeInputs() {
  const c = view().checks;
  setValue('#chk-margin', toPercent(c.resonance_margin));
  const useH = c.use_spring_h;
  setValue('#chk-h', mToMm(useH ? mmToM(view().springs.h_mm) : c.rubber_height_m));
  $('#chk-h').disabled = useH;
  $('#chk-h').title = useH ? 'h of the rubber-spring designer (uncheck to enter h here)' : reqField('checks', 'rubber_height_m').help || '';
  $('#chk-use-h').checked = useH;
  $('#sp-use-h').checked = useH;
  setValue('#chk-shear', c.allowed_shear_strain);
  setValue('#chk-comp', c.allowed_compression_strain);
}

function read() {
  const c = view().checks;
  const m = readNumber('#chk-margin', reqField('checks', 'resonance_margin'), { toShown: toPercent });
  if (m !== null) c.resonance_margin = fromPercent(m);
  if (!c.use_spring_h) {
    const h = readNumber('#chk-h', reqField('checks', 'rubber_height_m'), { toShown: mToMm });
    if (h !== null) c.rubber_height_m = mmToM(h);
  }
  const sh = readNumber('#chk-shear', reqField('checks', 'allowed_shear_strain'));
  if (sh !== null) c.allowed_shear_strain = sh;
  const co = readNumber('#chk-comp', reqField('checks', 'allowed_compression_strain'));
  if (co !== null) c.allowed_compression_strain = co;
  app.syncURL();
  app.requestSolve(false);
}

/** the strain check takes h from the spring designer (when it is inside the check's range) */
export function setUseSpringH(on) {
  const c = view().checks;
  const meta = reqField('checks', 'rubber_height_m');
  if (on && mmToM(view().springs.h_mm) > meta.max) { flag('#sp-h', `the strain check takes h ≤ ${mToMm(meta.max)} mm`); on = false; }
  c.use_spring_h = on;
  writeInputs();
  app.syncURL();
  app.requestSolve(false);
}

export default {
  id: 'checks',
  init() {
    for (const id of INPUTS) $(id).addEventListener('change', read);
    $('#chk-use-h').addEventListener('change', (e) => setUseSpringH(e.target.checked));
    $('#sp-use-h').addEventListener('change', (e) => setUseSpringH(e.target.checked));
    $('#chk-defaults').addEventListener('click', () => {
      view().checks = clone(S.defaults.checks);
      for (const id of INPUTS) flag(id, null);
      writeInputs();
      app.syncURL();
      app.requestSolve(false);
    });
    tableButton($('#checks-csv'), 'flipflow-design-checks', () => (S.res && S.res.design_checks
      ? checksTables(S.res.design_checks, units(), S.res.excitation_force_N) : 'no design checks yet: they come with the first solve of valid inputs'));
  },
  writeInputs,
  /** the tab's flag (number of flagged checks) follows every solve */
  onSolved() {
    const dc = S.res && S.res.design_checks;
    const tabFlag = $('#checks-tab-flag');
    if (!dc) { tabFlag.hidden = true; return false; }
    const n = dc.resonance_margins.filter((r) => r.flagged).length + (dc.spring_strain.shear_ok ? 0 : 1) + (dc.spring_strain.compression_ok ? 0 : 1);
    tabFlag.hidden = !n;
    tabFlag.textContent = String(n);
    tabFlag.title = `${n} design check${n > 1 ? 's' : ''} flagged`;
    return true;
  },
  draw() {
    const dc = S.res && S.res.design_checks;
    if (!dc) return null;
    const u = units();
    renderResonance($('#resonance'), dc, u);
    renderIndicators($('#indicators'), dc, u, S.res.excitation_force_N);
    $('#checks-summary').innerHTML = checksSummary(dc);
    return null;
  },
};
