"""The reproduction table: every figure the paper reports against flipflow's value, with a verdict.

Every entry of `paper_figures` (core/data/presets.json) gets the paper's value and flipflow's value
for each preset, in the paper's unit, the difference and a verdict. Each quantity string is mapped
to a computation by the explicit table `FIGURE_MAP` (regular expression -> function); a figure that
matches no pattern (or more than one) is an error.

Verdicts:
- "contradicts the model": `consistent_with_model` is false — the paper's own equations rule the
  figure out (reason from the figure's note, MODEL.md s.9).
- "not computable": qualitative figures (peak bands) or one the paper does not define precisely
  enough (the y2 'secondary peak').
- "reproduced": |flipflow - paper| <= the tolerance of the figure's unit (`TOLERANCES`).
- "not reproduced": consistent with the model, but the preset's inputs (fitted in
  paper-calibrated, assumed in paper-printed) miss it by more.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from decimal import Decimal
from typing import Any, Callable

from flipflow.core.scenario import default_preset_name
from flipflow.core.springs import shear_modulus_from_shore, tensile_modulus_from_shore
from flipflow.core.study import PAPER_STUDIES, StudyMember

from .preset_runs import SPRING_SHORE_HS, PresetRun, dof_scale, floating_peaks, springs_eg

VERDICTS = ("reproduced", "not reproduced", "contradicts the model", "not computable")

# --------------------------------------------------------------------------- tolerances

@dataclass(frozen=True)
class Tolerance:
    """|flipflow - paper| <= max(relative·|paper|, absolute); `printed` adds half a unit of the
    paper's last printed digit instead (for closed-form figures whose inputs are all given)."""

    relative: float
    absolute: float
    printed_digits: bool
    rule: str

    def of(self, paper_value: float, printed: str) -> float:
        if self.printed_digits:
            return half_unit_of_last_digit(printed)
        return max(self.relative * abs(paper_value), self.absolute)


TOLERANCES: dict[str, Tolerance] = {
    "mm": Tolerance(0.05, 0.05, False, "5 % of the paper's value, at least 0.05 mm"),
    "rad": Tolerance(0.05, 1e-4, False, "5 % of the paper's value, at least 1e-4 rad"),
    "%": Tolerance(0.05, 1.0, False, "5 % of the paper's value, at least 1 percentage point"),
    "-": Tolerance(0.05, 0.005, False, "5 % of the paper's value, at least 0.005"),
    "MPa": Tolerance(0.0, 0.0, True, "rounds to the paper's printed digits (closed form, eqs 1-2)"),
    "kN/m": Tolerance(0.0, 0.0, True, "rounds to the paper's printed digits (closed form, eqs 3-9)"),
    "Hz": Tolerance(0.0, 0.0, True, "qualitative bands: not compared"),
}
# Dimensionless figures that are closed-form (section 2): printed digits as for MPa and kN/m
CLOSED_FORM = Tolerance(0.0, 0.0, True, "rounds to the paper's printed digits (closed form, eqs 3-9)")
TOLERANCE_WHY = ("The section-4/5 figures come from the paper's Runge-Kutta runs of a model whose "
                 "excitation force, J1, k2y and impact geometry it does not give, read off curves: "
                 "a 5 % band. The section-2 spring figures (E, G, K_x, K_y and the K_y/K_x ratio) are "
                 "closed-form with every input given: they must round to the printed digits.")


def half_unit_of_last_digit(printed: str) -> float:
    """0.005 for '2.30', 0.5 for '331015', 5e-6 for '0.03386' (printed = repr of the paper's value)."""
    d = Decimal(printed)
    return 0.5 * 10.0 ** d.as_tuple().exponent


def printed_text(value: float) -> str:
    """The paper's value as the shipped data prints it (shortest repr)."""
    text = repr(float(value))
    return text[:-2] if text.endswith(".0") and "e" not in text else text



# --------------------------------------------------------------------------- the figure map

class NotComputable(str):
    """The reason a figure cannot be computed (a str subclass, returned instead of a number)."""


Compute = Callable[[PresetRun, re.Match], "float | NotComputable"]
DOF_RE = r"(x1|y1|x2|y2|phi)"


