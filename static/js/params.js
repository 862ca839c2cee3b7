// The parameter panel: every scenario field as slider + number box (or select), grouped,
// with its symbol, unit, provenance badge, reset button and the API's error for that field.

import { fmtNum, parseDescription } from './units.js';

export const GROUPS = [
  { id: 'operation', title: 'Operation', fields: ['speed_rpm', 'excitation'] },
  { id: 'main', title: 'Main frame & isolation springs',
    fields: ['m1_kg', 'J1_kg_m2', 'm0e_kg_m', 'l1_m', 'l2_m', 'k1x_N_per_m', 'k1y_N_per_m', 'c1x_N_s_per_m', 'c1y_N_s_per_m'] },
  { id: 'floating', title: 'Floating frame, shear springs & panels',
    fields: ['m2_kg', 'k2x_N_per_m', 'k2y_N_per_m', 'k3x_N_per_m', 'c2x_N_s_per_m', 'c2y_N_s_per_m', 'c3x_N_s_per_m'] },
  { id: 'material', title: 'Material & impact',
    fields: ['material_mass_kg', 'binding_coefficient', 'panel_accel_g', 'panel_work_time_s', 'impact_duration_s'] },
  { id: 'deck', title: 'Deck geometry',
    fields: ['gamma_deg', 'beta_deg', 'arc_angle_deg', 'arc_radius_m', 'centroid_radius_m', 'centroid_angle_deg'] },
  { id: 'options', title: 'Model options', fields: ['mass_placement', 'impact_feedback', 'force_split', 'panel_scaling'] },
];

const OPTION_LABEL = {
  mass_placement: 'mass placement', excitation: 'excitation', impact_feedback: 'impact feedback',
  force_split: 'force split (eq 41)', panel_scaling: 'panel scaling in sweeps',
};

const N = 1000; // slider positions

const roundSig = (v, sig) => (v === 0 ? 0 : Number(v.toPrecision(sig)));

/** slider position <-> value: log for positive fields spanning > 2 decades, log-with-zero-stop for [0, huge] */
export function makeScale(lo, hi) {
  const clamp = (v) => Math.min(hi, Math.max(lo, v));
  if (lo > 0 && hi / lo > 100) {
    const r = Math.log(hi / lo);
    return {
      kind: 'log',
      toPos: (v) => Math.round(N * Math.log(Math.max(v, lo) / lo) / r),
      fromPos: (p) => (p <= 0 ? lo : p >= N ? hi : clamp(roundSig(lo * Math.exp(r * p / N), 3))),
    };
  }
  if (lo === 0 && hi >= 1e6) {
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

function el(tag, attrs = {}, ...children) {
  const e = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs)) {
    if (k === 'class') e.className = v;
    else if (k === 'text') e.textContent = v;
    else e.setAttribute(k, v);
  }
  for (const c of children) if (c) e.append(c);
  return e;
}

export class ParamPanel {
  /**
   * @param root container element
   * @param fields API fields {name: {description, min, max} | {description, choices}}
   * @param onChange (name, value, {live}) => void
   * @param onToggleGroup (collapsedIds) => void
   */
  constructor(root, fields, onChange, onToggleGroup) {
    this.root = root;
    this.fields = fields;
    this.onChange = onChange;
    this.onToggleGroup = onToggleGroup;
    this.rows = {};
    this.localErrors = {}; // name -> why the box's value was refused before sending
    this.build();
  }

