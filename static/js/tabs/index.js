// Every tab module, by the data-tab of its panel.

import assistant from './assistant.js';
import calibrate from './calibrate.js';
import campbell from './campbell.js';
import checks from './checks.js';
import measure from './measure.js';
import runup from './runup.js';
import space from './space.js';
import springs from './springs.js';
import steady from './steady.js';
import study from './study.js';
import sweep from './sweep.js';
import transient from './transient.js';
import viewer from './viewer.js';
import windowTab from './window.js';

export const TAB = Object.fromEntries([steady, transient, sweep, campbell, study, checks, windowTab, runup, springs, space, calibrate, measure, assistant, viewer].map((t) => [t.id, t]));
export const tabs = () => Object.values(TAB);
