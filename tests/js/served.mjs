// What the server serves, for the JavaScript unit tests: GET /api/schema's document and POST /api/solve's
// body for the default preset, as the library builds them (flipflow.schema(), Model.solve().api_body; no
// server). Read from $FLIPFLOW_SERVED_JSON when tests/app/web/test_js.py wrote it once for all files, else
// computed by the checkout's Python (.venv/bin/python, or python3). Never a copy kept beside the tests.
import { execFileSync } from 'node:child_process';
import { existsSync, readFileSync } from 'node:fs';
import { fileURLToPath } from 'node:url';
import path from 'node:path';

export const REPO = path.resolve(path.dirname(fileURLToPath(import.meta.url)), '..', '..');
export const PYTHON_CODE = 'import json, flipflow\n'
  + 'solve = flipflow.Model(flipflow.load_preset("paper-calibrated")).solve().api_body\n'
  + 'print(json.dumps({"schema": flipflow.schema(), "solve": solve}))';

function load() {
  const file = process.env.FLIPFLOW_SERVED_JSON;
  if (file) return JSON.parse(readFileSync(file, 'utf8'));
  const venv = path.join(REPO, '.venv', 'bin', 'python');
  const python = existsSync(venv) ? venv : 'python3';
  return JSON.parse(execFileSync(python, ['-c', PYTHON_CODE], { cwd: REPO, encoding: 'utf8', maxBuffer: 64 << 20 }));
}

const served = load();
export const SCHEMA = served.schema;
export const SOLVE = served.solve;

/** a minimal `document` for the modules that read the page at import (view.js: the tab buttons of
 *  static/index.html, read from the real file) */
export function pageDocument() {
  const html = readFileSync(path.join(REPO, 'static', 'index.html'), 'utf8');
  const tabs = [...html.matchAll(/<button[^>]*\sdata-tab="([^"]+)"/g)].map((m) => ({ dataset: { tab: m[1] } }));
  return { querySelectorAll: (sel) => (sel === '.tabs button[data-tab]' ? tabs : []), baseURI: 'http://127.0.0.1/' };
}