  build() {
    this.root.textContent = '';
    const placed = new Set(GROUPS.flatMap((g) => g.fields));
    const extra = Object.keys(this.fields).filter((f) => !placed.has(f));
    for (const g of GROUPS) {
      const names = [...g.fields, ...(g.id === 'options' ? extra : [])].filter((f) => f in this.fields);
      const details = el('details', { class: 'group', 'data-group': g.id, open: '' });
      details.append(el('summary', { text: g.title }));
      for (const name of names) details.append(this.buildRow(name));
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

  buildRow(name) {
    const f = this.fields[name];
    const row = el('div', { class: 'field', 'data-field': name });
    const badge = el('span', { class: 'badge' });
    const reset = el('button', { class: 'reset', type: 'button', title: 'reset to the preset value', 'aria-label': `reset ${name}` });
    reset.textContent = '↺';
    const err = el('div', { class: 'f-err', role: 'alert' });
    err.hidden = true;
    const r = { name, row, badge, reset, err, options: 'choices' in f };
    if (r.options) {
      const head = el('div', { class: 'f-head' },
        el('span', { class: 'desc', text: OPTION_LABEL[name] || name, title: f.description }), badge, reset);
      const sel = el('select', { class: 'opt', name, 'aria-label': name, title: f.description });
      for (const c of f.choices) sel.append(el('option', { value: c, text: c }));
      sel.addEventListener('change', () => this.onChange(name, sel.value, { live: false }));
      row.append(head, el('div', { class: 'f-ctl' }, sel, el('span', { class: 'note', text: f.description })), err);
      r.select = sel;
    } else {
      const d = parseDescription(f.description);
      const scale = makeScale(f.min, f.max);
      const head = el('div', { class: 'f-head' },
        el('span', { class: 'sym', text: d.symbol }), el('span', { class: 'desc', text: d.text, title: f.description }),
        scale.kind === 'lin' ? null : el('span', { class: 'logtag', text: 'log', title: 'logarithmic slider' }), badge, reset);
      const slider = el('input', { type: 'range', min: '0', max: String(N), step: '1', name, 'aria-label': `${name} slider` });
      const num = el('input', { type: 'text', class: 'num', name, inputmode: 'decimal', spellcheck: 'false', autocomplete: 'off',
        'aria-label': name, title: `${f.description}; valid ${fmtNum(f.min)} … ${fmtNum(f.max)}` });
      slider.addEventListener('input', () => {
        const v = scale.fromPos(Number(slider.value));
        num.value = fmtNum(v);
        num.classList.remove('bad');
        delete this.localErrors[name];
        this.onChange(name, v, { live: true });
      });
      slider.addEventListener('change', () => this.onChange(name, scale.fromPos(Number(slider.value)), { live: false, settle: true }));
      const commit = () => {
        const text = num.value.trim().replace(',', '.');
        const v = Number(text);
        const bad = text === '' || !Number.isFinite(v) ? `“${num.value}” is not a number`
          : v < f.min || v > f.max ? `${fmtNum(v)} is outside the valid range ${fmtNum(f.min)} … ${fmtNum(f.max)}` : null;
        if (bad) { // never sent: the scenario keeps its last valid value
          this.localErrors[name] = bad;
          this.showError(name, bad);
          return;
        }
        delete this.localErrors[name];
        slider.value = String(scale.toPos(v));
        this.onChange(name, v, { live: false });
      };
      num.addEventListener('change', commit); // also fires on Enter
      row.append(head, el('div', { class: 'f-ctl' }, slider, num, el('span', { class: 'unit', text: d.unit === '-' ? '–' : d.unit })), err);
      Object.assign(r, { slider, num, scale });
    }
    reset.addEventListener('click', () => {
      delete this.localErrors[name];
      this.onChange(name, this.presetParams[name], { live: false, reset: true });
    });
    this.rows[name] = r;
    return row;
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
    const kind = changed ? 'user' : (prov.split(':')[0].trim() || 'paper');
    r.badge.className = `badge b-${kind}`;
    r.badge.textContent = kind;
    r.badge.title = changed ? `user: changed from the preset value ${fmtNum(base)} (preset: ${prov})` : prov;
    r.row.classList.toggle('changed', changed);
    r.reset.disabled = !changed;
    r.reset.title = changed ? `reset to the preset value ${r.options ? base : fmtNum(base)}` : 'preset value';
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
    for (const r of Object.values(this.rows)) {
      r.err.hidden = true;
      r.err.textContent = '';
      r.row.classList.remove('has-error');
      (r.num || r.select).classList.remove('bad');
    }
    for (const [name, reason] of Object.entries(this.localErrors)) this.showError(name, reason);
    const rest = [];
    for (const e of errors || []) if (!this.showError(e.field, e.reason)) rest.push(e);
    return rest;
  }
}
