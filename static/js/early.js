// Tabs work from first paint: until the dashboard's modules are wired (main.js sets
// window.flipflowWired), a click on a tab shows its panel and is remembered in
// window.flipflowEarlyTab, which main.js then takes as the tab to show. A classic script, loaded
// before Plotly, so it runs before anything is painted.
(function () {
  'use strict';
  document.addEventListener('click', function (e) {
    var b = e.target && e.target.closest ? e.target.closest('.tabs button[data-tab]') : null;
    if (!b || window.flipflowWired) return;
    var tab = b.getAttribute('data-tab');
    window.flipflowEarlyTab = tab;
    document.querySelectorAll('.tabs button[data-tab]').forEach(function (x) {
      var on = x.getAttribute('data-tab') === tab;
      x.classList.toggle('on', on);
      x.setAttribute('aria-selected', String(on));
    });
    document.querySelectorAll('.tab-panel').forEach(function (p) { p.hidden = p.getAttribute('data-tab') !== tab; });
  });
}());
