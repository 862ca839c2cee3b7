// CSV exports (static/js/lib/csv.js): a spreadsheet reads every cell as data, never as a formula.
import { test } from 'node:test';
import assert from 'node:assert/strict';

import { cell, commentLine, textCell } from '../../static/js/lib/csv.js';

test('text that a spreadsheet would run as a formula gets a leading quote', () => {
  assert.equal(textCell('=HYPERLINK("http://x")'), `"'=HYPERLINK(""http://x"")"`);
  for (const start of ['+', '-', '@', '\t', '\r']) assert.ok(textCell(`${start}1`).replace(/^"/, '').startsWith(`'${start}`), start);
  assert.equal(textCell('x1 [mm]'), 'x1 [mm]');
});

test('commas, quotes and line breaks are quoted', () => {
  assert.equal(textCell('a,b'), '"a,b"');
  assert.equal(textCell('say "hi"'), '"say ""hi"""');
});

test('numbers stay numbers, negative ones too; empty cells stay empty', () => {
  const fmt = (v) => String(Number(v.toPrecision(6)));
  assert.equal(cell(-3.5, fmt), '-3.5');
  assert.equal(cell(null, fmt), '');
  assert.equal(cell('-3.5', fmt), "'-3.5");
});

test('a context line is one quoted cell: a crafted link cannot add a formula cell', () => {
  const line = commentLine('link: http://h/#v=1,=HYPERLINK("http://evil")');
  assert.equal(line, '"# link: http://h/#v=1,=HYPERLINK(""http://evil"")"');
  assert.equal(commentLine('two\nlines'), '"# two lines"');
});