def _stat(case: str) -> Compute:
    """x1/.../phi amplitude, offset, maximum, minimum with or without impact (mm or rad)."""
    key = {"amplitude": "amplitude", "offset": "offset", "maximum": "max", "minimum": "min",
           "overall shift": "offset"}

    def compute(run: PresetRun, m: re.Match) -> float:
        dof, what = m.group(1), m.group(2)
        stats = run.solve.with_impact if case == "with" else run.solve.without_impact
        return getattr(stats[dof], key[what]) * dof_scale(dof)
    return compute


def _amplitude_change(run: PresetRun, m: re.Match) -> float:
    change = run.solve.amplitude_change[m.group(1)]
    return NotComputable("the DOF does not move without impact") if change is None else 100.0 * change


def _study_change(study: str, pick: Callable[[re.Match, list[StudyMember]], StudyMember]) -> Compute:
    def compute(run: PresetRun, m: re.Match) -> float:
        member = pick(m, run.studies[study])
        change = member.solve.amplitude_change[m.group(1)]
        return NotComputable("the DOF does not move without impact") if change is None else 100.0 * change
    return compute


def _by_value(m: re.Match, members: list[StudyMember]) -> StudyMember:
    value = float(m.group(2))
    hits = [s for s in members if math.isclose(s.value, value, rel_tol=1e-9)]
    if len(hits) != 1:
        raise LookupError(f"no study member with value {value}")
    return hits[0]


def _by_level(m: re.Match, members: list[StudyMember]) -> StudyMember:
    return members[("low", "middle", "high").index(m.group(2))]


def _not_computable(reason: str) -> Compute:
    return lambda run, m: NotComputable(reason)


PEAK_BAND_REASON = ("qualitative: the paper reports 'significant amplitude fluctuations' of the floating "
                    "frame within 5-10 Hz and 20-25 Hz without a criterion for a peak or a band edge")
SECONDARY_PEAK_REASON = ("not defined precisely enough to compute: the paper does not say what the "
                         "'cyclical peak caused by smaller shocks' is measured from (a local maximum of y2 "
                         "above the mean, below the maximum, or a Fourier component) nor over which period")


@dataclass(frozen=True)
class FigureMapping:
    pattern: str  # a regular expression that must match the whole quantity string
    compute: Compute
    tolerance: Tolerance | None = None  # None: the unit's tolerance


FIGURE_MAP: tuple[FigureMapping, ...] = (
    FigureMapping(r"rubber tensile modulus E \(eq 1, 50 HS\)",
                  lambda run, m: tensile_modulus_from_shore(SPRING_SHORE_HS) / 1e6),
    FigureMapping(r"rubber shear modulus G \(eq 2, 50 HS\)",
                  lambda run, m: shear_modulus_from_shore(SPRING_SHORE_HS) / 1e6),
    FigureMapping(r"shear stiffness of one shear spring K_x \(eqs 3-4\)", lambda run, m: springs_eg().kx_one / 1e3),
    FigureMapping(r"compression stiffness of one shear spring K_y \(eqs 5-9\)",
                  lambda run, m: springs_eg().ky_one / 1e3),
    FigureMapping(r"compression/shear stiffness ratio K_y/K_x", lambda run, m: springs_eg().ratio, CLOSED_FORM),
    FigureMapping(r"max\|F_x\| / P \(impact force, screen axes\)", lambda run, m: run.solve.impact.Fx_max_over_P),
    FigureMapping(r"max\|F_y\| / P \(impact force, screen axes\)", lambda run, m: run.solve.impact.Fy_max_over_P),
    FigureMapping(DOF_RE + r" (amplitude) without impact( \(implied: .*\))?", _stat("without")),
    FigureMapping(DOF_RE + r" (amplitude|offset|maximum|minimum) with impact", _stat("with")),
    FigureMapping(r"(phi) (overall shift) with impact", _stat("with")),
    FigureMapping(DOF_RE + r" amplitude change with impact", _amplitude_change),
    FigureMapping(DOF_RE + r" amplitude change with impact, material mass = (\d+(?:\.\d+)?) kg",
                  _study_change("material_mass", _by_value)),
    FigureMapping(DOF_RE + r" amplitude change with impact, binding coefficient = (\d+(?:\.\d+)?)",
                  _study_change("binding_coefficient", _by_value)),
    FigureMapping(DOF_RE + r" amplitude change with impact, (low|middle|high) material acceleration"
                  r" \(values not given by the paper\)", _study_change("material_acceleration", _by_level)),
    FigureMapping(r"y2 secondary \(cyclical\) peak with impact, fraction of amplitude",
                  _not_computable(SECONDARY_PEAK_REASON)),
    FigureMapping(r"floating-frame impact peak band [12], (lower|upper) edge", _not_computable(PEAK_BAND_REASON)),
)


