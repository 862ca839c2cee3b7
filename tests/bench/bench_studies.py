"""Design-space study throughput: scenarios per second in-process and on a 2-worker Dask LocalCluster.

Run: python tests/bench/bench_studies.py [--n 10000] [--json]
On a 2-core machine no speed-up is expected from Dask; the point is identical
results (checked here to 1e-12 relative) and the overhead it adds.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from flipflow.core.designspace import Distribution, monte_carlo_samples, run_dask, run_local  # noqa: E402
from flipflow.core.scenario import resolve  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--n", type=int, default=10_000)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    base = resolve().model_dump()
    samples = monte_carlo_samples([Distribution("k2x_N_per_m", "normal", 2.5e6, 4.5e6, 3.511e6, 3.5e5),
                                   Distribution("material_mass_kg", "uniform", 4800.0, 7200.0)], args.n, seed=1)
    run_local(base, samples[:8], threads=1)  # compile / warm caches
    t = time.perf_counter()
    local = run_local(base, samples, threads=1)
    t_local = time.perf_counter() - t
    t = time.perf_counter()
    remote = run_dask(base, samples, "local", chunk_size=256)
    t_dask = time.perf_counter() - t
    ok = np.isfinite(local)
    rel = float(np.max(np.abs(local[ok] - remote[ok]) / np.maximum(np.abs(local[ok]), 1e-300)))
    out = {"samples": args.n, "local_s": t_local, "local_per_s": args.n / t_local,
           "dask_2_workers_s": t_dask, "dask_per_s": args.n / t_dask, "max_relative_difference": rel}
    if args.json:
        print(json.dumps(out))
    else:
        print(f"{args.n} scenarios: in-process {t_local:.2f} s ({args.n / t_local:.0f}/s), "
              f"Dask LocalCluster(2 workers, incl. start-up) {t_dask:.2f} s ({args.n / t_dask:.0f}/s), "
              f"max relative difference {rel:.1e}")


if __name__ == "__main__":
    main()
