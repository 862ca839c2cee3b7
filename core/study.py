"""Parameter studies (section 5): one numeric field over a list of values.

Each value gives a family member: the amplitude changes with impact at the
operating speed and an amplitude-frequency curve (Figs 14-16).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, Iterator

import numpy as np

from .model import FlipFlowModel
from .results import SolveResult
from .scenario import NUMERIC_FIELDS, Scenario
from .sweep import SweepResult

# Section 5's three studies: (field, "values" given by the paper, or "factors" of the scenario's value);
# 5.3's accelerations are not given by the paper (MODEL.md s.5)
PAPER_STUDY_VALUES = {
    "material_mass": ("material_mass_kg", "values", (5000.0, 6000.0, 7000.0)),
    "binding_coefficient": ("binding_coefficient", "values", (0.2, 0.3, 0.4)),
    "material_acceleration": ("panel_accel_g", "factors", (0.8, 1.0, 1.2)),
}


def _study_values(field: str, kind: str, numbers: tuple[float, ...]) -> Callable[[Scenario], list[float]]:
    if kind == "values":
        return lambda s: list(numbers)
    return lambda s: [f * getattr(s, field) for f in numbers]


PAPER_STUDIES = {name: (field, _study_values(field, kind, numbers)) for name, (field, kind, numbers) in PAPER_STUDY_VALUES.items()}


@dataclass(frozen=True)
class StudyMember:
    field: str
    value: float
    solve: SolveResult
    sweep: SweepResult | None


def iter_study(base: Scenario, field: str, values: list[float], omegas: np.ndarray | None,
               n_samples: int | None = None) -> Iterator[StudyMember]:
    """One member per value; `omegas` None skips the curves. Values are validated."""
    if field not in NUMERIC_FIELDS:
        raise ValueError(f"{field!r} is not a numeric scenario field")
    for value in values:
        scenario = base.with_changes(**{field: float(value)})
        model = FlipFlowModel(scenario) if n_samples is None else FlipFlowModel(scenario, n_samples)
        sweep = model.run_sweep(omegas) if omegas is not None else None
        yield StudyMember(field, float(value), model.run_solve(), sweep)


def run_study(base: Scenario, field: str, values: list[float], omegas: np.ndarray | None = None) -> list[StudyMember]:
    return list(iter_study(base, field, values, omegas))


def paper_study(base: Scenario, name: str, omegas: np.ndarray | None = None) -> list[StudyMember]:
    """One of section 5's studies on `base` (material_mass, binding_coefficient, material_acceleration)."""
    field, values = PAPER_STUDIES[name]
    return run_study(base, field, values(base), omegas)
