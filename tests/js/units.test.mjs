// The dashboard's unit conversions (static/js/lib/units.js): every factor between the API's units
// (mm 0-peak, rad for φ, Hz) and the display units (mm | µm, Hz | rpm, 0-peak | peak-to-peak), all
// configured from the served schema's `dofs` and `presentation` (core/presentation.py).
import { test } from 'node:test';
import assert from 'node:assert/strict';

import { DEFAULT_UNITS, DOFS, DOF_LABEL, LINEAR_DOFS, Units, apiUnit, configureUnits, fmtExp, fmtExport, fmtNum, fmtPct, hzToRpm, isLength,
  mToMm, rpmToHz, seriesKey, statKey } from '../../static/js/lib/units.js';
import { SCHEMA } from './served.mjs';

configureUnits(SCHEMA);

test('the DOFs, their symbols and the page toggles come from the schema', () => {
  assert.deepEqual(DOFS, ['x1', 'y1', 'x2', 'y2', 'phi']);
  assert.deepEqual(LINEAR_DOFS, ['x1', 'y1', 'x2', 'y2']);
  assert.deepEqual(DOF_LABEL, { x1: 'x₁', y1: 'y₁', x2: 'x₂', y2: 'y₂', phi: 'φ' });
  assert.deepEqual(DEFAULT_UNITS, { len: 'mm', freq: 'Hz', amp: '0pk' });
});

test('a rule changed in the schema changes the conversion: nothing is hard-coded in units.js', () => {
  const changed = structuredClone(SCHEMA);
  changed.dofs.find((d) => d.name === 'phi').unit = 'mm'; // φ served as a length
  changed.presentation.factors.find((f) => f.from === 'mm' && f.to === 'um').factor = 10;
  changed.presentation.factors.find((f) => f.from === 'Hz' && f.to === 'rpm').factor = 2;
  changed.presentation.default_units.len = 'um';
  try {
    configureUnits(changed);
    assert.ok(isLength('phi'));
    assert.equal(LINEAR_DOFS.length, 5);
    const u = new Units({});
    assert.equal(u.len, 'um');
    assert.equal(u.disp('phi', 3), 30);
    assert.equal(u.dispUnit('phi'), 'µm');
    assert.equal(new Units({ freq: 'rpm' }).freq_(5), 10);
  } finally {
    configureUnits(SCHEMA);
  }
  assert.ok(!isLength('phi'));
  assert.equal(new Units({ len: 'um' }).disp('phi', 3), 3);
});

test('every DOF of the schema: its series key carries its API unit', () => {
  for (const d of SCHEMA.dofs) {
    assert.equal(seriesKey(d.name), `${d.name}_${d.unit}`);
    assert.equal(isLength(d.name), d.unit === SCHEMA.presentation.length_unit);
  }
});

test('API keys: φ in rad, the other degrees of freedom in mm', () => {
  assert.equal(apiUnit('phi'), 'rad');
  assert.equal(apiUnit('y2'), 'mm');
  assert.equal(seriesKey('x1'), 'x1_mm');
  assert.equal(seriesKey('phi'), 'phi_rad');
  assert.equal(statKey('y1', 'amplitude'), 'amplitude_mm');
});

test('defaults: mm, Hz, 0-peak; unknown choices fall back to them', () => {
  const u = new Units({ len: 'inch', freq: 'RPM', amp: 'rms' });
  assert.deepEqual([u.len, u.freq, u.amp], ['mm', 'Hz', '0pk']);
  assert.deepEqual([u.lenFactor, u.ampFactor], [1, 1]);
});

test('µm and peak-to-peak multiply a 0-peak mm amplitude by 1000 and 2; φ keeps rad', () => {
  const u = new Units({ len: 'um', freq: 'Hz', amp: 'pp' });
  assert.equal(u.disp('x2', 1.5), 1500);
  assert.equal(u.ampl('x2', 1.5), 3000);
  assert.equal(u.ampl('phi', 0.002), 0.004);
  assert.equal(u.disp('phi', 0.002), 0.002);
  assert.equal(u.amplToMm(3000), 1.5);
  assert.equal(u.lenOfM(0.0015), 1500);
  assert.equal(u.dispUnit('phi'), 'rad');
  assert.equal(u.lenLabel, 'µm');
  assert.equal(u.ampShort, 'p-p');
});

test('rpm is 60 × Hz, both ways', () => {
  const u = new Units({ freq: 'rpm' });
  assert.equal(u.freq_(13.55), 813);
  assert.equal(u.freqToHz(813), 13.55);
  assert.equal(hzToRpm(1), 60);
  assert.equal(rpmToHz(60), 1);
  assert.equal(mToMm(0.001), 1);
  assert.equal(u.fmtFreq(13.55), '813.0');
  assert.equal(new Units({}).fmtFreq(13.55), '13.550');
});

test('number formats: boxes, exports, percent, exponents', () => {
  assert.equal(fmtNum(3511000), '3.511e6');
  assert.equal(fmtNum(0.1234567), '0.12346');
  assert.equal(fmtNum(0), '0');
  assert.equal(fmtExport(1 / 3), '0.333333');
  assert.equal(fmtExport(null), '');
  assert.equal(fmtPct(0.04344), '+4.34 %');
  assert.equal(fmtPct(-0.1, 1), '-10.0 %');
  assert.equal(fmtExp(0.000123), '1.230e-4');
  assert.equal(new Units({ len: 'um' }).fmtDisp('x1', 12.345), '12.3');
  assert.equal(new Units({}).fmtDisp('x1', Number.NaN), '—');
});

test('lengths from the API (mm): the length toggle, the 0-pk / p-p toggle and their text', () => {
  const u = new Units({ len: 'um', amp: 'pp' });
  assert.equal(u.len_(4.5), 4500);
  assert.equal(u.lenAmpl(4.5), 9000);
  assert.equal(u.fmtLen(4500.04), '4500.0');
  const mm = new Units({});
  assert.equal(mm.lenAmpl(4.5), 4.5);
  assert.equal(mm.fmtLen(4.5), '4.500');
  assert.equal(mm.fmtLen(Number.NaN), '—');
  assert.equal(u.fmtDisp('phi', 0.0123), '1.230e-2');
});
