// The Calibrate tab's panel content (filled in when the tab initialises).

export const CALIBRATE_HTML = `
<div class="card">
  <div class="card-head"><span class="card-title">Calibrate to measurements: fit scenario fields to the running machine <span class="ref">least squares over (measured − model)/σ, beyond the paper</span></span></div>
  <div class="controls">
    <label>data <select id="cal-source" aria-label="measurement source"><option value="file">a file (paste, upload or drop)</option></select></label>
    <label>name <input id="cal-name" type="text" class="small" aria-label="data set name"></label>
    <label class="cal-file-in">upload <input id="cal-file" type="file" accept=".csv,.json,text/csv,application/json" aria-label="measurement file"></label>
    <button type="button" id="cal-preview" class="tool">Preview</button>
    <span id="cal-columns" class="muted"></span>
  </div>
  <textarea id="cal-text" class="cal-text" rows="6" spellcheck="false" aria-label="measurement rows (CSV or JSON); drop a file here"></textarea>
  <div id="cal-error" class="f-err pad" hidden></div>
  <div id="cal-preview-out" class="cal-scroll"></div>
  <div class="sub-title pad">Fields to fit and their bounds</div>
  <table class="grid axes" id="cal-fit"><thead><tr><th>field</th><th>start</th><th>from</th><th>to</th><th>unit</th><th></th></tr></thead><tbody></tbody></table>
  <div class="controls">
    <button type="button" id="cal-fit-add" class="tool">+ field</button>
    <label>starts <input id="cal-starts" type="number" step="1" class="tiny" aria-label="fit starts"></label>
    <label>seed <input id="cal-seed" type="number" step="1" class="small" aria-label="fit seed"></label>
    <button type="button" id="cal-run" class="primary">Fit</button>
    <button type="button" id="cal-cancel" disabled>Cancel</button>
    <div class="progress wide" id="cal-progress"><div class="bar"></div><span class="ptext"></span></div>
  </div>
  <div id="cal-starts-out" class="muted pad"></div>
  <div class="result-bar"><span id="cal-summary" class="window-summary"><span class="muted">Preview the measurements, choose the fields, then fit.</span></span>
    <button type="button" id="cal-apply" class="primary" disabled title="set the fitted fields in the scenario, marked calibrated">Apply</button></div>
  <ul id="cal-warnings" class="cal-warnings"></ul>
  <div id="cal-params"></div>
  <div class="cal-grid"><div class="plot tall" id="plot-cal-fit"></div><div class="plot tall" id="plot-cal-corr"></div></div>
  <div id="cal-rows" class="cal-scroll"></div>
  <div class="tnote">Rows at another speed are the same machine moved there. σ defaults to 2 % of the value. Standard errors from the covariance at the optimum, scaled by the reduced χ².</div>
</div>
    
`;
