"""Verdicts: the figures a screen designer decides on, their allowed bands and pass / warn / fail.

Each key figure is computed by the design checks (core.checks) with impact, over one steady period,
and judged against its band of the design targets (core.targets: SI unit, default, provenance).
A value inside `pass` passes, inside `warn` warns, else fails; None is an open end of a band.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from .checks import DesignChecks
from .targets import DEFAULT_TARGETS, TARGET_DEFS, TARGET_OF_KEY_FIGURE, Targets

Band = tuple[float | None, float | None]
Status = Literal["pass", "warn", "fail"]


@dataclass(frozen=True)
class KeyFigure:
    name: str
    label: str
    si_unit: str
    help: str
    source: str
    pass_band: Band
    warn_band: Band


KEY_FIGURES: tuple[KeyFigure, ...] = tuple(
    KeyFigure(t.key_figure, t.label, t.si_unit, t.help, t.provenance, t.pass_band, t.warn_band)
    for t in TARGET_DEFS if t.key_figure)  # the defaults; a design is judged under its Targets

KEY_FIGURE_NAMES = tuple(k.name for k in KEY_FIGURES)


def inside(value: float, band: Band) -> bool:
    lo, hi = band
    return (lo is None or value >= lo) and (hi is None or value <= hi)


def status_of(value: float, pass_band: Band, warn_band: Band) -> Status:
    """pass inside the pass band, warn inside the warn band, fail beyond."""
    if inside(value, pass_band):
        return "pass"
    return "warn" if inside(value, warn_band) else "fail"


@dataclass(frozen=True)
class KeyValue:
    """A key figure's value (SI) at an operating point, and what it refers to."""

    value: float
    extras: dict


def key_figure_values(checks: DesignChecks) -> dict[str, KeyValue]:
    """The key figures of the design checks (with impact, one steady period), by name, in SI."""
    ind = checks.indicators
    nearest = min(checks.resonance_margins, key=lambda r: abs(r.relative_distance))
    side = max(ind.transmitted, key=lambda t: t.vertical_amplitude)
    return {
        "machine_index": KeyValue(ind.machine_index, {}),
        "main_stroke": KeyValue(ind.main_stroke_pp, {}),
        "floating_stroke": KeyValue(ind.stroke_x2_pp, {}),
        "floating_accel": KeyValue(ind.floating_accel_peak, {}),
        "foundation_force": KeyValue(ind.foundation_force_ratio, {"force_N": ind.foundation_force, "side": side.side}),
        "resonance_margin": KeyValue(abs(nearest.relative_distance),
                                     {"mode": nearest.mode + 1, "dominant_dof": nearest.dominant_dof,
                                      "harmonic": nearest.harmonic, "signed": nearest.relative_distance}),
    }


@dataclass(frozen=True)
class Verdict:
    """A key figure judged under the targets: its value, bands (SI) and status."""

    name: str  # the key figure
    target: str  # the target (a study metric) it is judged against
    value: float
    si_unit: str
    pass_band: Band
    warn_band: Band
    status: Status
    extras: dict


def verdicts(checks: DesignChecks, targets: Targets = DEFAULT_TARGETS) -> dict[str, Verdict]:
    """The six key figures of the design checks with their bands under `targets` and pass / warn / fail."""
    values = key_figure_values(checks)
    out = {}
    for k in KEY_FIGURES:
        t = TARGET_OF_KEY_FIGURE[k.name]
        band = targets.band(t.name)
        kv = values[k.name]
        out[k.name] = Verdict(k.name, t.name, kv.value, k.si_unit, band.pass_, band.warn,
                              status_of(kv.value, band.pass_, band.warn), kv.extras)
    return out


def target_status(value: float, name: str, targets: Targets = DEFAULT_TARGETS) -> Status:
    """pass / warn / fail of a metric's value under its target."""
    band = targets.band(name)
    return status_of(value, band.pass_, band.warn)
