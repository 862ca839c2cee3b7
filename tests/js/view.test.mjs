// The dashboard's view (static/js/lib/view.js): its defaults from the served schema, the typed merge of a
// stored or linked view, and the page state in the URL hash — a share link's state round-trips.
import { test } from 'node:test';
import assert from 'node:assert/strict';

import { SCHEMA, pageDocument } from './served.mjs';

globalThis.document = pageDocument();
const { useSchema, preset } = await import('../../static/js/lib/schema.js');
const { TABS, clone, decodeHash, defaultView, encodeHash, mergeView } = await import('../../static/js/lib/view.js');
useSchema(SCHEMA);

const NAME = SCHEMA.default_preset;
const PARAMS = preset(NAME).params;
const DEF = defaultView(PARAMS, { field: 'material_mass_kg', values: [5000, 6000, 7000] });

test('the tabs are the page buttons; the default view takes its units from the schema', () => {
  assert.ok(TABS.includes('steady') && TABS.includes('sweep') && TABS.includes('viewer'), TABS.join());
  assert.deepEqual(DEF.units, { len: 'mm', freq: 'Hz', amp: '0pk' });
  assert.equal(DEF.sweep.f_min_hz, SCHEMA.requests.sweep.f_min_hz.default);
  assert.equal(DEF.tab, 'steady');
});

test('a page state round-trips through the URL hash: preset, changed params, units, tab, targets', () => {
  const view = clone(DEF);
  view.units = { len: 'um', freq: 'rpm', amp: 'pp' };
  view.tab = 'sweep';
  view.sweep.f_max_hz = 25;
  view.targets = { machine_index: { pass: [3.5, 5], warn: [3, 5.5] } };
  const params = { ...PARAMS, material_mass_kg: 7000, k2x_N_per_m: 4.5e6 };
  const hash = encodeHash({ preset: NAME, params, view }, PARAMS, DEF);
  assert.match(hash, /^#preset=/);
  assert.match(hash, /material_mass_kg=7000/);
  assert.match(hash, /v\.units\.len=um/);
  assert.doesNotMatch(hash, /speed_rpm=/); // unchanged params stay out of the link
  const back = decodeHash(hash, DEF);
  assert.equal(back.preset, NAME);
  assert.deepEqual(back.params, params);
  assert.deepEqual(back.view, view);
});

test('the default view encodes to the preset alone, and decodes to the default view', () => {
  const hash = encodeHash({ preset: NAME, params: PARAMS, view: DEF }, PARAMS, DEF);
  assert.equal(hash, `#preset=${NAME}`);
  assert.deepEqual(decodeHash(hash, DEF).view, DEF);
});

test('a mangled link keeps what it can: bad numbers, unknown units and tabs fall back to the defaults', () => {
  const back = decodeHash(`#preset=${NAME}&material_mass_kg=7e3x&v.units.len=inch&v.units.freq=rpm&v.tab=nope&v.sweep.f_max_hz=1e9`, DEF);
  assert.equal(back.params.material_mass_kg, PARAMS.material_mass_kg);
  assert.equal(back.view.units.freq, 'rpm');
  assert.equal(back.view.tab, 'steady');
  assert.equal(back.view.sweep.f_max_hz, DEF.sweep.f_max_hz); // outside the request's bounds
  assert.equal(decodeHash('#preset=no-such-preset', DEF), null);
  assert.equal(decodeHash('', DEF), null);
});

test('a stored view is merged by type over the defaults: unknown keys dropped, wrong types replaced', () => {
  const out = mergeView({ tab: 'window', units: { len: 'um' }, sweep: { n_points: 'many' }, nonsense: 1 }, DEF);
  assert.equal(out.tab, 'window');
  assert.equal(out.units.len, 'um');
  assert.equal(out.units.amp, DEF.units.amp);
  assert.equal(out.sweep.n_points, DEF.sweep.n_points);
  assert.ok(!('nonsense' in out));
});
