// The headline figures (static/js/ui/tables.js renderKeyFigures) for a served solve body: each value in the
// unit its label names (B = |S| in µm under "µm"), from the API's SI and mm values.
import { test } from 'node:test';
import assert from 'node:assert/strict';

import { SCHEMA, SOLVE, pageDocument } from './served.mjs';

globalThis.document = pageDocument();
const { useSchema } = await import('../../static/js/lib/schema.js');
const { Units } = await import('../../static/js/lib/units.js');
const { renderKeyFigures } = await import('../../static/js/ui/tables.js');
useSchema(SCHEMA);

/** {key: [value text, unit text]} of the rendered key figures */
function figures(units) {
  const root = {};
  renderKeyFigures(root, SOLVE, units);
  const out = {};
  for (const m of root.innerHTML.matchAll(/data-key="([^"]+)"[^>]*>.*?<span class="kv">([^<]*)<\/span><span class="ku">([^<]*)<\/span>/g)) out[m[1]] = [m[2], m[3]];
  return out;
}

test('B in µm under µm, in mm under mm', () => {
  const um = figures(new Units({ len: 'um' }))['B_m'];
  assert.deepEqual(um, [(SOLVE.B_m * 1e6).toFixed(1), 'µm']);
  const mm = figures(new Units({ len: 'mm' }))['B_m'];
  assert.deepEqual(mm, [(SOLVE.B_m * 1e3).toFixed(3), 'mm']);
});

test('the operating frequency follows the frequency toggle; P is in kN', () => {
  const rpm = figures(new Units({ freq: 'rpm' }));
  assert.deepEqual(rpm.operating_frequency, [(SOLVE.operating_frequency_hz * 60).toFixed(1), 'rpm']);
  assert.deepEqual(rpm.excitation_force_N, [(SOLVE.excitation_force_N / 1000).toFixed(1), 'kN']);
});
