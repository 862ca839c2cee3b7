// The page-level actions the tab modules call (filled in by main.js, which wires the modules):
// they change the scenario, solve, keep the URL in step and tell which tab is shown.

import { S } from './store.js';
import { paramDiff } from './view.js';
import { preset } from './schema.js';

export const app = {
  /** set scenario fields (the panel follows), solve and run the heavy requests: (values, {live}) */
  setParams: null,
  /** fields a solve computed into the inputs, without solving again: (values) */
  adoptParams: null,
  /** the same machine at another speed (or n only, as the page says): (rpm) */
  moveSpeed: null,
  /** solve the current inputs: (live) */
  requestSolve: null,
  /** run the visible tab's heavy requests after this delay: (ms) */
  scheduleHeavy: null,
  /** the URL hash follows the state */
  syncURL: null,
  /** the speeds the same machine can run at changed (a solve, the speed mode): the speed slider follows */
  speedRangeChanged: null,
  /** a tab's content is out of date; drawn now when shown, else when it is shown: (tabId) */
  invalidate: null,
};

export const activeTab = () => S.state.view.tab;
export const presetParams = (name = S.state.preset) => preset(name).params;
/** the body every scenario request carries: the preset and the fields that differ from it */
export const scenarioBody = (name = S.state.preset, params = S.state.params) => ({ preset: name, params: paramDiff(params, presetParams(name)) });
