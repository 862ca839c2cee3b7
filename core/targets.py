"""Design targets: every limit a design is judged against, defined once (SI, each key names its unit).

A target is a band on a study metric (core.metrics): a value inside `pass` passes, inside `warn`
warns, beyond fails; None is an open end. The verdict row (core.verdicts), the design checks'
flags (core.checks), the Campbell band, the operating window, the optimiser's "meet the targets"
constraints and the CLI and library all read one `Targets`.

Two thresholds of the resonance margin: the verdict and the Campbell band show pass (15 %) and
warn (10 %); a natural frequency closer than the warn end (the fail threshold) is flagged and
warned about by the solve. The rubber strains pass or fail (pass band = warn band).

The operating window's amplitude limits are 0-peak amplitudes, derived from the stroke bands
(peak-to-peak = 2 × 0-peak): main frame along the excitation line within the main-frame stroke's
pass band / 2, max(x2, y2) amplitude at most the floating-frame stroke's pass upper end / 2.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Optional

from pydantic import BaseModel, ConfigDict, Field, model_validator

from .si import G_M_S2

Bound = Optional[float]


def check_ordered(pass_band: tuple, warn_band: tuple) -> None:
    """ValueError naming the band whose lower end exceeds its upper end (null: an open end)."""
    for name, (lo, hi) in (("pass", pass_band), ("warn", warn_band)):
        if lo is not None and hi is not None and lo > hi:
            raise ValueError(f"{name}: the lower end {lo:g} exceeds the upper end {hi:g}")


class TargetBand(BaseModel):
    """A pass band and a warn band [low, high] in the target's SI unit; null is an open end."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True, populate_by_name=True)
    pass_: tuple[Bound, Bound] = Field(..., alias="pass")
    warn: tuple[Bound, Bound]

    @model_validator(mode="after")
    def _ordered(self) -> "TargetBand":
        check_ordered(self.pass_, self.warn)
        return self

    def as_json(self) -> dict[str, list[Bound]]:
        return {"pass": list(self.pass_), "warn": list(self.warn)}


@dataclass(frozen=True)
class TargetDef:
    """One target: the metric it bounds, its label and SI unit, the key figure it is (if any), its
    default bands and where they come from."""

    name: str  # a study metric of core.metrics
    label: str
    si_unit: str
    key_figure: str | None  # the verdict row's name for it (None: a check, not a key figure)
    help: str
    provenance: str
    pass_band: tuple[Bound, Bound]
    warn_band: tuple[Bound, Bound]


G = G_M_S2  # the bands below are quoted in g

TARGET_DEFS: tuple[TargetDef, ...] = (
    TargetDef("machine_index", "machine index K", "-", "machine_index",
              "K = A·ω²/g with A the 0-peak amplitude of the main frame along the excitation line "
              "(x1·cos β + y1·sin β).",
              "common practice for vibrating screens: K = 3–5; warn within 10 % outside", (3.0, 5.0), (2.7, 5.5)),
    TargetDef("main_stroke_m", "main-frame stroke", "m", "main_stroke",
              "Peak-to-peak of the main frame's displacement along the excitation line, as screen makers quote "
              "the stroke.",
              "assumed: 6–10 mm peak-to-peak, the usual stroke of vibrating screens; warn 5–12 mm",
              (6e-3, 10e-3), (5e-3, 12e-3)),
    TargetDef("floating_stroke_m", "floating-frame stroke", "m", "floating_stroke",
              "Peak-to-peak of x2, the floating frame relative to the main frame along the deck: the stroke "
              "that flexes the panels.",
              "assumed: 4–16 mm peak-to-peak flexes the panels without overstretching them; warn 3–20 mm",
              (4e-3, 16e-3), (3e-3, 20e-3)),
    TargetDef("floating_accel_m_s2", "floating-frame acceleration", "m/s2", "floating_accel",
              "Peak magnitude of the floating frame's acceleration relative to the main frame, √(ẍ2² + ÿ2²).",
              "assumed: 1–8 g relative acceleration of the floating frame; warn 0.5–10 g",
              (1 * G, 8 * G), (0.5 * G, 10 * G)),
    TargetDef("foundation_force_ratio", "dynamic force on the foundation", "-", "foundation_force",
              "The larger side's dynamic vertical force amplitude on the foundation, as a fraction of that "
              "side's share P/2 of the excitation force.",
              "common isolation target: at most 10 % of P/2 passes, at most 20 % warns", (None, 0.10), (None, 0.20)),
    TargetDef("resonance_margin_min", "nearest resonance margin", "-", "resonance_margin",
              "The smallest |ω_n − k·ω| / (k·ω) over the modes and k = 1, 2, 3 (the impact force excites "
              "superharmonics). Natural frequencies closer than the warn end are flagged.",
              "common practice: at least 15 % passes, 10–15 % warns, below 10 % fails", (0.15, None), (0.10, None)),
    TargetDef("rubber_shear_strain", "rubber shear strain", "-", None,
              "x2 amplitude / h of the rubber shear springs (h the checks' rubber height).",
              "assumed: shear strain amplitude of rubber springs in continuous service at most 0.5",
              (None, 0.5), (None, 0.5)),
    TargetDef("rubber_compression_strain", "rubber compression strain", "-", None,
              "y2 amplitude / h of the rubber shear springs (h the checks' rubber height).",
              "assumed: compression strain amplitude of rubber springs at most 0.15",
              (None, 0.15), (None, 0.15)),
)
TARGET_NAMES = tuple(t.name for t in TARGET_DEFS)
TARGETS_BY_NAME = {t.name: t for t in TARGET_DEFS}
TARGET_OF_KEY_FIGURE = {t.key_figure: t for t in TARGET_DEFS if t.key_figure}


