"""Dashboard latency: slider change -> updated headline table and steady-state plots.

Starts the real server on a free loopback port, opens the dashboard in headless Debian chromium
(Playwright), then, ~30 times, moves a slider by dispatching an `input` event and waits until the
page reports (event `ff:rendered`) that the render covering that input is complete: headline
tables rewritten and the three steady-state Plotly figures redrawn. Prints the median and spread.
Then drags the slider for --drag-s seconds (one `input` event per animation frame, as a mouse drag
gives) and counts the redraws the page reports per second.

    python tests/bench/bench_dashboard.py [--n 30] [--field speed_rpm] [--gap-ms 0] [--drag-s 3] [--json]
"""

from __future__ import annotations

import argparse
import json
import os
import socket
import statistics
import subprocess
import sys
import tempfile
import time
import urllib.request
from pathlib import Path

from playwright.sync_api import sync_playwright

REPO = Path(__file__).resolve().parents[2]  # the repository root
CHROMIUM = "/usr/bin/chromium"
ARGS = ["--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
        "--disable-sync", "--no-first-run", "--disable-quic"]

# one slider change, timed inside the page from the dispatch to the completed render
CHANGE_JS = """
([field, pos]) => new Promise((resolve, reject) => {
  const slider = document.querySelector(`.field[data-field='${field}'] input[type=range]`);
  const S = window.flipflow.S;
  const t0 = performance.now();
  const timer = setTimeout(() => reject(new Error('no render within 10 s')), 10000);
  const done = (e) => {
    if (e.detail.seq !== S.inputSeq) return;  // an older request's render
    document.removeEventListener('ff:rendered', done);
    clearTimeout(timer);
    const r = window.__lastRender;
    resolve({ ms: performance.now() - t0, page_ms: e.detail.ms, solve_ms: r.solveMs, tables_ms: r.tablesMs, plots_ms: r.plotsMs });
  };
  document.addEventListener('ff:rendered', done);
  slider.value = String(pos);
  slider.dispatchEvent(new Event('input', { bubbles: true }));
})
"""


# a drag: one input event per animation frame for `seconds`, back and forth; the redraws reported per second
DRAG_JS = """
([field, seconds]) => new Promise((resolve) => {
  const slider = document.querySelector(`.field[data-field='${field}'] input[type=range]`);
  const start = Number(slider.value);
  let renders = 0, inputs = 0;
  const count = () => { renders++; };
  document.addEventListener('ff:rendered', count);
  const t0 = performance.now();
  const step = () => {
    const t = performance.now() - t0;
    if (t > seconds * 1000) {
      document.removeEventListener('ff:rendered', count);
      resolve({ renders, inputs, seconds: t / 1000 });
      return;
    }
    slider.value = String(Math.round(start + 40 * Math.sin(t / 400)));
    slider.dispatchEvent(new Event('input', { bubbles: true }));
    inputs++;
    requestAnimationFrame(step);
  };
  requestAnimationFrame(step);
})
"""


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def start_server(data_dir: str) -> tuple[subprocess.Popen, str]:
    port = free_port()
    base = f"http://127.0.0.1:{port}"
    proc = subprocess.Popen(
        [sys.executable, "-m", "flipflow.app.cli.commands", "serve", "--host", "127.0.0.1", "--port", str(port), "--data-dir", data_dir],
        cwd=REPO, env={**os.environ, "FLIPFLOW_VIEWER_ENABLED": "false"},
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise SystemExit("server exited during start-up")
        try:
            with urllib.request.urlopen(base + "/healthz", timeout=1):
                return proc, base
        except OSError:
            time.sleep(0.1)
    proc.terminate()
    raise SystemExit("server did not become healthy")


def run(n: int, field: str, gap_ms: int, drag_s: float) -> dict:
    with tempfile.TemporaryDirectory() as data_dir:
        proc, base = start_server(data_dir)
        try:
            with sync_playwright() as p:
                browser = p.chromium.launch(executable_path=CHROMIUM, args=ARGS, headless=True)
                page = browser.new_page(viewport={"width": 1500, "height": 950})
                page.goto(base + "/")
                page.wait_for_function("() => window.__lastRender && window.flipflow && window.flipflow.ready", timeout=30000)
                page.wait_for_timeout(1500)  # let the start-up sweep and transient streams finish
                start = page.evaluate(f"() => Number(document.querySelector(\".field[data-field='{field}'] input[type=range]\").value)")
                for warm in range(3):  # warm-up: JIT of the page code and of Plotly's update path
                    page.evaluate(CHANGE_JS, [field, start + 5 + warm])
                samples = []
                for i in range(n):
                    pos = start + (i % 10 + 1) * (3 if i % 20 < 10 else -3)  # back and forth around the start
                    samples.append(page.evaluate(CHANGE_JS, [field, max(0, min(1000, pos))]))
                    if gap_ms:
                        page.wait_for_timeout(gap_ms)
                drag = page.evaluate(DRAG_JS, [field, drag_s]) if drag_s > 0 else None
                browser.close()
        finally:
            proc.terminate()
            proc.wait(timeout=15)
    ms = sorted(s["ms"] for s in samples)
    solve = [s["solve_ms"] for s in samples]
    return {
        "field": field, "changes": n, "gap_ms": gap_ms,
        "median_ms": statistics.median(ms), "p90_ms": ms[int(0.9 * (len(ms) - 1))], "min_ms": ms[0], "max_ms": ms[-1],
        "median_solve_roundtrip_ms": statistics.median(solve),
        "median_tables_ms": statistics.median(s["tables_ms"] for s in samples),
        "median_plots_ms": statistics.median(s["plots_ms"] for s in samples),
        "drag_redraws_per_s": drag["renders"] / drag["seconds"] if drag else None,
        "drag_inputs_per_s": drag["inputs"] / drag["seconds"] if drag else None,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=30, help="slider changes to time")
    ap.add_argument("--field", default="speed_rpm", help="scenario field whose slider is moved")
    ap.add_argument("--gap-ms", type=int, default=0, help="pause between changes (above ~350 ms the sweep/time streams run in between)")
    ap.add_argument("--drag-s", type=float, default=3.0, help="seconds of dragging the slider (0: no drag)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    r = run(args.n, args.field, args.gap_ms, args.drag_s)
    if args.json:
        print(json.dumps(r))
    else:
        print(f"slider {r['field']}: {r['changes']} changes, input event -> headline + steady-state plots drawn")
        print(f"  median {r['median_ms']:.1f} ms   p90 {r['p90_ms']:.1f} ms   min {r['min_ms']:.1f}   max {r['max_ms']:.1f} ms")
        print(f"  medians of the parts: /api/solve round trip {r['median_solve_roundtrip_ms']:.1f} ms, "
              f"tables {r['median_tables_ms']:.1f} ms, the 3 steady-state figures {r['median_plots_ms']:.1f} ms")
        if r["drag_redraws_per_s"] is not None:
            print(f"  drag: {r['drag_redraws_per_s']:.1f} redraws/s ({r['drag_inputs_per_s']:.0f} input events/s)")


if __name__ == "__main__":
    main()
