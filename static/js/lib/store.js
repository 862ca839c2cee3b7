// The dashboard's store: the page state (preset, params, view), the results on screen, and named events.
//
// Events: main.js emits 'params' (a scenario input changed) and 'units' (a unit toggle); no module
// listens to them today (on() has no caller). A change reaches the tabs by direct calls instead: main.js
// afterParams calls each tab's onParams, syncs the URL and sends the solve (live.js requestSolve).

import { Units } from './units.js';

export const S = {
  state: { preset: null, params: {}, view: null },
  defaults: null, // the default view
  res: null, // the /api/solve result on screen
  invalid: false, // the last solve was refused (422)
  caseA: null, // {preset, params, solve, sweep, time, keys}
  sweep: null, time: null, // the amplitude–frequency sweep and the transient shown (accumulated from their streams)
  window: null, runup: null, springs: null, // {key, body, res} of the operating window, run-up and spring designer shown
  move: null, // a speed move being solved: {base (the params it started from), rpm, done (released)}
  inputSeq: 0, inputAt: 0,
  timing: {},
};

const handlers = {};

export function on(name, fn) { (handlers[name] = handlers[name] || []).push(fn); }

export function emit(name, detail) { for (const fn of handlers[name] || []) fn(detail); }

export const units = () => new Units(S.state.view.units);
export const view = () => S.state.view;