class UnmappedFigure(LookupError):
    """A paper figure that no pattern of FIGURE_MAP (or more than one) matches."""


def mapping_for(quantity: str) -> tuple[FigureMapping, re.Match]:
    """The one mapping whose pattern matches the whole quantity string."""
    hits = [(fm, m) for fm in FIGURE_MAP if (m := re.fullmatch(fm.pattern, quantity))]
    if len(hits) != 1:
        raise UnmappedFigure(f"{quantity!r} matches {len(hits)} patterns of FIGURE_MAP (need exactly 1)")
    return hits[0]


def _study_member_value(quantity: str, run: PresetRun) -> tuple[str, float] | None:
    """(study, member value) of a section-5 figure, else None (used for the data consistency scan)."""
    _, m = mapping_for(quantity)
    if "material mass =" in quantity:
        return "material_mass", _by_value(m, run.studies["material_mass"]).value
    if "binding coefficient =" in quantity:
        return "binding_coefficient", _by_value(m, run.studies["binding_coefficient"]).value
    if "material acceleration" in quantity:
        return "material_acceleration", _by_level(m, run.studies["material_acceleration"]).value
    return None


# --------------------------------------------------------------------------- the table

def _strip_model_values(note: str) -> str:
    """The note without its 'model: ...' numbers (the report shows live values instead)."""
    parts = [p.strip() for p in re.split(r";\s*", note)]
    return "; ".join(p for p in parts if p and not re.match(r"model( \(|:)", p))


# Why a figure contradicts the model (MODEL.md s.7, s.9), added to the figure's own note
CONTRADICTION_REASONS: tuple[tuple[str, str], ...] = (
    (r"y1 (maximum|minimum|amplitude) with impact|y1 amplitude without impact.*",
     "MODEL.md s.9: y1 = 5.42 mm without impact with x1 = 2.30 mm at β = 64° needs a k2y that makes y2 "
     "18 to 80 times larger than the 0.50 mm printed; with y2 = 0.50 mm the model fixes y1's amplitude"),
    (r"x2 offset with impact",
     "MODEL.md s.9: offsets are K⁻¹ times the mean force, so x2_off/x1_off must equal k1x/(k2x + k3x) = 0.913"),
    (r"y2 offset with impact", "MODEL.md s.9: y2_off/y1_off = k1y/k2y forces k2y ≈ 2.5e8 N/m"),
    (r"phi overall shift with impact",
     "the paper's own φ maximum and minimum put the mean near -2.65e-3 rad, not -3.386e-2 rad"),
    (r".* amplitude change with impact, .*",
     "MODEL.md s.9: section 5 and section 4 give different changes for the same baseline case"),
    (r"(shear|compression) stiffness of one shear spring.*|compression/shear stiffness ratio.*",
     "MODEL.md s.7: the paper prints 296.68, 2529.2 and 8.525, which no reading of eqs 3-9 reproduces"),
)


def contradiction_reason(quantity: str, note: str) -> str:
    """The figure's note (without model numbers) and the MODEL.md reason that applies to it."""
    reason = _strip_model_values(note)
    for pattern, why in CONTRADICTION_REASONS:
        if re.fullmatch(pattern, quantity):
            if "MODEL.md" not in reason:
                reason = f"{reason}; {why}" if reason else why
            break
    return reason or "presets.json marks it inconsistent with the model's own equations (MODEL.md s.9)"


def _fmt(x: float) -> str:
    return f"{x:.4g}"


