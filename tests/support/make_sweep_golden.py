"""Write tests/data/sweep-golden.json: the core's own with-impact sweeps, pinned for regression tests.

The reference implementation (tests/data/reference-cases.json) and the core agree on the with-impact
sweeps only to about 3.6e-6 (the sweep keeps 128 harmonics and refines its extrema by a parabola), too
loosely to catch a small regression. test_core_regression.py therefore also compares the sweep with
this file at 1e-9 relative. Regenerate it only after a deliberate change of the sweep's numerics,
and say so in the commit:

    PYTHONPATH=. python tests/support/make_sweep_golden.py

Units as in reference-cases.json: mm for x1, y1, x2, y2; rad for phi; the same 40 frequencies.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the repository root

from flipflow.core.matrices import DOFS  # noqa: E402
from flipflow.core.model import FlipFlowModel  # noqa: E402
from flipflow.core.scenario import resolve  # noqa: E402

GOLDEN_PATH = Path(__file__).parent.parent / "data" / "sweep-golden.json"
PRESETS = ("paper-calibrated", "paper-printed")
FREQS_HZ = np.linspace(1, 30, 40)  # the reference file's sweep frequencies
DESCRIPTION = ("The core's own with-impact sweeps (amplitude and offset per DOF) of the two presets at "
               "linspace(1, 30, 40) Hz, 2048 samples per period, written by tests/support/make_sweep_golden.py "
               "for the 1e-9 regression test; mm for x1, y1, x2, y2, rad for phi.")


def unit(dof: str) -> float:
    return 1.0 if dof == "phi" else 1e3


def golden() -> dict:
    out = {"description": DESCRIPTION, "freqs_hz": FREQS_HZ.tolist(), "presets": {}}
    for name in PRESETS:
        sw = FlipFlowModel(resolve(name)).run_sweep(2 * math.pi * FREQS_HZ)
        out["presets"][name] = {
            "with_impact": {d: (sw.amplitude_with[i] * unit(d)).tolist() for i, d in enumerate(DOFS)},
            "offset_with_impact": {d: (sw.offset_with[i] * unit(d)).tolist() for i, d in enumerate(DOFS)},
        }
    return out


if __name__ == "__main__":
    GOLDEN_PATH.write_text(json.dumps(golden(), indent=1) + "\n", encoding="utf-8")
    print(f"wrote {GOLDEN_PATH}")
