"""A recording read and processed: 60 s at 2 kHz, 8 channels (4 accelerometers in g), the speed steady.

Run: python tests/bench/bench_recording.py [--seconds 60] [--rate 2000] [--repeat 3] [--json]
Reports the wall time of each step, best of --repeat: parsing the CSV text (validation included),
tracking the speed and segmenting (STFT), the harmonic fits, orbits and their standard errors, and the
model at each sensor (one steady state with impact per segment). Target: read + processed ≤ 2 s.
The machine's load average is printed beside the times: on a shared machine they vary with it.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from flipflow.core.orbits import process_recording  # noqa: E402
from flipflow.core.point_model import model_at_speed, point_harmonics  # noqa: E402
from flipflow.core.recording import parse_recording  # noqa: E402
from flipflow.core.recording_example import EXAMPLE_SENSORS, example_sensor_map  # noqa: E402
from flipflow.core.scenario import example_scenario  # noqa: E402
from flipflow.core.si import G_M_S2  # noqa: E402


def steady_csv(seconds: float, rate_hz: float, seed: int = 1) -> str:
    """The default machine at its speed, the example's four sensors (harmonics 1-8 with impact), 1 % noise."""
    scenario = example_scenario()
    _, model = model_at_speed(scenario, scenario.speed_rpm)
    steady = model.run_steady_state()
    t = np.arange(0.0, seconds, 1.0 / rate_hz)
    phase = np.exp(1j * np.outer(np.arange(1, 9), steady.omega * t))
    rng = np.random.default_rng(seed)
    cols = {"time_s": t}
    for s in EXAMPLE_SENSORS["sensors"]:
        D = point_harmonics(steady.with_impact.harmonics, s["x_m"], s["y_m"], s["frame"] == "floating", 8)
        k = np.arange(1, 9)
        acc = ((-(k * steady.omega) ** 2 * D) @ phase).real / G_M_S2
        for axis, a in zip(("x", "y"), acc):
            cols[s["channels"][axis]] = a + 0.01 * a.std() * rng.standard_normal(t.size)
    table = np.column_stack(list(cols.values()))
    return ",".join(cols) + "\n" + "\n".join(",".join(f"{v:.6g}" for v in row) for row in table) + "\n"


def timed(fn, repeat: int):
    best, out = math.inf, None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t)
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--rate", type=float, default=2000.0)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    text = steady_csv(args.seconds, args.rate)
    sensors, scenario = example_sensor_map(), example_scenario()
    parse_s, rec = timed(lambda: parse_recording(text, "bench.csv", sensors), args.repeat)
    process_s, result = timed(lambda: process_recording(rec, sensors, scenario, model=False), args.repeat)
    total_s, with_model = timed(lambda: process_recording(rec, sensors, scenario), args.repeat)
    out = {"seconds": args.seconds, "rate_hz": args.rate, "channels": len(rec.channels), "bytes": len(text),
           "samples": int(rec.time_s.size), "segments": len(result.segments), "parse_s": parse_s,
           "process_s": process_s, "model_s": total_s - process_s, "read_and_processed_s": parse_s + process_s,
           "with_model_s": parse_s + total_s, "load_average": os.getloadavg()[0], "cpus": os.cpu_count(),
           "speed_rpm": result.segments[0].speed_rpm,
           "stroke_error_max": max(abs(o.measured.stroke_m / o.model.stroke_m - 1)
                                   for o in with_model.segments[0].sensors.values())}
    if args.json:
        print(json.dumps(out))
        return
    print(f"{out['samples']} samples × {out['channels']} channels ({out['bytes'] / 1e6:.1f} MB of CSV), "
          f"{out['segments']} segment at {out['speed_rpm']:.3f} rpm")
    print(f"parse {parse_s:.3f} s + process {process_s:.3f} s = {out['read_and_processed_s']:.3f} s "
          f"(target 2 s); the model at the sensors + {out['model_s']:.3f} s")
    print(f"largest stroke error against the model {out['stroke_error_max'] * 100:.3f} %; "
          f"load average {out['load_average']:.2f} on {out['cpus']} CPUs")


if __name__ == "__main__":
    main()
