"""The same machine at another speed (MODEL.md section 5): one rule for every place that moves a speed.

A scenario's panel_accel_g and panel_work_time_s are the values at its own speed n0. Moving the
machine to n = r·n0 scales T by r² and t1 by 1/r (`panel_scaling: omega2`; unchanged with
`constant`) and keeps P = m0e·ω² (`excitation: unbalance`) or P fixed (`constant_force`, i.e.
m0e·(n0/n)² when written as a scenario). Sweeps (`Machine.panel_at`, `Machine.excitation_force`),
the operating window, studies, sensitivity and optimisation all use these factors.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

from .scenario import Scenario, field_range


@dataclass(frozen=True)
class SpeedScaling:
    """Factors that move a machine from its speed n0 to n = ratio·n0."""

    panel_accel: float  # T(n) = T(n0)·panel_accel
    panel_work_time: float  # t1(n) = t1(n0)·panel_work_time
    force: float  # P(n) = P(n0)·force


def panel_factors(ratio: float, panel_scaling: str) -> tuple[float, float]:
    """T and t1 factors for n/n0 = ratio > 0: (ratio², 1/ratio) with `omega2`, (1, 1) with `constant`."""
    if panel_scaling == "constant":
        return 1.0, 1.0
    return ratio * ratio, 1.0 / ratio


def force_factor(ratio: float, excitation: str) -> float:
    """P(n)/P(n0): ratio² for `unbalance` (P = m0e·ω²), 1 for `constant_force`."""
    return ratio * ratio if excitation == "unbalance" else 1.0


def unbalance_factor(ratio: float, excitation: str) -> float:
    """m0e(n)/m0e(n0) of the scenario written out at n: 1 for `unbalance`, (n0/n)² for `constant_force`
    (so that m0e·ω² keeps P fixed); exactly 1, not r²/r², when nothing changes."""
    return 1.0 if excitation == "unbalance" else 1.0 / (ratio * ratio)


def speed_scaling(ratio: float, panel_scaling: str, excitation: str) -> SpeedScaling:
    """All factors of MODEL.md s.5 for the speed ratio n/n0 = ω/ω0."""
    return SpeedScaling(*panel_factors(ratio, panel_scaling), force_factor(ratio, excitation))


SPEED_SCALED_FIELDS = ("panel_accel_g", "panel_work_time_s", "m0e_kg_m")


def field_factor(scenario: Scenario, name: str, speed_rpm: float) -> float:
    """How `same_machine_at(scenario, speed_rpm)` scales the field `name` (1 for every field it keeps)."""
    ratio = speed_rpm / scenario.speed_rpm
    if name in ("panel_accel_g", "panel_work_time_s"):
        return panel_factors(ratio, scenario.panel_scaling)[0 if name == "panel_accel_g" else 1]
    return unbalance_factor(ratio, scenario.excitation) if name == "m0e_kg_m" else 1.0


def same_machine_at(scenario: Scenario, speed_rpm: float) -> Scenario:
    """`scenario`'s machine moved to `speed_rpm` (MODEL.md s.5), written out as a scenario.

    Solving the result at its own speed gives what a sweep of `scenario` gives at that speed.
    Nothing is clipped: a scaled value outside its field's valid range raises pydantic's
    ValidationError naming that field.
    """
    ratio = speed_rpm / scenario.speed_rpm
    f = speed_scaling(ratio, scenario.panel_scaling, scenario.excitation)
    return scenario.with_changes(
        speed_rpm=float(speed_rpm),
        panel_accel_g=scenario.panel_accel_g * f.panel_accel,
        panel_work_time_s=scenario.panel_work_time_s * f.panel_work_time,
        m0e_kg_m=scenario.m0e_kg_m * unbalance_factor(ratio, scenario.excitation),
    )


def moved_sample(base: dict, override: dict[str, float]) -> Scenario:
    """A study sample: the base with the override's other fields applied literally, then the machine
    moved to the override's speed_rpm (if it has one) as the same machine."""
    literal = {k: v for k, v in override.items() if k != "speed_rpm"}
    scenario = Scenario.model_validate({**base, **literal})
    return same_machine_at(scenario, override["speed_rpm"]) if "speed_rpm" in override else scenario


@dataclass(frozen=True)
class SpeedLimit:
    """A bound of a speed-scaled field: beyond `value`, the machine moved to `row`'s speed leaves the
    field's valid range (`limit`), the field being scaled by `factor` there."""

    value: float
    row: Any = None  # a measurement row (core.measurements.Measurement): its number and speed
    factor: float = 1.0
    limit: float = 0.0

    def text(self, name: str, side: str) -> str:
        r = self.row
        return (f"at row {r.row} ({r.speed_rpm:g} rpm) the same machine has {name} × {self.factor:.6g}, so a value "
                f"{'above' if side == 'upper' else 'below'} {self.value:.6g} leaves its valid range "
                f"({'maximum' if side == 'upper' else 'minimum'} {self.limit:g})")


SPEED_ROUNDING = 1e-12  # speed-derived bounds kept this far inside, so that the moved value is valid


def valid_at_speeds(scenario: Scenario, name: str, rows: Sequence[Any]) -> tuple[SpeedLimit, SpeedLimit]:
    """The lowest and highest values of `name` whose machine, moved to every row's speed (MODEL.md s.5:
    T, t1 and, through P, the unbalance scale), stays in the field's valid range; `rows` have `row` and
    `speed_rpm` (measurement rows)."""
    lo, hi = field_range(name)
    low, high = SpeedLimit(lo), SpeedLimit(hi)
    for r in rows:
        f = field_factor(scenario, name, r.speed_rpm)
        if f != 1.0 and hi / f * (1 - SPEED_ROUNDING) < high.value:
            high = SpeedLimit(hi / f * (1 - SPEED_ROUNDING), r, f, hi)
        if f != 1.0 and lo / f * (1 + SPEED_ROUNDING) > low.value:
            low = SpeedLimit(lo / f * (1 + SPEED_ROUNDING), r, f, lo)
    return low, high


def same_machine_speed_range(scenario: Scenario) -> tuple[float, float]:
    """The speeds [rpm] the scenario's machine can be moved to (`same_machine_at`) with every scaled
    field inside its valid range, e.g. T·(n/n0)² ≤ 100 g; a hair inside the exact limits."""
    lo, hi = field_range("speed_rpm")
    n0 = scenario.speed_rpm
    r_lo, r_hi = lo / n0, hi / n0
    if scenario.panel_scaling == "omega2":
        t_hi = field_range("panel_accel_g")[1]
        t1_lo, t1_hi = field_range("panel_work_time_s")
        if scenario.panel_accel_g > 0:
            r_hi = min(r_hi, math.sqrt(t_hi / scenario.panel_accel_g))
        r_lo = max(r_lo, scenario.panel_work_time_s / t1_hi)
        r_hi = min(r_hi, scenario.panel_work_time_s / t1_lo)
    if scenario.excitation == "constant_force":
        m_lo, m_hi = field_range("m0e_kg_m")
        r_lo = max(r_lo, math.sqrt(scenario.m0e_kg_m / m_hi))
        r_hi = min(r_hi, math.sqrt(scenario.m0e_kg_m / m_lo))
    return n0 * r_lo * (1 + EDGE), n0 * r_hi * (1 - EDGE)


EDGE = 1e-9  # the range stops this far inside the exact limits, so rounding never crosses them
