"""A scenario's design ranges and what in it is implausible (the tables live in `core.fields`).

The design range is what a slider spans around a preset's value (the speed's kept where the same
machine can be moved to); the plausible range says where an input, or a key figure of the result,
stops describing an industrial flip-flow screen. Neither limits what may be typed: the valid range
on `Scenario` does that.
"""

from __future__ import annotations

from dataclasses import dataclass

from .fields import PLAUSIBLE, Plausible, design_span
from .scenario import NUMERIC_FIELDS, Scenario, field_range
from .si import G_M_S2
from .speed import same_machine_speed_range


def design_ranges(scenario: Scenario) -> dict[str, tuple[float, float]]:
    """Every numeric field's design range around the scenario's values: ÷2 … ×2 (a decade for
    stiffness and damping); the speed's also where the same machine can run (e.g. T ≤ 100 g), the
    centroid angle's inside the arc angle."""
    values = scenario.model_dump()
    out = {n: design_span(n, values[n], field_range(n)) for n in NUMERIC_FIELDS}
    n_lo, n_hi = same_machine_speed_range(scenario)
    lo, hi = out["speed_rpm"]
    out["speed_rpm"] = (max(lo, n_lo), min(hi, n_hi))
    lo, hi = out["centroid_angle_deg"]
    out["centroid_angle_deg"] = (lo, min(hi, scenario.arc_angle_deg))
    return out


# Key figures of the result (SI, as `core.verdicts.key_figure_values` gives them) beyond which the
# design is not a working screen, whatever the bands say.
PLAUSIBLE_KEY_FIGURES: dict[str, Plausible] = {
    "machine_index": Plausible(0.5, 15, "vibrating screens run at K ≈ 2–8; beyond 15 no screen holds together"),
    "main_stroke": Plausible(0.5e-3, 40e-3, "main-frame strokes of screens are a few millimetres"),
    "floating_stroke": Plausible(0.5e-3, 60e-3, "panels flex by millimetres to a few centimetres"),
    "floating_accel": Plausible(0.5 * G_M_S2, 100 * G_M_S2, "floating frames accelerate with a few to some tens of g"),
}


@dataclass(frozen=True)
class Finding:
    """A value outside its plausible range: a field of the scenario or a key figure of the result."""

    name: str
    kind: str  # "field" or "key_figure"
    value: float
    plausible: Plausible


def implausible_fields(scenario: Scenario) -> list[Finding]:
    """The scenario's inputs outside their plausible range."""
    values = scenario.model_dump()
    return [Finding(n, "field", values[n], p) for n, p in PLAUSIBLE.items() if not p.lo <= values[n] <= p.hi]


def implausible_key_figures(values_si: dict[str, float]) -> list[Finding]:
    """The key figures (SI) outside their plausible range."""
    return [Finding(n, "key_figure", values_si[n], p) for n, p in PLAUSIBLE_KEY_FIGURES.items()
            if n in values_si and not p.lo <= values_si[n] <= p.hi]
