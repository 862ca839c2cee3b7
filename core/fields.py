"""What a designer reads about each scenario field: symbol, label, unit, group and help.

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
