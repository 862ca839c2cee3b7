"""Verdicts: the figures a screen designer decides on, their allowed bands and pass / warn / fail.

Each key figure is computed by the design checks (core.checks) with impact, over one steady period;
here are its name, SI unit, meaning, the default band and where that band comes from (provenance as
for the presets: a source, or `assumed: why`). A value inside `pass` passes, inside `warn` warns,
else fails; None is an open end of a band.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from .checks import DesignChecks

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


KEY_FIGURES: tuple[KeyFigure, ...] = (
    KeyFigure("machine_index", "machine index K", "-",
              "K = A·ω²/g with A the 0-peak amplitude of the main frame along the excitation line "
              "(x1·cos β + y1·sin β).",
              "common practice for vibrating screens: K = 3–5; warn within 10 % outside", (3.0, 5.0), (2.7, 5.5)),
    KeyFigure("main_stroke", "main-frame stroke", "m",
              "Peak-to-peak of the main frame's displacement along the excitation line, as screen makers quote "
              "the stroke.",
              "assumed: 6–10 mm peak-to-peak, the usual stroke of vibrating screens; warn 5–12 mm",
              (6e-3, 10e-3), (5e-3, 12e-3)),
    KeyFigure("floating_stroke", "floating-frame stroke", "m",
              "Peak-to-peak of x2, the floating frame relative to the main frame along the deck: the stroke "
              "that flexes the panels.",
              "assumed: 4–16 mm peak-to-peak flexes the panels without overstretching them; warn 3–20 mm",
              (4e-3, 16e-3), (3e-3, 20e-3)),
    KeyFigure("floating_accel", "floating-frame acceleration", "m/s2",
              "Peak magnitude of the floating frame's acceleration relative to the main frame, √(ẍ2² + ÿ2²).",
              "assumed: 1–8 g relative acceleration of the floating frame; warn 0.5–10 g",
              (9.81, 78.48), (4.905, 98.1)),
    KeyFigure("foundation_force", "dynamic force on the foundation", "-",
              "The larger side's dynamic vertical force amplitude on the foundation, as a fraction of that "
              "side's share P/2 of the excitation force.",
              "common isolation target: at most 10 % of P/2 passes, at most 20 % warns", (None, 0.10), (None, 0.20)),
    KeyFigure("resonance_margin", "nearest resonance margin", "-",
              "The smallest |ω_n − k·ω| / (k·ω) over the modes and k = 1, 2, 3 (the impact force excites "
              "superharmonics).",
              "common practice: at least 15 % passes, 10–15 % warns, below 10 % fails", (0.15, None), (0.10, None)),
)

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
