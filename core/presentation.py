"""The presentation table: every result quantity's SI unit, the unit the API and CLI show it in, and its
keys — defined once. `app/api/serialize.py` (the API's view: mm, g, Hz, rpm) and `app/library/results.py`
(the library's SI view) both build their dicts from here, and `GET /api/schema` serves it (`dofs`,
`presentation`) so the dashboard converts by the same rules.

Units only: no HTTP, no JSON encoding.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Iterable

from .matrices import DOFS  # q = [x1, y1, x2, y2, φ] (MODEL.md section 1)
from .si import G_M_S2

DOF_SYMBOL = {"x1": "x₁", "y1": "y₁", "x2": "x₂", "y2": "y₂", "phi": "φ"}
DOF_DESCRIPTION = {"x1": "main frame, along the deck", "y1": "main frame, normal to the deck",
             "x2": "floating frame relative to the main frame, along the deck",
             "y2": "floating frame relative to the main frame, normal to the deck", "phi": "rotation of the screen body"}
DOF_SI_UNIT = {dof: ("rad" if dof == "phi" else "m") for dof in DOFS}  # φ the rotation, the others lengths
LINEAR_DOFS = tuple(d for d in DOFS if DOF_SI_UNIT[d] == "m")

# SI unit -> the unit the API (JSON, CLI) shows it in by default
API_UNIT = {"m": "mm", "rad": "rad", "m/s2": "g", "-": "-", "N": "N", "N·m": "N·m", "rad/s": "Hz", "s": "s"}
# (from, to) -> factor: value_to = value_from · factor
FACTORS = {("m", "mm"): 1e3, ("m", "m"): 1.0, ("rad", "rad"): 1.0, ("m/s2", "g"): 1.0 / G_M_S2,
           ("m/s2", "m/s2"): 1.0, ("-", "-"): 1.0, ("N", "N"): 1.0, ("N", "kN"): 1e-3, ("N·m", "N·m"): 1.0,
           ("N·m", "kN·m"): 1e-3, ("rad/s", "Hz"): 1.0 / (2 * math.pi), ("rad/s", "rpm"): 60.0 / (2 * math.pi),
           ("rad/s", "rad/s"): 1.0, ("Hz", "Hz"): 1.0, ("Hz", "rpm"): 60.0, ("s", "s"): 1.0, ("s", "ms"): 1e3,
           ("mm", "um"): 1e3, ("mm", "mm"): 1.0}
# a unit as a key's suffix ("amplitude_mm", "panel_accel_m_s2"); "-" adds none
KEY_SUFFIX = {"m": "m", "mm": "mm", "rad": "rad", "m/s2": "m_s2", "g": "g", "N": "N", "kN": "kN", "N·m": "N_m",
              "Hz": "hz", "rad/s": "rad_s", "rpm": "rpm", "s": "s", "-": ""}
STATS = ("amplitude", "offset", "max", "min")  # core.steady.DofStats, per DOF

# The display toggles of the dashboard, the report, the figures and the library's plot(units=...)
UNIT_CHOICES = {"len": ("mm", "um"), "freq": ("Hz", "rpm"), "amp": ("0pk", "pp"), "time": ("s", "ms")}
DEFAULT_UNITS = {k: v[0] for k, v in UNIT_CHOICES.items()}
PAGE_TOGGLES = ("len", "freq", "amp")  # the toggles a dashboard view (and a share link, a report) carries
UNIT_LABELS = {"mm": "mm", "um": "µm", "Hz": "Hz", "rpm": "rpm", "0pk": "0-peak", "pp": "peak-to-peak",
               "s": "s", "ms": "ms"}
UNIT_SHORT = {"0pk": "0-pk", "pp": "p-p"}
AMPLITUDE_FACTOR = {"0pk": 1.0, "pp": 2.0}  # a 0-peak amplitude in either convention
DISPLAY_DECIMALS = {"mm": 3, "um": 1, "Hz": 3, "rpm": 1}  # decimals of a length or a frequency shown in a table


def factor(from_unit: str, to_unit: str) -> float:
    """The factor from one unit to another (a pair the table does not hold is a KeyError, not a guess)."""
    return FACTORS[(from_unit, to_unit)]


def api_unit(si_unit: str) -> str:
    return API_UNIT[si_unit]


def key(stem: str, unit: str) -> str:
    """'amplitude' + 'mm' -> 'amplitude_mm'; a dimensionless quantity keeps its stem."""
    suffix = KEY_SUFFIX[unit]
    return f"{stem}_{suffix}" if suffix else stem


def dof_unit(dof: str, si: bool = False) -> str:
    """A DOF's displacement unit: m or rad (SI), mm or rad (API)."""
    return DOF_SI_UNIT[dof] if si else API_UNIT[DOF_SI_UNIT[dof]]


