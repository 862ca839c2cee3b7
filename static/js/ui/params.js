// The parameter panel: every scenario field of the schema as slider + number box (or select), grouped,
// with its symbol, unit, help, provenance badge, reset button and the API's error for that field.

import { el } from '../lib/dom.js';
import { field, rangeError, schema } from '../lib/schema.js';
import { fmtNum } from '../lib/units.js';

const N = 1000; // slider positions

const roundSig = (v, sig) => (v === 0 ? 0 : Number(v.toPrecision(sig)));

/** slider position <-> value: log for the schema's log fields (with a zero stop when min is 0), else linear */
export function makeScale(lo, hi, log) {
  const clamp = (v) => Math.min(hi, Math.max(lo, v));
  if (log && lo > 0) {
    const r = Math.log(hi / lo);
    return {
      kind: 'log',
      toPos: (v) => Math.round(N * Math.log(Math.max(v, lo) / lo) / r),
      fromPos: (p) => (p <= 0 ? lo : p >= N ? hi : clamp(roundSig(lo * Math.exp(r * p / N), 3))),
    };
  }
  if (log) {
    const floor = hi * 1e-7;
    const r = Math.log(hi / floor);
    return {
      kind: 'log0',
      toPos: (v) => (v <= 0 ? 0 : v <= floor ? 1 : Math.round(1 + (N - 1) * Math.log(v / floor) / r)),
      fromPos: (p) => (p <= 0 ? 0 : p >= N ? hi : roundSig(floor * Math.exp(r * (p - 1) / (N - 1)), 3)),
    };
  }
  const step = Math.pow(10, Math.floor(Math.log10((hi - lo) / N)));
  const decimals = Math.max(0, -Math.round(Math.log10(step)));
  return {
    kind: 'lin',
    toPos: (v) => Math.round((Math.min(hi, Math.max(lo, v)) - lo) / (hi - lo) * N),
    fromPos: (p) => clamp(Number((Math.round((lo + (hi - lo) * p / N) / step) * step).toFixed(decimals))),
  };
}

export class ParamPanel {
  /**
   * @param root container element
   * @param onChange (name, value, {live}) => void
   * @param onToggleGroup (collapsedIds) => void
   */
  constructor(root, onChange, onToggleGroup) {
    this.root = root;
    this.onChange = onChange;
    this.onToggleGroup = onToggleGroup;
    this.rows = {};
    this.localErrors = {}; // name -> why the box's value was refused before sending
    this.build();
  }

  build() {
    const sc = schema();
    this.root.textContent = '';
    const options = Object.entries(sc.options || {});
    for (const g of sc.groups) {
      const details = el('details', { class: 'group', 'data-group': g.id, open: true }, el('summary', { text: g.title }));
      for (const f of sc.fields) if (f.group === g.id) details.append(this.numericRow(f));
      for (const [name, o] of options) if (o.group === g.id) details.append(this.optionRow(name, o));
      details.addEventListener('toggle', () => this.onToggleGroup(this.collapsed()));
      this.root.append(details);
    }
  }

  collapsed() {
    return [...this.root.querySelectorAll('details.group')].filter((d) => !d.open).map((d) => d.dataset.group);
  }

  setCollapsed(ids) {
    for (const d of this.root.querySelectorAll('details.group')) d.open = !ids.includes(d.dataset.group);
  }

  rowParts(name) {
    const badge = el('span', { class: 'badge' });
    const reset = el('button', { class: 'reset', type: 'button', title: 'reset to the preset value', 'aria-label': `reset ${name}`, text: '↺' });
    const err = el('div', { class: 'f-err', role: 'alert' });
    err.hidden = true;
    reset.addEventListener('click', () => {
      delete this.localErrors[name];
      this.onChange(name, this.presetParams[name], { live: false, reset: true });
    });
    return { badge, reset, err };
  }

  optionRow(name, o) {
    const { badge, reset, err } = this.rowParts(name);
    const row = el('div', { class: 'field', 'data-field': name, title: o.help });
    const sel = el('select', { class: 'opt', name, 'aria-label': name, title: o.help });
    for (const c of o.values) sel.append(el('option', { value: c, text: c }));
    sel.addEventListener('change', () => this.onChange(name, sel.value, { live: false }));
    row.append(el('div', { class: 'f-head' }, el('span', { class: 'desc', text: o.label || name }), badge, reset),
      el('div', { class: 'f-ctl' }, sel), el('div', { class: 'help', text: o.help }), err);
    this.rows[name] = { name, row, badge, reset, err, options: true, select: sel };
    return row;
  }

