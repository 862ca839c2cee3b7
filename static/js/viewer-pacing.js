// Frame pacing for the 3D viewer's page (inlined into viser's client page by app/viewer/pacing.py, before
// viser's own script). viser's client renders on every animation frame. Its page is same-origin with the
// dashboard that frames it, so both share one thread, and where a frame costs more than a frame period
// (software WebGL, a busy machine) the viewer took the whole thread and the dashboard froze. Here every
// requestAnimationFrame callback of one frame runs as one batch; the next batch waits at least as long as
// the last frame took, callbacks and drawing (at least MIN_PERIOD_MS, at most MAX_PAUSE_MS): the viewer
// gets at most half of the thread while its frames take less than a second.
(() => {
  const MIN_PERIOD_MS = 1000 / 30;
  const MAX_PAUSE_MS = 1000; // a one-off slow frame (shaders compiled at the start) does not stall the view
  const nativeRequest = window.requestAnimationFrame.bind(window);
  let queue = new Map(); // id -> callback, for the next batch
  let nextId = 0;
  let scheduled = false;
  let notBefore = 0; // performance.now() before which no batch runs
  const stats = { batches: 0, lastFrameMs: 0 };

  function runBatch(timestamp) {
    const batch = queue;
    queue = new Map();
    const start = performance.now();
    for (const callback of batch.values()) {
      try { callback(timestamp); } catch (err) { setTimeout(() => { throw err; }); }
    }
    // the frame's cost includes drawing the canvas, which follows the callbacks: a task queued now runs after it
    setTimeout(() => {
      const end = performance.now();
      stats.batches += 1;
      stats.lastFrameMs = end - start;
      notBefore = end + Math.min(MAX_PAUSE_MS, Math.max(MIN_PERIOD_MS, end - start));
      scheduled = false;
      if (queue.size) schedule();
    });
  }

  function schedule() {
    if (scheduled) return;
    scheduled = true;
    const wait = notBefore - performance.now();
    if (wait > 1) setTimeout(() => nativeRequest(runBatch), wait);
    else nativeRequest(runBatch);
  }

  window.requestAnimationFrame = (callback) => {
    nextId += 1;
    queue.set(nextId, callback);
    schedule();
    return nextId;
  };
  window.cancelAnimationFrame = (id) => { queue.delete(id); };
  window.__flipflowFramePacing = stats;
})();