def dof_factor(dof: str, si: bool = False) -> float:
    return 1.0 if si else factor(DOF_SI_UNIT[dof], dof_unit(dof))


def series_key(dof: str, si: bool = False) -> str:
    """'x1_mm' / 'phi_rad' (API), 'x1_m' / 'phi_rad' (SI)."""
    return key(dof, dof_unit(dof, si))


def dof_series(q: Any, si: bool = False) -> dict[str, list[float]]:
    """{x1_mm: [...], ..., phi_rad: [...]} (or SI keys and values) from q (5, n) in SI."""
    return {series_key(dof, si): (q[i] * dof_factor(dof, si)).tolist() for i, dof in enumerate(DOFS)}


def dof_stats(stats: dict[str, Any], si: bool = False) -> dict[str, dict[str, float]]:
    """{x1: {amplitude_mm, offset_mm, max_mm, min_mm}, ..., phi: {amplitude_rad, ...}} (or SI) from DofStats."""
    out = {}
    for dof in DOFS:
        unit, f = dof_unit(dof, si), dof_factor(dof, si)
        out[dof] = {key(k, unit): v * f for k, v in stats[dof].to_dict().items()}
    return out


def dof_values(values: dict[str, float], si: bool = False) -> dict[str, float]:
    """{dof: value} of displacements in SI -> the same keys in the API's (or SI) units."""
    return {dof: v * dof_factor(dof, si) for dof, v in values.items()}


def _shown(from_unit: str, to_unit: str) -> list[Any]:
    return [factor(from_unit, to_unit), UNIT_LABELS.get(to_unit, to_unit)]


# a figure axis's quantity -> (the toggle it follows or None, the API unit its data comes in)
AXIS_QUANTITY = {"time": ("time", "s"), "frequency": ("freq", "Hz"), "force": (None, "N"), "moment": (None, "N·m")}
FIXED_SHOWN = {"N": "kN", "N·m": "kN·m"}  # figures show forces in kN


def axis_units(quantity: str, dof: str | None = None) -> tuple[str | None, Any]:
    """How a figure axis shows its data (the API's units): (toggle, {choice: [factor, label]}) for an axis
    that follows one of the page's toggles, (None, [factor, label]) for a fixed one, (None, None) for an
    axis that names its own unit. A DOF's axis follows the length toggle unless its unit is not a length (φ)."""
    if quantity in AXIS_QUANTITY:
        toggle, unit = AXIS_QUANTITY[quantity]
    elif dof in DOFS:
        unit = dof_unit(dof)
        toggle = "len" if unit == dof_unit("x1") else None
    else:
        return None, None
    if toggle:
        return toggle, {choice: _shown(unit, choice) for choice in UNIT_CHOICES[toggle]}
    return None, _shown(unit, FIXED_SHOWN.get(unit, unit))


@dataclass(frozen=True)
class Quantity:
    """One design-check indicator: where the core holds it, its SI unit, where each view puts it.

    `api` and `si` are key paths whose last element is a stem: the view adds its unit's suffix
    (`("relative_stroke", "x2_pp")` -> `relative_stroke.x2_pp_mm`)."""

    attr: str  # core.checks.Indicators attribute
    si_unit: str  # "bool" for a pass flag (no conversion)
    api: tuple[str, ...]
    si: tuple[str, ...]
    api_unit: str | None = None  # None: API_UNIT[si_unit]

    @property
    def shown_unit(self) -> str:
        if self.si_unit == "bool":
            return "bool"
        return self.api_unit or API_UNIT[self.si_unit]

    def api_path(self) -> tuple[str, ...]:
        return self.api[:-1] + (self.api[-1] if self.si_unit == "bool" else key(self.api[-1], self.shown_unit),)

    def si_path(self) -> tuple[str, ...]:
        return self.si[:-1] + (self.si[-1] if self.si_unit == "bool" else key(self.si[-1], self.si_unit),)

    def api_value(self, si_value: Any) -> Any:
        return si_value if self.si_unit == "bool" else si_value * factor(self.si_unit, self.shown_unit)


