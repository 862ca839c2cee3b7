// The parameter panel: every scenario field of the schema as slider + number box (or select), grouped,
// with its symbol, unit, help, provenance badge, reset button and the API's error for that field.

import { el } from '../lib/dom.js';
import { CITATION, citedSections } from '../lib/citations.js';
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
    const row = el('div', { class: 'field', 'data-field': name });
    const widen = el('button', { class: 'widen', type: 'button', 'aria-label': `${name}: slider over the whole valid range`, text: '↔' });
    const logtag = el('span', { class: 'logtag', text: 'log', title: 'logarithmic slider' });
    const desc = el('span', { class: 'desc', text: f.label, title: f.help });
    const head = el('div', { class: 'f-head' }, el('span', { class: 'sym', text: f.symbol }), desc, logtag, widen, badge, reset);
    const slider = el('input', { type: 'range', min: '0', max: String(N), step: '1', name, 'aria-label': `${name} slider` });
    const num = el('input', { type: 'text', class: 'num', name, inputmode: 'decimal', spellcheck: 'false', autocomplete: 'off', 'aria-label': name });
    const warn = el('div', { class: 'f-warn', role: 'status' });
    warn.hidden = true;
    const r = { name, row, badge, reset, err, warn, options: false, slider, num, widen, logtag, desc, widened: false, limit: null, scale: null };
    this.rows[name] = r;
    slider.addEventListener('input', () => {
      const v = r.scale.fromPos(Number(slider.value));
      num.value = fmtNum(v);
      delete this.localErrors[name];
      this.clearError(name);
      this.onChange(name, v, { live: true });
    });
    slider.addEventListener('change', () => this.onChange(name, r.scale.fromPos(Number(slider.value)), { live: false, settle: true }));
    num.addEventListener('change', () => this.commit(name)); // also fires on Enter
    widen.addEventListener('click', () => { r.widened = !r.widened; this.respan(name); });
    row.append(head, el('div', { class: 'f-ctl' }, slider, num, el('span', { class: 'unit', text: f.unit === '-' ? '–' : f.unit })),
      el('div', { class: 'help', text: f.help }), warn, err);
    this.respan(name, Number.NaN);
    return row;
  }

  /** the slider's span: the preset's design range (GET /api/schema, presets.*.design_ranges), the
   * valid range once widened (by the ↔ button, or a value outside the design range), both kept
   * inside a limit (the speeds the same machine can run at) */
  respan(name, value = this.value(name)) {
    const r = this.rows[name];
    const f = field(name);
    const design = (this.designRanges && this.designRanges[name]) || [f.min, f.max];
    const outside = Number.isFinite(value) && (value < design[0] || value > design[1]);
    if (outside) r.widened = true; // stays wide until another preset: the span never jumps under a drag
    let [lo, hi] = r.widened ? [f.min, f.max] : design;
    if (r.limit) [lo, hi] = [Math.max(lo, r.limit[0]), Math.min(hi, r.limit[1])];
    if (r.scale && r.scale.lo === lo && r.scale.hi === hi) return;
    r.scale = { ...makeScale(lo, hi, f.log), lo, hi };
    const wide = lo <= f.min && hi >= f.max;
    const unit = f.unit && f.unit !== '-' ? ` ${f.unit}` : '';
    r.row.classList.toggle('widened', r.widened);
    r.widen.classList.toggle('on', r.widened);
    r.widen.title = `slider spans ${fmtNum(lo)} … ${fmtNum(hi)}${unit} (${wide ? 'the valid range' : r.widened ? 'the valid range, limited' : 'the design range'}); `
      + (r.widened ? 'click for the design range' : 'click for the whole valid range') + `; typed values may be anywhere in ${fmtNum(f.min)} … ${fmtNum(f.max)}${unit}`;
    r.logtag.hidden = r.scale.kind === 'lin';
    const p = f.plausible;
    r.num.title = `${f.help}; valid ${fmtNum(f.min)} … ${fmtNum(f.max)}${unit}; slider ${fmtNum(lo)} … ${fmtNum(hi)}${unit}`
      + (p ? `; plausible ${fmtNum(p.min)} … ${fmtNum(p.max)}${unit} (${p.reason})` : '');
    if (Number.isFinite(value) && document.activeElement !== r.slider) r.slider.value = String(r.scale.toPos(value));
  }

  value(name) { return this.shown ? this.shown[name] : Number.NaN; }

  /** a limit on a slider's span (null: none); the speed's follows the solve's same-machine range */
  limitSpan(name, range) {
    const r = this.rows[name];
    const same = (a, b) => a === b || (a && b && Math.abs(a[0] - b[0]) <= 1e-6 * Math.abs(b[0]) && Math.abs(a[1] - b[1]) <= 1e-6 * Math.abs(b[1]));
    if (!r || same(r.limit, range)) return;
    r.limit = range ? [...range] : null;
    r.scale = null;
    this.respan(name);
  }

  /** the limit of a slider's span (null: none) */
  limitOf(name) { return (this.rows[name] && this.rows[name].limit) || null; }

  /** a value refused before it was sent: its row says why and shows the value kept */
  refuse(name, why, kept) {
    this.localErrors[name] = why;
    this.showError(name, why);
    this.setValue(name, kept);
  }

  clearRefusal(name) {
    if (!this.localErrors[name]) return;
    delete this.localErrors[name];
    this.clearError(name);
  }

  /** findings [{name, kind, value, min, max, reason}] of the solve: inputs outside their plausible range */
  setPlausibility(findings) {
    const byName = Object.fromEntries((findings || []).filter((x) => x.kind === 'field').map((x) => [x.name, x]));
    for (const [name, r] of Object.entries(this.rows)) {
      if (!r.warn) continue;
      const x = byName[name];
      const text = x ? `implausible: ${fmtNum(x.value)} is outside ${fmtNum(x.min)} … ${fmtNum(x.max)} (${x.reason})` : '';
      if (r.warn.textContent === text) continue;
      r.warn.textContent = text;
      r.warn.hidden = !x;
      r.row.classList.toggle('implausible', !!x);
    }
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
    this.onChange(name, v, { live: false });
  }

  /** show values, provenance badges and reset buttons */
  setValues(params, presetParams, provenance, designRanges) {
    this.localErrors = {}; // every box gets a valid value
    this.presetParams = presetParams;
    this.provenance = provenance;
    this.designRanges = designRanges || {};
    this.shown = { ...params };
    for (const r of Object.values(this.rows)) if (!r.options) { r.widened = false; r.scale = null; r.limit = r.name === 'speed_rpm' ? r.limit : null; }
    for (const name of Object.keys(this.rows)) this.setValue(name, params[name]);
  }

  setValue(name, v) {
    const r = this.rows[name];
    if (!r) return;
    if (!this.shown) this.shown = {};
    this.shown[name] = v;
    if (r.options) r.select.value = v;
    else {
      this.respan(name, v);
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
    this.showCitation(r, changed ? '' : r.badge.title);
    r.row.classList.toggle('changed', changed);
    r.reset.disabled = !changed;
    r.reset.title = changed ? `reset to the preset value ${r.options ? base : fmtNum(base)}` : 'preset value';
  }

  /** a provenance that cites the model specification ("MODEL.md s.7") links the model page's section */
  showCitation(r, text) {
    CITATION.lastIndex = 0;
    const m = CITATION.exec(text || '');
    const sections = m ? citedSections(m[0]) : [];
    if (!r.cite) {
      r.cite = Object.assign(document.createElement('a'), { className: 'cite', target: '_blank', rel: 'noopener' });
      r.badge.after(r.cite);
    }
    r.cite.hidden = !sections.length;
    if (!sections.length) return;
    r.cite.href = `model#s${sections[0]}`;
    r.cite.textContent = `s.${sections[0]}`;
    r.cite.title = `why: the model page, section ${sections[0]}`;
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
