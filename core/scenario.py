"""The scenario: the user-facing parameter set of MODEL.md section 7.

Field names carry their units (deg, rpm, g, ...). This module only validates;
`core.si.to_si` converts a scenario into SI once, at the core's boundary.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources
from typing import Any, Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

MassPlacement = Literal["floating", "split", "main", "none"]
Excitation = Literal["unbalance", "constant_force"]
ImpactFeedback = Literal["none", "self_consistent"]
ForceSplit = Literal["paper", "lagrange"]
PanelScaling = Literal["omega2", "constant"]

OPTION_FIELDS = ("mass_placement", "excitation", "impact_feedback", "force_split", "panel_scaling")


def _num(lo: float, hi: float, description: str) -> Any:
    return Field(ge=lo, le=hi, description=description, json_schema_extra={"unit_range": [lo, hi]})


class Scenario(BaseModel):
    """One flip-flow screen, as a designer describes it (MODEL.md section 7)."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, frozen=True, strict=True)

    speed_rpm: float = _num(30, 3000, "n, operating speed of the exciters [rpm]")
    gamma_deg: float = _num(0, 45, "γ, installation angle of the deck [deg]")
    beta_deg: float = _num(0, 90, "β, excitation angle from the screen x axis [deg]")
    m1_kg: float = _num(1, 1e6, "m1, main frame mass [kg]")
    m2_kg: float = _num(1, 1e6, "m2, floating frame mass [kg]")
    J1_kg_m2: float = _num(1, 1e8, "J1, rotational inertia of the screen body [kg·m²]")
    m0e_kg_m: float = _num(1e-3, 1e4, "m0·e, total rotor unbalance [kg·m]")
    l1_m: float = _num(-2, 2, "l1, offset of the excitation line from the centroid [m]")
    l2_m: float = _num(0.01, 20, "l2, centroid to isolation spring, horizontal [m]")
    k1x_N_per_m: float = _num(1e3, 1e11, "k1x, isolation springs, x [N/m]")
    k1y_N_per_m: float = _num(1e3, 1e11, "k1y, isolation springs, y [N/m]")
    k2x_N_per_m: float = _num(1e3, 1e11, "k2x, rubber shear springs, shear [N/m]")
    k2y_N_per_m: float = _num(1e3, 1e11, "k2y, rubber shear springs, compression [N/m]")
    k3x_N_per_m: float = _num(0, 1e11, "k3x, screen panels, flexural [N/m]")
    c1x_N_s_per_m: float = _num(0, 1e9, "c1x, isolation spring damping, x [N·s/m]")
    c1y_N_s_per_m: float = _num(0, 1e9, "c1y, isolation spring damping, y [N·s/m]")
    c2x_N_s_per_m: float = _num(0, 1e9, "c2x, rubber spring damping, x [N·s/m]")
    c2y_N_s_per_m: float = _num(0, 1e9, "c2y, rubber spring damping, y [N·s/m]")
    c3x_N_s_per_m: float = _num(0, 1e9, "c3x, screen panel damping, x [N·s/m]")
    material_mass_kg: float = _num(0, 1e5, "m, material mass on the deck [kg]")
    binding_coefficient: float = _num(0, 1, "η, material binding coefficient [-]")
    panel_accel_g: float = _num(0, 100, "T/g, panel acceleration amplitude [g]")
    panel_work_time_s: float = _num(1e-5, 0.1, "t1, single working time of a panel [s]")
    impact_duration_s: float = _num(1e-4, 1, "Δt, duration of one impact [s]")
    arc_angle_deg: float = _num(1, 85, "δ, arc angle of the deck [deg]")
    arc_radius_m: float = _num(0.1, 100, "R, arc radius of the floating frame [m]")
    centroid_radius_m: float = _num(0.1, 100, "R1, arc centre to the centroid [m]")
    centroid_angle_deg: float = _num(0, 85, "σ1, centroid angle from the discharge end [deg]")
    mass_placement: MassPlacement = Field(description="where the participating material mass sits")
    excitation: Excitation = Field(description="P = m0e·ω² or fixed at the operating speed")
    impact_feedback: ImpactFeedback = Field(description="B, ψ from the no-impact or the impact response")
    force_split: ForceSplit = Field(description="how F_x, F_y enter the generalized force (eq 41)")
    panel_scaling: PanelScaling = Field(description="how T and t1 follow ω in sweeps")

    @model_validator(mode="after")
    def _centroid_inside_arc(self) -> "Scenario":
        if self.centroid_angle_deg > self.arc_angle_deg:
            raise ValueError(
                f"centroid_angle_deg ({self.centroid_angle_deg}) must lie in "
                f"[0, arc_angle_deg = {self.arc_angle_deg}]"
            )
        return self

    def with_changes(self, **changes: Any) -> "Scenario":
        """A new, re-validated scenario with some fields changed."""
        return Scenario.model_validate({**self.model_dump(), **changes})