_I = ("indicators",)
INDICATORS = (
    Quantity("machine_index", "-", ("machine_index", "K"), _I + ("machine_index",)),
    Quantity("excitation_line_amplitude", "m", ("machine_index", "amplitude"), _I + ("excitation_line_amplitude",)),
    Quantity("panel_accel_m_s2", "m/s2", ("machine_index", "panel_accel"), _I + ("panel_accel",)),
    Quantity("stroke_x2_pp", "m", ("relative_stroke", "x2_pp"), _I + ("stroke_x2_pp",)),
    Quantity("stroke_y2_pp", "m", ("relative_stroke", "y2_pp"), _I + ("stroke_y2_pp",)),
    Quantity("shear_strain", "-", ("spring_strain", "shear"), _I + ("shear_strain",)),
    Quantity("compression_strain", "-", ("spring_strain", "compression"), _I + ("compression_strain",)),
    Quantity("shear_strain_ok", "bool", ("spring_strain", "shear_ok"), _I + ("shear_strain_ok",)),
    Quantity("compression_strain_ok", "bool", ("spring_strain", "compression_ok"), _I + ("compression_strain_ok",)),
    Quantity("isolation_ratio", "-", ("transmitted_force", "isolation_ratio"), _I + ("isolation_ratio",)),
    Quantity("foundation_force", "N", ("transmitted_force", "foundation_force"), _I + ("foundation_force",)),
    Quantity("foundation_force_ratio", "-", ("transmitted_force", "foundation_force_ratio"),
             _I + ("foundation_force_ratio",)),
    Quantity("main_stroke_pp", "m", ("main_stroke",), _I + ("main_stroke_pp",)),
    Quantity("floating_accel_peak", "m/s2", ("floating_accel",), _I + ("floating_accel_peak",)),
)


def _put(out: dict[str, Any], path: tuple[str, ...], value: Any) -> None:
    for part in path[:-1]:
        out = out.setdefault(part, {})
    out[path[-1]] = value


def indicator_views(indicators: Any, quantities: Iterable[Quantity] = INDICATORS) -> tuple[dict, dict]:
    """(API view, SI view) of core.checks.Indicators: nested dicts at each quantity's paths."""
    api: dict[str, Any] = {}
    si: dict[str, Any] = {}
    for q in quantities:
        value = getattr(indicators, q.attr)
        _put(api, q.api_path(), q.api_value(value))
        _put(si, q.si_path(), value)
    return api, si


def transmitted_sides(indicators: Any) -> list[dict[str, Any]]:
    """The force on the foundation per side, in N (both views)."""
    return [{"side": t.side, "horizontal_amplitude_N": t.horizontal_amplitude, "horizontal_mean_N": t.horizontal_mean,
             "vertical_amplitude_N": t.vertical_amplitude, "vertical_mean_N": t.vertical_mean, "isolation_ratio": r}
            for t, r in zip(indicators.transmitted, indicators.side_isolation_ratio)]


def schema_doc() -> dict[str, Any]:
    """GET /api/schema `presentation`: the display toggles and the conversions the dashboard applies."""
    return {"unit_choices": {k: list(v) for k, v in UNIT_CHOICES.items()}, "default_units": dict(DEFAULT_UNITS),
            "page_toggles": list(PAGE_TOGGLES), "unit_labels": dict(UNIT_LABELS), "unit_short": dict(UNIT_SHORT),
            "amplitude_factor": dict(AMPLITUDE_FACTOR),
            "api_units": dict(API_UNIT), "length_unit": API_UNIT["m"],
            "factors": [{"from": a, "to": b, "factor": f} for (a, b), f in FACTORS.items()],
            "key_suffix": dict(KEY_SUFFIX), "stats": list(STATS),
            "display_decimals": dict(DISPLAY_DECIMALS)}


def dofs_doc() -> list[dict[str, str]]:
    """GET /api/schema `dofs`: each degree of freedom, its symbol, label, SI and API unit."""
    return [{"name": d, "symbol": DOF_SYMBOL[d], "label": f"{d} {DOF_DESCRIPTION[d]}", "si_unit": DOF_SI_UNIT[d],
             "unit": dof_unit(d)} for d in DOFS]
