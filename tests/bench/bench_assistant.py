"""The design assistant's wall times: a Sobol' study and a constrained optimisation, against one solve.

Run: python tests/bench/bench_assistant.py [--fields 10] [--n 1024] [--json]
The solver's per-scenario cost should be the limit, not the orchestration: the script reports model
runs per second against the rate of single solves done one after another.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from flipflow.core.metrics import solved_metrics  # noqa: E402
from flipflow.core.optimize import Constraint, Decision, Objective, optimize  # noqa: E402
from flipflow.core.scenario import resolve  # noqa: E402
from flipflow.core.sensitivity import field_distribution, run_sobol  # noqa: E402

SOBOL_FIELDS = [("k2x_N_per_m", "normal", 3.511e6, 3.5e5), ("k2y_N_per_m", "uniform", 2.5e8, 3.5e8),
                ("k1y_N_per_m", "uniform", 7e6, 1e7), ("m0e_kg_m", "uniform", 110.0, 140.0),
                ("J1_kg_m2", "loguniform", 5000.0, 8000.0), ("material_mass_kg", "uniform", 4800.0, 7200.0),
                ("binding_coefficient", "uniform", 0.15, 0.25), ("panel_accel_g", "uniform", 40.0, 60.0),
                ("impact_duration_s", "loguniform", 0.002, 0.004), ("c2x_N_s_per_m", "uniform", 2e4, 4e4)]


def single_solve_rate(base, n: int = 50) -> float:
    solved_metrics(base)  # warm up
    t = time.perf_counter()
    for _ in range(n):
        solved_metrics(base)
    return n / (time.perf_counter() - t)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--fields", type=int, default=10)
    ap.add_argument("--n", type=int, default=1024)
    ap.add_argument("--second-order", action="store_true", help="also S2: N·(2D + 2) runs (22 528 for 10 fields)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    base = resolve()
    rate = single_solve_rate(base)
    dists = [field_distribution(*f) for f in SOBOL_FIELDS[:args.fields]]
    t = time.perf_counter()
    sobol = run_sobol(base.model_dump(), dists, args.n, seed=1, second_order=args.second_order)
    t_sobol = time.perf_counter() - t
    decisions = [Decision("speed_rpm", 700, 1000), Decision("k2x_N_per_m", 2.5e6, 5e6),
                 Decision("k2y_N_per_m", 2e8, 4e8), Decision("m0e_kg_m", 100, 150)]
    t = time.perf_counter()
    opt = optimize(base, decisions, [Objective("floating_stroke_m", "maximize")],
                   [Constraint("resonance_margin_min", ">=", 0.10), Constraint("main_stroke_m", ">=", 0.0085),
                    Constraint("main_stroke_m", "<=", 0.0095)], seed=1)
    t_opt = time.perf_counter() - t
    out = {"single_solves_per_s": rate,
           "sobol": {"fields": len(dists), "n_base": args.n, "runs": sobol.n_samples, "valid": sobol.valid,
                     "wall_s": t_sobol, "runs_per_s": sobol.n_samples / t_sobol},
           "optimize": {"fields": len(decisions), "evaluations": opt.evaluations, "wall_s": t_opt,
                        "evaluations_per_s": opt.evaluations / t_opt, "feasible": opt.feasible,
                        "message": opt.message}}
    if args.json:
        print(json.dumps(out))
        return
    print(f"single solves, one after another: {rate:.0f}/s")
    s = out["sobol"]
    print(f"Sobol': {s['fields']} fields, N = {s['n_base']}: {s['runs']} runs ({s['valid']} valid) in "
          f"{s['wall_s']:.1f} s = {s['runs_per_s']:.0f} runs/s")
    o = out["optimize"]
    print(f"optimisation: {o['fields']} fields, {o['evaluations']} designs in {o['wall_s']:.1f} s = "
          f"{o['evaluations_per_s']:.0f}/s; {o['message']}")


if __name__ == "__main__":
    main()
