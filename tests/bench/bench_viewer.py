#!/usr/bin/env python
"""Does the 3D viewer's server-side animation loop hold 30 updates/s?

    python tests/bench/bench_viewer.py                    # 1 client, 200/500/1000/2000 particles
    python tests/bench/bench_viewer.py --clients 3        # several pages at once
    python tests/bench/bench_viewer.py --browser          # plus one headless chromium page
    python tests/bench/bench_viewer.py --json

A Viewer starts on a free loopback port. Each client is a real websocket client of the viser
server (app.viewer.viewer.HeadlessClient: viser's subprotocol, a camera message, then it reads every
frame the server streams); with --browser one of them is a headless Debian chromium page
(Playwright) rendering the scene. Every client shows the default preset with material impact,
playing. For each particle count the loop runs for --seconds after a warm-up, and the bench
reports the loop's ticks per second, the frames each client was sent per second, the mean and
worst time of one tick (all clients), and the bytes per second a headless client received.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from tests.support.viewer_client import HeadlessClient  # noqa: E402
from flipflow.app.viewer.viewer import Viewer  # noqa: E402

CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--use-gl=swiftshader", "--enable-unsafe-swiftshader",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync",
                 "--no-first-run", "--disable-quic"]


def wait(pred, timeout: float = 60.0):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        out = pred()
        if out:
            return out
        time.sleep(0.05)
    raise TimeoutError("timed out")


class TickTimer:
    """Wall time of every session tick (frame computation and queueing its messages)."""

    def __init__(self) -> None:
        from flipflow.app.viewer import viewer as V

        self.durations: list[float] = []
        original = V._Session.tick

        def timed(session, now):
            t = time.perf_counter()
            out = original(session, now)
            if out:
                self.durations.append(time.perf_counter() - t)
            return out

        V._Session.tick = timed


def measure(viewer: Viewer, clients: list[HeadlessClient], sessions: list, seconds: float,
            timer: TickTimer) -> dict:
    timer.durations.clear()
    frames0 = [s.frames_sent for s in sessions]
    bytes0 = [c.bytes for c in clients]
    ticks0 = viewer.ticks_total
    viewer.max_tick_s = 0.0
    t0 = time.perf_counter()
    time.sleep(seconds)
    dt = time.perf_counter() - t0
    frames = [(s.frames_sent - f) / dt for s, f in zip(sessions, frames0)]
    d = sorted(timer.durations) or [0.0]
    per_tick = statistics.mean(d) * len(sessions)  # one loop iteration serves every session
    return {
        "frame_ms_median": statistics.median(d) * 1e3,
        "frame_ms_p99": d[min(len(d) - 1, int(0.99 * len(d)))] * 1e3,
        "capacity_updates_per_s": 1.0 / per_tick if per_tick > 0 else float("inf"),
        "updates_per_s": (viewer.ticks_total - ticks0) / dt,
        "frames_per_s_per_client": frames,
        "min_frames_per_s": min(frames),
        "max_tick_ms": viewer.max_tick_s * 1e3,
        "bytes_per_s_per_headless_client": [(c.bytes - b) / dt for c, b in zip(clients, bytes0)],
    }


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--clients", type=int, default=1, help="headless websocket clients")
    ap.add_argument("--browser", action="store_true", help="also connect one headless chromium page")
    ap.add_argument("--particles", type=int, nargs="+", default=[200, 500, 1000, 2000])
    ap.add_argument("--seconds", type=float, default=5.0)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()

    timer = TickTimer()
    viewer = Viewer("127.0.0.1", 0)
    viewer.start()
    clients: list[HeadlessClient] = []
    pw = browser = None
    try:
        tokens = [f"bench-client-{i:04d}" for i in range(args.clients)]
        for tok in tokens:
            c = HeadlessClient(viewer.socket_url(f"/page/{tok}"))
            c.start()
            clients.append(c)
        if args.browser:
            from playwright.sync_api import sync_playwright

            pw = sync_playwright().start()
            browser = pw.chromium.launch(executable_path="/usr/bin/chromium", args=CHROMIUM_ARGS, headless=True)
            page = browser.new_page(viewport={"width": 1100, "height": 760})
            page.goto(f"{viewer.origin()}/?websocket={viewer.socket_url('/page/bench-browser-0000')}")
            tokens.append("bench-browser-0000")
        ids = {}
        for tok in tokens:
            ids[tok] = wait(lambda: next((s for s in viewer.sessions()
                                          if s["token"] == tok and s["preset"]), None))["client_id"]
        sessions = [viewer.session(ids[t]) for t in tokens]
        rows = []
        for n in args.particles:
            for s in sessions:
                s.gui["particles"].value = n
            time.sleep(1.0)  # warm-up
            r = measure(viewer, clients, sessions, args.seconds, timer)
            r["particles"] = min(s.particles.count for s in sessions)
            rows.append(r)
        out = {"clients": len(sessions), "headless_clients": len(clients), "browser": bool(args.browser),
               "target_updates_per_s": viewer.fps, "cpus": os.cpu_count(), "load_average": os.getloadavg(),
               "rows": rows}
        if args.json:
            print(json.dumps(out, indent=2))
        else:
            print(f"3D viewer animation loop — {len(sessions)} connected client(s) "
                  f"({len(clients)} websocket, {int(bool(args.browser))} chromium), target {viewer.fps:g} updates/s")
            print(f"(load average {os.getloadavg()[0]:.2f} on {os.cpu_count()} CPUs)")
            print(f"{'particles':>9} {'updates/s':>10} {'min frames/s':>13} {'frame ms p50/p99':>17} "
                  f"{'capacity/s':>11} {'worst loop':>11} {'kB/s/client':>12}")
            for r in rows:
                kb = (sum(r["bytes_per_s_per_headless_client"]) / max(len(clients), 1)) / 1e3
                print(f"{r['particles']:>9} {r['updates_per_s']:>10.2f} {r['min_frames_per_s']:>13.2f} "
                      f"{r['frame_ms_median']:>8.2f}/{r['frame_ms_p99']:<8.2f} {r['capacity_updates_per_s']:>11.0f} "
                      f"{r['max_tick_ms']:>9.1f}ms {kb:>12.0f}")
            print("updates/s: animation-loop iterations per second; min frames/s: frames sent to the slowest "
                  "client; frame ms: one client's frame (compute + queue); capacity: 1 / (frame time × clients)")
        ok = all(r["updates_per_s"] >= 0.97 * viewer.fps and r["min_frames_per_s"] >= 0.97 * viewer.fps
                 for r in rows if r["particles"] >= 200)
        return 0 if ok else 1
    finally:
        for c in clients:
            c.close()
        if browser is not None:
            browser.close()
        if pw is not None:
            pw.stop()
        viewer.stop()


if __name__ == "__main__":
    sys.exit(main())