def _context(quantity: str, run: PresetRun) -> str:
    """For the peak-band rows: flipflow's own floating-frame peaks inside the band (context only)."""
    m = re.fullmatch(r"floating-frame impact peak band ([12]), .*", quantity)
    if not m:
        return ""
    lo, hi = {"1": (5.0, 10.0), "2": (20.0, 25.0)}[m.group(1)]
    peaks = floating_peaks(run)
    inside = {d: [f for f in v if lo <= f <= hi] for d, v in peaks.items()}
    text = "; ".join(f"{d} at {', '.join(f'{f:g}' for f in v)} Hz" for d, v in inside.items() if v)
    return (f". For context, flipflow's floating-frame curves with impact peak inside {lo:g}-{hi:g} Hz: "
            f"{text or 'nowhere'}")


def figure_row(fig: dict[str, Any], runs: dict[str, PresetRun]) -> dict[str, Any]:
    fm, m = mapping_for(fig["quantity"])
    unit = fig["unit"]
    tol_rule = fm.tolerance or TOLERANCES[unit]
    paper = float(fig["paper_value"])
    printed = printed_text(paper)
    row = {"quantity": fig["quantity"], "section": fig["section"], "unit": unit, "paper_value": paper,
           "consistent_with_model": bool(fig["consistent_with_model"]), "note": fig["note"],
           "pattern": fm.pattern, "tolerance_rule": tol_rule.rule, "results": {}}
    for name, run in runs.items():
        value = fm.compute(run, m)
        res: dict[str, Any] = {"value": None, "difference": None, "relative_difference": None,
                               "tolerance": None, "within_tolerance": None}
        if isinstance(value, NotComputable):
            computable = False
        else:
            computable = True
            value = float(value)
            if not math.isfinite(value):
                raise ValueError(f"{fig['quantity']}: flipflow's value is not finite")
            tol = tol_rule.of(paper, printed)
            diff = value - paper
            res.update(value=value, difference=diff, tolerance=tol,
                       relative_difference=diff / abs(paper) if paper != 0 else None,
                       within_tolerance=bool(abs(diff) <= tol * (1 + 1e-12)))
        if not fig["consistent_with_model"]:
            verdict = "contradicts the model"
            detail = contradiction_reason(fig["quantity"], fig["note"])
        elif not computable:
            verdict, detail = "not computable", str(value) + _context(fig["quantity"], run)
        elif res["within_tolerance"]:
            verdict = "reproduced"
            detail = f"within ±{_fmt(res['tolerance'])} {unit} ({tol_rule.rule})"
        else:
            verdict = "not reproduced"
            how = ("the calibrated inputs cannot be fitted to it" if name == "paper-calibrated"
                   else "with the preset's assumed inputs")
            rel = res["relative_difference"]
            shown_unit = "percentage points" if unit == "%" else unit
            rel_text = f" ({rel * 100:+.1f} % relative)" if rel is not None else ""
            detail = (f"{how}: off by {diff:+.4g} {shown_unit}{rel_text}; "
                      f"tolerance ±{_fmt(res['tolerance'])} {shown_unit}")
        res["verdict"], res["detail"] = verdict, detail
        row["results"][name] = res
    return row


def data_issues(table: list[dict[str, Any]], runs: dict[str, PresetRun]) -> list[str]:
    """Section-5 figures whose `consistent_with_model` flag disagrees with being the baseline case.

    MODEL.md s.9: section 5 repeats the section-4 baseline case (m = 6000 kg, η = 0.2, the preset's
    T) with different changes, so exactly the baseline member of each study contradicts section 4.
    """
    run = runs[default_preset_name()] if default_preset_name() in runs else next(iter(runs.values()))
    base = run.scenario
    issues = []
    for row in table:
        sv = _study_member_value(row["quantity"], run)
        if sv is None:
            continue
        study, value = sv
        field = PAPER_STUDIES[study][0]
        is_baseline = math.isclose(getattr(base, field), value, rel_tol=1e-9)
        if is_baseline == row["consistent_with_model"]:
            issues.append(
                f"{row['quantity']!r} ({row['paper_value']:g} %): {'is' if is_baseline else 'is not'} the "
                f"section-4 baseline case ({field} = {getattr(base, field):g}) but presets.json marks it "
                f"consistent_with_model = {str(row['consistent_with_model']).lower()}")
    return issues


def summary_counts(table: list[dict[str, Any]], preset: str) -> dict[str, int]:
    counts = {v: 0 for v in VERDICTS}
    for row in table:
        counts[row["results"][preset]["verdict"]] += 1
    return counts
