#!/usr/bin/env python
"""Time of one calibration: four fields, 50 rows at five speeds, empty and loaded, 8 starts.

    python bench/bench_calibration.py            # a small table
    python bench/bench_calibration.py --json     # the same numbers as JSON

The rows (x1, y1, y2, φ amplitudes and the x1 offset loaded with impact; x1, y1, x2, y2, φ amplitudes
empty; 700-930 rpm) are the model's own values for the default preset with m0e ×1.2, k2y ×0.8,
J1 ×1.3 and Δt ×1.5, with 1 % Gaussian noise (seeded); the fit starts from the default preset, the
default bounds (÷3 ... ×3) and seed. The target is 15 s on 2 cores. Reported: wall time of each
repetition after a warm-up (numba's compilation is not timed), model evaluations, the load average.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))

from flipflow.core.calibration import DEFAULT_STARTS, calibrate, fit_field  # noqa: E402
from flipflow.core.measurements import measurements_from_records  # noqa: E402
from flipflow.core.row_model import simulate  # noqa: E402
from flipflow.core.scenario import resolve  # noqa: E402

SPEEDS = (700.0, 760.0, 813.0, 870.0, 930.0)
LOADED = (("x1_amplitude", "mm"), ("y1_amplitude", "mm"), ("y2_amplitude", "mm"), ("phi_amplitude", "rad"),
          ("x1_offset", "mm"))
EMPTY = (("x1_amplitude", "mm"), ("y1_amplitude", "mm"), ("x2_amplitude", "mm"), ("y2_amplitude", "mm"),
         ("phi_amplitude", "rad"))
FIELDS = ("m0e_kg_m", "k2y_N_per_m", "J1_kg_m2", "impact_duration_s")
TARGET_S = 15.0


def problem():
    base = resolve("paper-calibrated")
    truth = base.with_changes(m0e_kg_m=base.m0e_kg_m * 1.2, k2y_N_per_m=base.k2y_N_per_m * 0.8,
                              J1_kg_m2=base.J1_kg_m2 * 1.3, impact_duration_s=base.impact_duration_s * 1.5)
    cells = [{"speed_rpm": n, "quantity": q, "condition": c, "value": 1.0, "unit": u}
             for n in SPEEDS for c, quantities in (("with_impact", LOADED), ("empty", EMPTY)) for q, u in quantities]
    return base, truth, simulate(truth, measurements_from_records("bench", cells), 0.01, 1, "bench")


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    base, truth, data = problem()
    fields = [fit_field(base, n) for n in FIELDS]
    calibrate(base, data, fields, starts=1)  # warm-up: numba's compiled kernels are loaded
    times, result = [], None
    for _ in range(args.repeat):
        t = time.perf_counter()
        result = calibrate(base, data, fields, starts=DEFAULT_STARTS)
        times.append(time.perf_counter() - t)
    out = {
        "rows": len(data.rows), "fields": len(fields), "starts": DEFAULT_STARTS,
        "cpu_count": os.cpu_count(), "load_average_1min": os.getloadavg()[0],
        "seconds": times, "median_s": statistics.median(times), "target_s": TARGET_S,
        "evaluations": sum(s.evaluations for s in result.starts),
        "chi_square": result.chi_square, "reduced_chi_square": result.reduced_chi_square,
        "recovered": {f.name: {"value": f.value, "stderr": f.stderr, "truth": getattr(truth, f.name)}
                      for f in result.fitted},
    }
    if args.json:
        print(json.dumps(out))
        return 0
    print(f"calibration: {out['rows']} rows, {out['fields']} fields, {out['starts']} starts, "
          f"{out['evaluations']} model evaluations per run")
    print(f"wall time: median {out['median_s']:.2f} s over {args.repeat} runs "
          f"({', '.join(f'{t:.2f}' for t in times)}); target {TARGET_S:g} s; "
          f"load average {out['load_average_1min']:.1f} on {out['cpu_count']} cores")
    print(f"χ² = {result.chi_square:.4g}, reduced χ² = {result.reduced_chi_square:.3f}")
    for name, f in out["recovered"].items():
        print(f"  {name:<20} {f['value']:.6g} ± {f['stderr']:.3g}   (truth {f['truth']:.6g})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
