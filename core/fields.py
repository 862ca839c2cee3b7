"""What a designer reads about each scenario field: symbol, label, unit, group and help; its design
range (what a slider spans) and its plausible range (with the reason).

The valid ranges live on `core.scenario.Scenario` (MODEL.md section 7); this table holds the words.
Together they are the one description of the parameter set that the API's schema serves to the
dashboard and that the command line validates against.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class FieldInfo:
    """Display facts of one scenario field (the unit is the one in its name)."""

    symbol: str
    label: str
    unit: str
    group: str
    help: str


GROUPS = (
    ("operation", "Operation"),
    ("main", "Main frame & isolation springs"),
    ("floating", "Floating frame, shear springs & panels"),
    ("material", "Material & impact"),
    ("deck", "Deck geometry"),
    ("options", "Model options"),
)

FIELDS: dict[str, FieldInfo] = {
    "speed_rpm": FieldInfo("n", "operating speed", "rpm", "operation",
                           "Speed of the two counter-rotating exciters. The excitation force grows with its square "
                           "(P = m0·e·ω²)."),
    "m1_kg": FieldInfo("m1", "main frame mass", "kg", "main",
                       "Mass of the main frame with the exciters, on the isolation springs (Table 1)."),
    "J1_kg_m2": FieldInfo("J1", "rotational inertia", "kg·m²", "main",
                          "Rotational inertia of the screen body about its centroid, for the rocking φ. The paper "
                          "does not give it."),
    "m0e_kg_m": FieldInfo("m0·e", "rotor unbalance", "kg·m", "main",
                          "Total unbalance of both exciter rotors (mass times eccentricity)."),
    "l1_m": FieldInfo("l1", "exciter offset", "m", "main",
                      "Distance of the excitation line from the centroid; the excitation force's moment is −P·l1."),
    "l2_m": FieldInfo("l2", "spring half-span", "m", "main",
                      "Horizontal distance from the centroid to each group of isolation springs."),
    "k1x_N_per_m": FieldInfo("k1x", "isolation springs, x", "N/m", "main",
                             "Total stiffness of the isolation springs along the deck (screen x axis)."),
    "k1y_N_per_m": FieldInfo("k1y", "isolation springs, y", "N/m", "main",
                             "Total stiffness of the isolation springs normal to the deck (screen y axis)."),
    "c1x_N_s_per_m": FieldInfo("c1x", "isolation damping, x", "N·s/m", "main",
                               "Viscous damping of the isolation springs along the deck."),
    "c1y_N_s_per_m": FieldInfo("c1y", "isolation damping, y", "N·s/m", "main",
                               "Viscous damping of the isolation springs normal to the deck."),
    "m2_kg": FieldInfo("m2", "floating frame mass", "kg", "floating",
                       "Mass of the floating frame; the participating material mass η·m is added to it by default."),
    "k2x_N_per_m": FieldInfo("k2x", "rubber springs, shear", "N/m", "floating",
                             "Total shear stiffness of the rubber springs between the frames (eqs 1–9 give it from "
                             "the block size and the rubber)."),
    "k2y_N_per_m": FieldInfo("k2y", "rubber springs, compression", "N/m", "floating",
                             "Total compression stiffness of the rubber springs normal to the deck."),
    "k3x_N_per_m": FieldInfo("k3x", "screen panels, flexural", "N/m", "floating",
                             "Equivalent stiffness of the polyurethane panels flexed between the frames."),
    "c2x_N_s_per_m": FieldInfo("c2x", "rubber damping, x", "N·s/m", "floating",
                               "Viscous damping of the rubber springs along the deck."),
    "c2y_N_s_per_m": FieldInfo("c2y", "rubber damping, y", "N·s/m", "floating",
                               "Viscous damping of the rubber springs normal to the deck."),
    "c3x_N_s_per_m": FieldInfo("c3x", "panel damping", "N·s/m", "floating",
                               "Viscous damping of the screen panels along the deck."),
    "material_mass_kg": FieldInfo("m", "material mass", "kg", "material",
                                  "Mass of material on the deck. Its participating part η·m moves with the floating "
                                  "frame and is thrown by the panels."),
    "binding_coefficient": FieldInfo("η", "binding coefficient", "-", "material",
                                     "Share of the material that moves with the deck and impacts it (0 to 1)."),
    "panel_accel_g": FieldInfo("T/g", "panel acceleration", "g", "material",
                               "Amplitude of the panels' push on the material at the operating speed (eq 24), "
                               "in g. Moving the same machine to another speed scales it with the speed squared."),
    "panel_work_time_s": FieldInfo("t1", "panel working time", "s", "material",
                                   "Duration of one push of a panel at the operating speed (eq 25); it scales "
                                   "inversely with the speed."),
    "impact_duration_s": FieldInfo("Δt", "impact duration", "s", "material",
                                   "Duration of one landing of the material on the deck (eqs 35–38); the impact "
                                   "force is the momentum change divided by it."),
    "gamma_deg": FieldInfo("γ", "installation angle", "deg", "deck",
                           "Inclination of the deck; it descends towards the discharge end."),
    "beta_deg": FieldInfo("β", "excitation angle", "deg", "deck",
                          "Direction of the excitation force, measured from the screen x axis."),
    "arc_angle_deg": FieldInfo("δ", "arc angle", "deg", "deck",
                               "Angle spanned by the arc-shaped deck of the floating frame."),
    "arc_radius_m": FieldInfo("R", "arc radius", "m", "deck",
                              "Radius of the deck's arc."),
    "centroid_radius_m": FieldInfo("R1", "centroid radius", "m", "deck",
                                   "Distance from the arc's centre to the screen's centroid (moment arms of eq 34)."),
    "centroid_angle_deg": FieldInfo("σ1", "centroid angle", "deg", "deck",
                                    "Angle of the centroid from the discharge end, inside the arc angle."),
}

OPTIONS: dict[str, FieldInfo] = {
    "excitation": FieldInfo("", "excitation", "", "operation",
                            "unbalance: P = m0·e·ω² at every speed; constant_force: P fixed at its value at the "
                            "operating speed."),
    "mass_placement": FieldInfo("", "mass placement", "", "options",
                                "Where the participating material mass η·m is added: the floating frame (default), "
                                "half to each frame, the main frame, or nowhere."),
    "impact_feedback": FieldInfo("", "impact feedback", "", "options",
                                 "none: the launch speed B and phase ψ come from the motion without impact; "
                                 "self_consistent: they are iterated with the impact until they agree."),
    "force_split": FieldInfo("", "force split (eq 41)", "", "options",
                             "paper: eq 41 as printed (half the impact force on each frame's rows); lagrange: the "
                             "full force on the main frame's rows (virtual work)."),
    "panel_scaling": FieldInfo("", "panel scaling with speed", "", "options",
                               "omega2: the panel acceleration grows with the speed squared and the working time "
                               "shrinks with it when the same machine runs at another speed; constant: both fixed."),
}


# ---------------------------------------------------------------------------------------- ranges
# Each numeric field has three ranges: the valid range (on `Scenario`; the solver refuses beyond it),
# the design range (what a slider spans around a preset's value) and the plausible range (beyond it
# the input is not an industrial flip-flow screen, and the dashboard warns).

DESIGN_FACTOR = 2.0  # a slider spans ÷2 … ×2 of the preset's value
DESIGN_DECADES = 10.0  # stiffness and damping: one decade each side
DESIGN_PLUS_MINUS = {"l1_m": 0.25}  # fields that may cross zero: ± this around the preset's value
DECADE_FIELDS = tuple(n for n in FIELDS if n.startswith(("k", "c")) and n.endswith(("_N_per_m", "_N_s_per_m")))


def design_span(name: str, value: float, valid: tuple[float, float]) -> tuple[float, float]:
    """A field's design range around `value`: ÷2 … ×2 (one decade for stiffness and damping, ± a
    step for l1), inside the valid range; the valid range when the value is zero."""
    lo_valid, hi_valid = valid
    if name in DESIGN_PLUS_MINUS:
        lo, hi = value - DESIGN_PLUS_MINUS[name], value + DESIGN_PLUS_MINUS[name]
    elif value <= 0:
        return lo_valid, hi_valid
    else:
        f = DESIGN_DECADES if name in DECADE_FIELDS else DESIGN_FACTOR
        lo, hi = value / f, value * f
    return max(lo, lo_valid), min(hi, hi_valid)


@dataclass(frozen=True)
class Plausible:
    """Where a value stops describing an industrial flip-flow screen, and why."""

    lo: float
    hi: float
    reason: str


_ISOLATION = "isolation springs put the rigid-body modes of a 5–50 t screen at about 1–5 Hz"
_RUBBER = "rubber shear springs between the frames of industrial flip-flow screens"
_DAMPING = "viscous damping of rubber and steel springs on screens this size"

PLAUSIBLE: dict[str, Plausible] = {
    "speed_rpm": Plausible(400, 1500, "exciters of flip-flow screens run at about 7–25 Hz"),
    "m1_kg": Plausible(1000, 100000, "main frames of industrial flip-flow screens weigh 1–100 t"),
    "m2_kg": Plausible(200, 30000, "floating frames weigh 0.2–30 t"),
    "J1_kg_m2": Plausible(100, 1e6, "rotational inertia of a 1–100 t screen body"),
    "m0e_kg_m": Plausible(1, 2000, "exciter unbalances of screens this size"),
    "l1_m": Plausible(-1, 1, "the excitation line passes within about 1 m of the centroid"),
    "l2_m": Plausible(0.3, 6, "isolation springs sit under the ends of a 1–12 m screen"),
    "k1x_N_per_m": Plausible(1e5, 1e8, _ISOLATION),
    "k1y_N_per_m": Plausible(1e5, 1e8, _ISOLATION),
    "k2x_N_per_m": Plausible(1e5, 1e8, _RUBBER + " (shear)"),
    "k2y_N_per_m": Plausible(1e6, 1e9, _RUBBER + " (compression)"),
    "k3x_N_per_m": Plausible(0, 1e8, "polyurethane panels flexed between the frames"),
    "c1x_N_s_per_m": Plausible(0, 1e6, _DAMPING),
    "c1y_N_s_per_m": Plausible(0, 1e6, _DAMPING),
    "c2x_N_s_per_m": Plausible(0, 1e6, _DAMPING),
    "c2y_N_s_per_m": Plausible(0, 1e6, _DAMPING),
    "c3x_N_s_per_m": Plausible(0, 1e6, _DAMPING),
    "material_mass_kg": Plausible(0, 30000, "a deck carries at most some tens of tonnes of material"),
    "binding_coefficient": Plausible(0.02, 0.6, "the paper's range of the share of material moving with the deck"),
    "panel_accel_g": Plausible(5, 80, "flip-flow panels accelerate the material with some 30–50 g (paper)"),
    "panel_work_time_s": Plausible(1e-4, 0.01, "one push of a panel lasts a small part of a 40–150 ms period"),
    "impact_duration_s": Plausible(2e-4, 0.02, "a landing of the material lasts milliseconds"),
    "gamma_deg": Plausible(0, 35, "screen decks are inclined by 0–35°"),
    "beta_deg": Plausible(20, 80, "the excitation acts at 20–80° to the deck"),
    "arc_angle_deg": Plausible(10, 80, "arc-shaped decks span 10–80°"),
    "arc_radius_m": Plausible(1, 20, "decks are 1–20 m long"),
    "centroid_radius_m": Plausible(1, 25, "the centroid lies near the deck's arc"),
    "centroid_angle_deg": Plausible(0, 85, "inside the arc angle"),
}