def _band(t: TargetDef) -> Any:
    return Field(default_factory=lambda: TargetBand(pass_=t.pass_band, warn=t.warn_band), description=t.help)


class Targets(BaseModel):
    """The design targets; a partial document keeps the defaults of the targets it does not name."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True)
    machine_index: TargetBand = _band(TARGETS_BY_NAME["machine_index"])
    main_stroke_m: TargetBand = _band(TARGETS_BY_NAME["main_stroke_m"])
    floating_stroke_m: TargetBand = _band(TARGETS_BY_NAME["floating_stroke_m"])
    floating_accel_m_s2: TargetBand = _band(TARGETS_BY_NAME["floating_accel_m_s2"])
    foundation_force_ratio: TargetBand = _band(TARGETS_BY_NAME["foundation_force_ratio"])
    resonance_margin_min: TargetBand = _band(TARGETS_BY_NAME["resonance_margin_min"])
    rubber_shear_strain: TargetBand = _band(TARGETS_BY_NAME["rubber_shear_strain"])
    rubber_compression_strain: TargetBand = _band(TARGETS_BY_NAME["rubber_compression_strain"])

    def band(self, name: str) -> TargetBand:
        return getattr(self, name)

    def with_bands(self, bands: dict[str, TargetBand]) -> "Targets":
        """These targets with some bands replaced."""
        return self.model_copy(update=bands)

    # --- views: today's single-number knobs ---------------------------------------------------------

    @property
    def resonance_flag_margin(self) -> float:
        """The fail threshold of the resonance margin: closer natural frequencies are flagged."""
        return float(self.resonance_margin_min.warn[0] or 0.0)

    @property
    def resonance_pass_margin(self) -> float:
        return float(self.resonance_margin_min.pass_[0] or 0.0)

    def with_resonance_flag_margin(self, margin: float) -> "Targets":
        """The targets with the fail threshold set (the pass threshold raised to it if below)."""
        lo = self.resonance_margin_min.pass_[0]
        band = TargetBand(pass_=(max(lo or 0.0, margin), None), warn=(margin, None))
        return self.with_bands({"resonance_margin_min": band})

    @property
    def allowed_shear_strain(self) -> float:
        return float(self.rubber_shear_strain.pass_[1])

    @property
    def allowed_compression_strain(self) -> float:
        return float(self.rubber_compression_strain.pass_[1])

    def with_strain_limits(self, shear: float, compression: float) -> "Targets":
        return self.with_bands({"rubber_shear_strain": TargetBand(pass_=(None, shear), warn=(None, shear)),
                                "rubber_compression_strain": TargetBand(pass_=(None, compression),
                                                                        warn=(None, compression))})

    def window_amplitudes(self) -> tuple[float, float, float]:
        """The operating window's 0-peak limits [m]: main frame min and max along the excitation line
        (main-frame stroke pass band / 2) and max(x2, y2) (floating-frame stroke pass upper end / 2)."""
        lo, hi = self.main_stroke_m.pass_
        rel = self.floating_stroke_m.pass_[1]
        return (0.0 if lo is None else lo / 2, 1.0 if hi is None else hi / 2, 1.0 if rel is None else rel / 2)

    def constraints(self) -> list[tuple[str, str, float]]:
        """Every pass band as optimiser constraints (metric, '>=' or '<=', limit)."""
        out = []
        for name in TARGET_NAMES:
            lo, hi = self.band(name).pass_
            if lo is not None:
                out.append((name, ">=", float(lo)))
            if hi is not None:
                out.append((name, "<=", float(hi)))
        return out


DEFAULT_TARGETS = Targets()


def targets_doc() -> list[dict[str, Any]]:
    """Every target with its SI unit, default bands and provenance (GET /api/schema: targets)."""
    return [{"name": t.name, "label": t.label, "unit": t.si_unit, "key_figure": t.key_figure, "help": t.help,
             "provenance": t.provenance, "default": DEFAULT_TARGETS.band(t.name).as_json()} for t in TARGET_DEFS]
