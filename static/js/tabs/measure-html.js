// The Measurements tab's panel content (filled in when the tab initialises).

export const MEASURE_HTML = `
<div class="card">
  <div class="card-head"><span class="card-title">Measurements from the machine: a recording → orbits per sensor, the model laid over them <span class="ref">beyond the paper</span></span></div>
  <div class="controls">
    <label class="cal-file-in">recording <input id="mes-file" type="file" accept=".csv,.ndjson,.jsonl,text/csv" aria-label="recording file (CSV or NDJSON)"></label>
    <label class="cal-file-in">sensor map <input id="mes-map-file" type="file" accept=".json,application/json" aria-label="sensor map file (JSON)"></label>
    <button type="button" id="mes-example" class="tool" title="the default machine through a run-up 600 → 813 rpm, four accelerometers in g (model-generated, seeded)">Load example</button>
    <button type="button" id="mes-run" class="primary">Process</button>
    <span id="mes-file-name" class="muted"></span>
  </div>
  <div id="mes-drop" class="mes-drop muted">drop a recording (CSV / NDJSON with time_s and one column per channel) or a sensor map (JSON) here</div>
  <div id="mes-error" class="f-err pad" hidden></div>
  <div class="sub-title pad">Sensor map <span class="muted">(x along the screen from the main frame's centroid, y normal to it)</span></div>
  <div class="mes-map">
    <table class="grid axes" id="mes-sensors"><thead><tr><th>name</th><th>frame</th><th>x [m]</th><th>y [m]</th><th>channel x</th><th>channel y</th><th>axes</th><th>unit</th><th></th></tr></thead><tbody></tbody></table>
    <svg id="mes-sketch" class="mes-sketch" viewBox="-3 -1.5 6 3" role="img" aria-label="where each sensor sits on the machine"></svg>
  </div>
  <div class="controls"><button type="button" id="mes-add" class="tool">+ sensor</button>
    <div class="progress wide" id="mes-progress"><div class="bar"></div><span class="ptext"></span></div></div>
  <ul id="mes-warnings" class="cal-warnings"></ul>
</div>
<div class="card">
  <div class="card-head"><span class="card-title">Orbits measured and model, per sensor (to scale)</span>
    <span class="card-tools"><label>segment <select id="mes-segment" aria-label="segment"></select></label>
      <button type="button" class="tool" id="mes-to-cal" disabled title="the orbits as calibration rows in the Calibrate tab">Send to Calibrate</button>
      <button type="button" class="tool" id="mes-csv-table">Table CSV</button><button type="button" class="tool" data-mes-csv="plot-mes-orbits">CSV</button><button type="button" class="tool" data-mes-png="plot-mes-orbits">PNG</button></span></div>
  <div class="plot tall" id="plot-mes-orbits"></div>
  <div id="mes-table" class="cal-scroll"></div>
</div>
<div class="card">
  <div class="card-head"><span class="card-title">Stroke and angle against speed</span>
    <span class="card-tools"><button type="button" class="tool" data-mes-csv="plot-mes-trend">CSV</button><button type="button" class="tool" data-mes-png="plot-mes-trend">PNG</button></span></div>
  <div class="plot" id="plot-mes-trend"></div>
</div>
<div class="card">
  <div class="card-head"><span class="card-title">Spectra of the segment</span>
    <span class="card-tools"><button type="button" class="tool" data-mes-csv="plot-mes-spectra">CSV</button><button type="button" class="tool" data-mes-png="plot-mes-spectra">PNG</button></span></div>
  <div class="plot" id="plot-mes-spectra"></div>
  <div class="tnote">Each steady part of the recording is one segment; its speed is the spectral peak refined by least squares (or the tachometer). Orbits are drawn from harmonics 1–3 fitted per channel; the model's at the same point is the same machine moved to the segment's speed.</div>
</div>
`;