  numericRow(f) {
    const name = f.name;
    const { badge, reset, err } = this.rowParts(name);
    const scale = makeScale(f.min, f.max, f.log);
    const row = el('div', { class: 'field', 'data-field': name });
    const range = `valid ${fmtNum(f.min)} … ${fmtNum(f.max)}${f.unit && f.unit !== '-' ? ` ${f.unit}` : ''}`;
    const head = el('div', { class: 'f-head' },
      el('span', { class: 'sym', text: f.symbol }), el('span', { class: 'desc', text: f.label, title: `${f.help} (${range})` }),
      scale.kind === 'lin' ? null : el('span', { class: 'logtag', text: 'log', title: 'logarithmic slider' }), badge, reset);
    const slider = el('input', { type: 'range', min: '0', max: String(N), step: '1', name, 'aria-label': `${name} slider` });
    const num = el('input', { type: 'text', class: 'num', name, inputmode: 'decimal', spellcheck: 'false', autocomplete: 'off',
      'aria-label': name, title: `${f.help}; ${range}` });
    slider.addEventListener('input', () => {
      const v = scale.fromPos(Number(slider.value));
      num.value = fmtNum(v);
      delete this.localErrors[name];
      this.clearError(name);
      this.onChange(name, v, { live: true });
    });
    slider.addEventListener('change', () => this.onChange(name, scale.fromPos(Number(slider.value)), { live: false, settle: true }));
    num.addEventListener('change', () => this.commit(name)); // also fires on Enter
    row.append(head, el('div', { class: 'f-ctl' }, slider, num, el('span', { class: 'unit', text: f.unit === '-' ? '–' : f.unit })),
      el('div', { class: 'help', text: f.help }), err);
    this.rows[name] = { name, row, badge, reset, err, options: false, slider, num, scale };
    return row;
  }

  /** a typed value: refused before sending (the scenario keeps its last valid value) or sent */
  commit(name) {
    const r = this.rows[name];
    const text = r.num.value.trim().replace(',', '.');
    const v = Number(text);
    const f = field(name);
    const bad = text === '' || !Number.isFinite(v) ? `“${r.num.value}” is not a number`
      : rangeError(f, v) ? `${fmtNum(v)} is outside the valid range ${fmtNum(f.min)} … ${fmtNum(f.max)}` : null;
    if (bad) {
      this.localErrors[name] = bad;
      this.showError(name, bad);
      return;
    }
    delete this.localErrors[name];
    r.slider.value = String(r.scale.toPos(v));
    this.onChange(name, v, { live: false });
  }

  /** show values, provenance badges and reset buttons */
  setValues(params, presetParams, provenance) {
    this.localErrors = {}; // every box gets a valid value
    this.presetParams = presetParams;
    this.provenance = provenance;
    for (const name of Object.keys(this.rows)) this.setValue(name, params[name]);
  }

  setValue(name, v) {
    const r = this.rows[name];
    if (!r) return;
    if (r.options) r.select.value = v;
    else {
      if (document.activeElement !== r.num || r.num.value === '' || Number(r.num.value) !== v) r.num.value = fmtNum(v);
      if (document.activeElement !== r.slider) r.slider.value = String(r.scale.toPos(v));
    }
    const base = this.presetParams[name];
    const changed = base !== v;
    const prov = this.provenance[name] || '';
    const own = this.ownProvenance ? this.ownProvenance()[name] : null; // e.g. calibrated, while the field keeps the fitted value
    const kind = own && own.value === v ? own.text.split(':')[0].trim() : changed ? 'user' : (prov.split(':')[0].trim() || 'paper');
    r.badge.className = `badge b-${kind}`;
    r.badge.textContent = kind;
    r.badge.title = own && own.value === v ? own.text : changed ? `user: changed from the preset value ${fmtNum(base)} (preset: ${prov})` : prov;
    r.row.classList.toggle('changed', changed);
    r.reset.disabled = !changed;
    r.reset.title = changed ? `reset to the preset value ${r.options ? base : fmtNum(base)}` : 'preset value';
  }

  clearError(name) {
    const r = this.rows[name];
    if (r.err.hidden && !r.row.classList.contains('has-error')) return; // nothing shown: no style work on every solve
    r.err.hidden = true;
    r.err.textContent = '';
    r.row.classList.remove('has-error');
    (r.num || r.select).classList.remove('bad');
  }

  showError(name, reason) {
    const r = this.rows[name];
    if (!r) return false;
    r.err.textContent = reason;
    r.err.hidden = false;
    r.row.classList.add('has-error');
    (r.num || r.select).classList.add('bad');
    const group = r.row.closest('details');
    if (group && !group.open) group.open = true;
    return true;
  }

  /** errors: [{field, reason}] from the server, shown beside the boxes' own (a value refused before
   * it was sent stays marked until it is corrected); returns those that name no field of the panel */
  setErrors(errors) {
    for (const name of Object.keys(this.rows)) this.clearError(name);
    for (const [name, reason] of Object.entries(this.localErrors)) this.showError(name, reason);
    const rest = [];
    for (const e of errors || []) if (!this.showError(e.field, e.reason)) rest.push(e);
    return rest;
  }

  /** show the rows matching a filter text (name, symbol or description) */
  filter(text) {
    const t = text.trim().toLowerCase();
    for (const [name, r] of Object.entries(this.rows)) {
      const f = field(name);
      const hay = `${name} ${f ? `${f.symbol} ${f.label} ${f.help}` : ''}`.toLowerCase();
      r.row.hidden = !!t && !hay.includes(t);
    }
    for (const g of this.root.querySelectorAll('details.group')) {
      const any = [...g.querySelectorAll('.field')].some((row) => !row.hidden);
      g.hidden = !any;
      if (t && any) g.open = true;
    }
  }
}
