#!/usr/bin/env python
"""How much of the dashboard's thread does the 3D tab leave? (headless Debian chromium, Playwright)

    python tests/bench/bench_viewer_page.py          # 4 s per phase
    python tests/bench/bench_viewer_page.py --seconds 8

The full app runs in this process on a free loopback port (tests/browser/test_viewer_browser.py's _AppServer).
The viewer's page is same-origin with the dashboard that frames it, so both share one thread. In each
phase the dashboard counts how many 50 ms timers fire (all of them: the thread is free) and its
animation frames: before the 3D tab is opened, with it shown, shown with the server paused (no
frames sent), and hidden. Software WebGL (SwiftShader) makes one frame cost about a second on a
busy machine; the viewer page's frame pacing (static/js/viewer-pacing.js) gives the dashboard the
time between frames. Prints the load average beside the numbers: they depend on it.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from tests.conftest import CHROMIUM, CHROMIUM_ARGS  # noqa: E402
from tests.browser.test_viewer_browser import _AppServer  # noqa: E402

PROBE = """([seconds, inFrame]) => new Promise(r => {
  const w = inFrame ? document.querySelector('#viewer-panel iframe').contentWindow : window;
  let timers = 0, frames = 0; const t0 = performance.now(), ms = seconds * 1000;
  const tick = () => { timers++; if (performance.now() - t0 < ms) setTimeout(tick, 50); else r({timers, frames}); };
  const frame = () => { frames++; if (performance.now() - t0 < ms) w.requestAnimationFrame(frame); };
  setTimeout(tick, 50); w.requestAnimationFrame(frame); })"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--seconds", type=float, default=4.0)
    args = ap.parse_args()
    from playwright.sync_api import sync_playwright

    srv = _AppServer(tempfile.mkdtemp()).start()
    ideal = int(args.seconds * 1000 / 50)
    try:
        with sync_playwright() as p:
            b = p.chromium.launch(executable_path=CHROMIUM, args=CHROMIUM_ARGS, headless=True)
            page = b.new_page(viewport={"width": 1500, "height": 950})
            page.set_default_timeout(300_000)
            page.goto(srv.base + "/")
            page.wait_for_function("() => window.__lastRender")

            def phase(name: str) -> None:
                d = page.evaluate(PROBE, [args.seconds, False])
                print(f"{name:34s} dashboard timers {d['timers']:3d}/{ideal}, frames {d['frames']:3d}  "
                      f"(load {os.getloadavg()[0]:.1f})", flush=True)

            phase("3D tab never opened")
            page.click(".tabs button[data-tab=viewer]")
            page.frame_locator("#viewer-panel iframe").get_by_text("paper-calibrated").first.wait_for()
            phase("3D tab shown")
            token = srv.viewer.sessions()[0]["token"]
            srv.viewer.set_shown(token, False)
            phase("3D tab shown, server paused")
            srv.viewer.set_shown(token, True)
            page.click(".tabs button[data-tab=steady]")
            page.wait_for_function("() => true")
            phase("3D tab hidden (paused by the page)")
            pacing = page.evaluate("() => document.querySelector('#viewer-panel iframe').contentWindow"
                                   ".__flipflowFramePacing")
            print(f"viewer frames drawn {pacing['batches']}, the last one took {pacing['lastFrameMs']:.0f} ms")
            b.close()
    finally:
        srv.stop()


if __name__ == "__main__":
    main()