NUMERIC_FIELDS = tuple(
    name for name, f in Scenario.model_fields.items() if name not in OPTION_FIELDS
)


def field_range(name: str) -> tuple[float, float]:
    """The valid [lo, hi] of a numeric field (MODEL.md section 7)."""
    extra = Scenario.model_fields[name].json_schema_extra or {}
    lo, hi = extra["unit_range"]
    return float(lo), float(hi)


@dataclass(frozen=True)
class Preset:
    """A named parameter set; each value carries its provenance."""

    name: str
    title: str
    description: str
    scenario: Scenario
    provenance: dict[str, str]

    def provenance_kind(self, field: str) -> str:
        """`paper`, `assumed` or `calibrated`."""
        return self.provenance[field].split(":", 1)[0].strip()


def _presets_document() -> dict[str, Any]:
    text = resources.files("flipflow.core").joinpath("data/presets.json").read_text(encoding="utf-8")
    return json.loads(text)


@lru_cache(maxsize=1)
def presets() -> dict[str, Preset]:
    """All shipped presets, by name."""
    doc = _presets_document()
    return {
        name: Preset(
            name=name,
            title=p["title"],
            description=p["description"],
            scenario=Scenario.model_validate(p["params"]),
            provenance=dict(p["provenance"]),
        )
        for name, p in doc["presets"].items()
    }


@lru_cache(maxsize=1)
def default_preset_name() -> str:
    return str(_presets_document()["default"])


@lru_cache(maxsize=1)
def paper_figures() -> tuple[dict[str, Any], ...]:
    """Every figure the paper reports, with its consistency verdict."""
    return tuple(_presets_document()["paper_figures"])


class UnknownPreset(KeyError):
    """A preset name that is not shipped."""


def resolve(preset: str | None = None, overrides: dict[str, Any] | None = None) -> Scenario:
    """A preset with some fields overridden, validated as a whole.

    Raises `UnknownPreset` or pydantic's `ValidationError`.
    """
    name = preset or default_preset_name()
    if name not in presets():
        raise UnknownPreset(name)
    base = presets()[name].scenario.model_dump()
    return Scenario.model_validate({**base, **(overrides or {})})


def validation_reason(exc: ValidationError) -> str:
    """'field: reason; ...' for every error of a scenario validation."""
    return "; ".join(f"{'.'.join(map(str, e['loc'])) or 'scenario'}: {e['msg']}" for e in exc.errors())


def example_scenario() -> Scenario:
    """The default preset, ready for docstrings and tests."""
    return resolve()


__all__ = [
    "Scenario",
    "Preset",
    "presets",
    "default_preset_name",
    "paper_figures",
    "resolve",
    "example_scenario",
    "UnknownPreset",
    "ValidationError",
    "validation_reason",
    "NUMERIC_FIELDS",
    "OPTION_FIELDS",
    "field_range",
]
