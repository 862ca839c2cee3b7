"""The OpenAPI fuzzing of tests/app/web/test_fuzz.py with many more examples per operation.

Run: python tests/bench/fuzz_long.py [--examples 300]
Starts its own server on a free loopback port (through the test's fixture) and
reports any 5xx, non-finite number or 4xx without a message, like the test.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]  # the repository root


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--examples", type=int, default=300, help="generated requests per operation")
    args = ap.parse_args()
    env = {**os.environ, "FLIPFLOW_FUZZ_EXAMPLES": str(args.examples)}
    return subprocess.call([sys.executable, "-m", "pytest", "-q", "tests/app/web/test_fuzz.py", "-k", "openapi_fuzz"],
                           cwd=REPO, env=env)


if __name__ == "__main__":
    sys.exit(main())
