// The Design assistant tab's panel content (filled in when the tab initialises).

export const ASSISTANT_HTML = `
<div class="card">
  <div class="card-head"><span class="card-title">Which inputs matter: Sobol first-order and total indices, and a one-at-a-time tornado <span class="ref">SALib, beyond the paper</span></span></div>
  <table class="grid axes" id="sob-fields"><thead><tr><th>field</th><th>distribution</th><th>a</th><th>b</th><th>nominal</th><th>unit</th><th></th></tr></thead><tbody></tbody></table>
  <div class="controls">
    <button type="button" id="sob-add" class="tool">+ field</button>
    <label title="base sample size N (a power of 2); N·(D + 2) model runs">N <input id="sob-n" type="number" step="1" class="small" aria-label="Sobol N"></label>
    <label>seed <input id="sob-seed" type="number" step="1" class="small" aria-label="Sobol seed"></label>
    <span id="sob-total" class="muted"></span>
    <button type="button" id="sob-run" class="primary">Run sensitivity</button>
    <button type="button" id="sob-cancel" disabled>Cancel</button>
    <div class="progress wide" id="sob-progress"><div class="bar"></div><span class="ptext"></span></div>
  </div>
  <div class="controls"><label>metric <select id="sob-metric" aria-label="sensitivity metric"></select></label><span id="sob-summary" class="muted"></span></div>
  <div id="sob-error" class="f-err pad" hidden></div>
  <div class="cal-grid"><div class="plot tall" id="plot-sobol"></div><div class="plot tall" id="plot-tornado"></div></div>
</div>
<div class="card">
  <div class="card-head"><span class="card-title">Which design meets the targets: constrained optimisation (differential evolution, polished; two objectives: a Pareto front) <span class="ref">beyond the paper</span></span></div>
  <table class="grid axes" id="opt-vary"><thead><tr><th>vary</th><th>from</th><th>to</th><th>current</th><th>unit</th><th></th></tr></thead><tbody></tbody></table>
  <div class="controls"><button type="button" id="opt-vary-add" class="tool">+ field</button></div>
  <table class="grid axes" id="opt-objectives"><thead><tr><th>objective</th><th>metric</th><th>sense</th><th>target</th><th>unit</th></tr></thead><tbody></tbody></table>
  <table class="grid axes" id="opt-constraints"><thead><tr><th>constraint</th><th>metric</th><th></th><th>limit</th><th>unit</th><th></th></tr></thead><tbody></tbody></table>
  <div class="controls">
    <button type="button" id="opt-con-add" class="tool">+ constraint</button>
    <label><input id="opt-two" type="checkbox"> second objective (Pareto front)</label>
    <label>population <input id="opt-pop" type="number" step="1" class="tiny" aria-label="population size"></label>
    <label>iterations <input id="opt-iter" type="number" step="1" class="tiny" aria-label="iterations"></label>
    <label>seed <input id="opt-seed" type="number" step="1" class="small" aria-label="optimisation seed"></label>
    <button type="button" id="opt-run" class="primary">Optimise</button>
    <button type="button" id="opt-meet" title="optimise with every design target's pass band (the Targets panel) added to these constraints: the answer passes every verdict, or says which target it cannot meet">Meet the targets</button>
    <button type="button" id="opt-cancel" disabled>Cancel</button>
    <div class="progress wide" id="opt-progress"><div class="bar"></div><span class="ptext"></span></div>
  </div>
  <div id="opt-error" class="f-err pad" hidden></div>
  <div class="result-bar"><span id="opt-message" class="window-summary"><span class="muted">Choose the fields to vary, the objective and the constraints, then optimise.</span></span>
    <button type="button" id="opt-apply" class="primary" disabled title="set the best design's fields in the scenario">Apply</button>
    <a id="opt-link" class="toplink" href="#" target="_blank" rel="noopener" hidden>share link</a></div>
  <div class="cal-grid"><div><div id="opt-diff"></div><div id="opt-cons-out"></div></div><div class="plot tall" id="plot-front"></div></div>
  <div class="plot" id="plot-opt-history"></div>
  <div class="tnote">Metric limits and targets in the units shown. Every design called feasible was re-solved through the normal solve path and its constraints checked again. Click a point of the front to load it.</div>
</div>
    
`;
