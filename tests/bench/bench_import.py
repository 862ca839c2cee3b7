#!/usr/bin/env python
"""Start-up cost of the library and the command, each in a fresh interpreter.

    python tests/bench/bench_import.py            # a small table (median of --n runs)
    python tests/bench/bench_import.py --json

(a) baseline: `import numpy, scipy.integrate, scipy.signal, numba` (the scientific stack the core needs);
(b) `import flipflow`; (c) `import flipflow` and one solve of the default preset; (d) `flipflow --help`.
Each is also given as a ratio to the baseline of the same run, and (b) says which web modules it loaded
(fastapi, starlette, uvicorn, viser, kaleido: none is the aim; they load with a server or an export).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time

WEB = ("fastapi", "starlette", "uvicorn", "viser", "kaleido")
CASES = {
    "baseline (numpy, scipy, numba)": "import numpy, scipy.integrate, scipy.signal, numba",
    "import flipflow": "import flipflow",
    "import flipflow + one solve": "import flipflow; flipflow.Model(flipflow.load_preset('paper-calibrated')).solve()",
    "flipflow --help": "import sys; sys.argv = ['flipflow', '--help']\nfrom flipflow.app.cli.commands import entry\n"
                       "try:\n    entry()\nexcept SystemExit:\n    pass",
}


def seconds(code: str) -> float:
    began = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, timeout=300)
    return time.perf_counter() - began


def web_modules() -> list[str]:
    code = f"import flipflow, sys; print(sorted({{m.split('.')[0] for m in sys.modules}} & set({WEB!r})))"
    return json.loads(subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True,
                                     timeout=300).stdout.replace("'", '"'))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=5, help="runs per case (the median is reported)")
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    seconds(CASES["import flipflow + one solve"])  # warm-up: numba's cache and the file system
    times = {name: statistics.median(seconds(code) for _ in range(args.n)) for name, code in CASES.items()}
    base = times["baseline (numpy, scipy, numba)"]
    out = {"seconds": times, "ratio_to_baseline": {k: v / base for k, v in times.items()},
           "web_modules_of_import_flipflow": web_modules()}
    if args.json:
        print(json.dumps(out, indent=1))
        return
    for name, t in times.items():
        print(f"{name:<34} {t:6.2f} s   {t / base:5.2f} x baseline")
    print(f"web modules loaded by import flipflow: {out['web_modules_of_import_flipflow'] or 'none'}")


if __name__ == "__main__":
    main()
