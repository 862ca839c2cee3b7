"""Geometry and material motion of the 3D view, as pure numpy (no viser, no browser).

The viewer (`app.viewer.viewer`) turns the node specifications built here into viser
scene nodes and streams the per-frame state computed here. Everything below is
deterministic and unit-testable.

Axes
----
The model's absolute axes (MODEL.md s.1) are x horizontal towards the discharge
end and y vertical up. Screen axes: x_s = (cos γ, -sin γ) (working direction),
y_s = (sin γ, cos γ) (deck normal). The 3D world maps an absolute point (x, y)
at lateral position w (across the deck width) to world (X, Y, Z) = (x, w, y):
world Z is up (viser's default up direction), world Y runs across the deck.
The world origin is the centroid O2 of the screen body (the point about which φ
turns, MODEL.md s.3 / eq 34); the ground lies below it.

Deck
----
The deck is the arc of section 3: radius R = arc_radius_m, α ∈ [0, δ] the
local deck angle, α = 0 at the discharge end where the arc is tangent to the
horizontal. With the arc centre C above the deck,

    P(α) = C + R·(-sin α, -cos α),
    tangent towards the discharge end t(α) = (cos α, -sin α),
    normal n(α) = (sin α, cos α)  (pointing up, towards C).

The centroid sits at C + R1·(-sin σ1, -cos σ1) (eq 34's x_F, y_F use exactly
this placement), so C = R1·(sin σ1, cos σ1) in world coordinates. The paper
uses γ and the arc side by side without reconciling them (MODEL.md s.1): the
arc is drawn as section 3 places it, and γ only sets the screen axes in which
the response q is measured and applied.

Motion
------
q = [x1, y1, x2, y2, φ] (SI, screen axes; x2, y2 relative to the main frame).
With an exaggeration factor k, a rest point p of the main frame is drawn at
Rot(k·φ)·p + k·(x1·x_s + y1·y_s); a point of the floating frame at
Rot(k·φ)·p + k·((x1 + x2)·x_s + (y1 + y2)·y_s). φ is counter-clockwise
positive in the (x, y) plane, which is the sign for which the exciters' force
line, placed at distance l1 as below, gives the moment -P·l1 of eq 18.

Panels (Fig. 4, eq 23)
----------------------
Panel j spans from cross beam j to cross beam j + 1; even beams belong to the
main frame, odd beams to the floating frame, so every panel is flexed by the
relative motion x2, y2. A panel is inextensible with length l_j equal to its
largest chord over the steady period (it is taut at the widest opening). When
its ends come closer by s = l_j - c (c = current chord), it sags in a half sine
of depth h = (1/π)·√(4·l_j·s) away from the arc centre: eq 23's centre
deflection z = (1/π)·√(8·e·l·(1 + cos ωt)) with the shortening 2e(1 + cos ωt)
of its harmonic end motion replaced by the actual shortening of the drawn
chord (so y2, φ and the transient all act on it too).

Material (section 3.1-3.2, eq 28)
---------------------------------
A particle is an arc element α launched at formula time τ (MODEL.md s.0
item 4: the formulas run at τ = t + ψ/ω, so it leaves the deck at t = τ - ψ/ω)
with v0, θ from `core.impact.launch`. It flies only where α + θ ∈ (0, π)
(t2 > 0), on the parabola P(α) + v0·(cos θ, sin θ)·s - (0, g·s²/2), until
s = t2 = `core.impact.flight_time(α, v0, θ)` where the parabola meets the
tangent line of its launch point (eq 28's reading). Because the tangent lies
below a concave arc, landing points are slightly below the drawn deck; that is
eq 28 as MODEL.md reads it, not a drawing error. The launch repeats every
period; a particle slot relaunches on the first period boundary after it has
landed (cycle = T·ceil(t2/T)) and rests on its landing point in between.
Particles fly from the deck at rest (the impact model's geometry), not from the
exaggerated frame.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from flipflow.core.si import Machine

from .scene_parts import (ARC_SAMPLES, PANEL_SEGMENTS, Dimensions, MachineGeometry, MachineStructure, polyline_segments,  # noqa: F401  (re-exported: the public names of the 3D view)
                          to_world)

# --- colours (RGB 0-255) ---------------------------------------------------
MAIN_COLOR = (60, 90, 140)
FLOATING_COLOR = (235, 150, 30)
PANEL_COLOR = (200, 55, 45)
PANEL_EDGE_COLOR = (120, 20, 15)
ISOLATION_COLOR = (40, 120, 60)
RUBBER_COLOR = (25, 25, 25)
EXCITER_COLOR = (110, 110, 120)
UNBALANCE_COLOR = (220, 30, 30)
GROUND_COLOR = (120, 120, 120)
PARTICLE_COLOR = (120, 80, 30)
TRAJECTORY_COLOR = (150, 120, 70)

SPRING_SEGMENTS_PER_COIL = 10
TRAJECTORY_SEGMENTS = 20
PANEL_LENGTH_SAMPLES = 256
AUTO_EXCURSION = 0.06  # auto exaggeration: largest drawn excursion / arc length  # samples of the steady period used for the panel lengths


# --- small geometry helpers ---------------------------------------------------

def rot2(angle: float) -> np.ndarray:
    """Counter-clockwise rotation in the absolute (x, y) plane."""
    c, s = math.cos(angle), math.sin(angle)
    return np.array([[c, -s], [s, c]])


def wxyz_about_lateral(angle: float) -> np.ndarray:
    """Quaternion (w, x, y, z) of a counter-clockwise rotation by `angle` in the (x, up)
    plane, i.e. a rotation about world -Y (world = (x, lateral, up))."""
    return np.array([math.cos(-angle / 2), 0.0, math.sin(-angle / 2), 0.0])



def polylines_segments(points: np.ndarray) -> np.ndarray:
    """(..., n, 3) polylines -> (prod(...) · (n - 1), 2, 3) segments, polyline after polyline
    (what concatenating polyline_segments of each polyline gives)."""
    return np.stack([points[..., :-1, :], points[..., 1:, :]], axis=-2).reshape(-1, 2, 3)


def _frozen(a: np.ndarray) -> np.ndarray:
    """A read-only float array (static geometry shared by every frame and every page)."""
    a = np.array(a, dtype=float)
    a.flags.writeable = False
    return a


def nice_number(x: float) -> float:
    """The largest of 1, 2, 5 × 10^n not above x (x > 0)."""
    e = math.floor(math.log10(x))
    for m in (5.0, 2.0, 1.0):
        if m * 10 ** e <= x:
            return m * 10 ** e
    return 10 ** e


# --- node specifications ------------------------------------------------------

@dataclass
class NodeSpec:
    """One scene node: `kind` is frame, segments, mesh, points, icosphere, grid or label;
    `props` holds the arguments of the matching viser add_* call (world units, m)."""

    name: str
    kind: str
    props: dict[str, Any] = field(default_factory=dict)
    dynamic: bool = False  # updated every frame


@dataclass(frozen=True)
class FrameState:
    """Everything that moves, at one instant."""

    poses: dict[str, tuple[np.ndarray, np.ndarray]]  # name -> (position, wxyz)
    points: dict[str, np.ndarray]  # segments nodes -> (N, 2, 3); mesh -> vertices (V, 3)


def machine_node_specs(layout: "MachineLayout") -> list[NodeSpec]:
    """Every node of the machine (not the material), in creation order."""
    d = layout.dims
    t = d.line_thickness
    lo, hi = layout.bounds()
    span = float(max(hi[0] - lo[0], hi[1] - lo[1]))
    specs = [
        NodeSpec("/ground", "grid", {"width": 1.6 * span, "height": 1.2 * span, "plane": "xy",
                                      "cell_size": nice_number(span / 20), "section_size": nice_number(span / 4),
                                      "position": (0.5 * (lo[0] + hi[0]), 0.0, layout.ground_z)}),
        NodeSpec("/ground/pedestals", "segments", {"points": layout.ground_pedestals(), "colors": GROUND_COLOR,
                                                   "thickness": 2 * t}),
        NodeSpec("/main", "frame", {"show_axes": False}, dynamic=True),
        NodeSpec("/main/structure", "segments", {"points": layout.main_structure(), "colors": MAIN_COLOR,
                                                 "thickness": t}),
        NodeSpec("/floating", "frame", {"show_axes": False}, dynamic=True),
        NodeSpec("/floating/structure", "segments", {"points": layout.floating_structure(),
                                                     "colors": FLOATING_COLOR, "thickness": 1.2 * t}),
    ]
    for i, w in enumerate(layout.rotor_lateral):
        base = f"/main/exciter_{i}"
        pos = to_world(layout.exciter_center, float(w))
        specs += [
            NodeSpec(base, "frame", {"show_axes": False, "position": tuple(pos)}),
            NodeSpec(f"{base}/housing", "segments", {"points": layout.housing_segments(), "colors": EXCITER_COLOR,
                                                     "thickness": 1.5 * t}),
            NodeSpec(f"{base}/rotor", "frame", {"show_axes": False}, dynamic=True),
            NodeSpec(f"{base}/rotor/arm", "segments",
                     {"points": np.array([[[0.0, 0.0, 0.0], [d.rotor_radius, 0.0, 0.0]]]),
                      "colors": EXCITER_COLOR, "thickness": 2 * t}),
            NodeSpec(f"{base}/rotor/mass", "icosphere", {"radius": 0.3 * d.rotor_radius, "color": UNBALANCE_COLOR,
                                                         "position": (d.rotor_radius, 0.0, 0.0)}),
        ]
    zero = np.zeros(5)
    st = layout.frame(zero, 1.0, 0.0, layout.panel_lengths(np.zeros((5, 1)), 1.0))
    specs += [
        NodeSpec("/springs/isolation", "segments", {"points": st.points["/springs/isolation"],
                                                    "colors": ISOLATION_COLOR, "thickness": 0.8 * t}, True),
        NodeSpec("/springs/rubber", "segments", {"points": st.points["/springs/rubber"], "colors": RUBBER_COLOR,
                                                 "thickness": 1.5 * t}, True),
        NodeSpec("/deck/panels", "mesh", {"vertices": st.points["/deck/panels"], "faces": layout.panel_faces(),
                                          "color": PANEL_COLOR, "side": "double"}, True),
        NodeSpec("/deck/panel_edges", "segments", {"points": st.points["/deck/panel_edges"],
                                                   "colors": PANEL_EDGE_COLOR, "thickness": 0.8 * t}, True),
        NodeSpec("/labels/feed", "label", {"text": "feed end",
                                           "position": tuple(to_world(layout.side_top()[-1], -layout.main_w))}),
        NodeSpec("/labels/discharge", "label", {"text": "discharge end",
                                                "position": tuple(to_world(layout.side_top()[0], -layout.main_w))}),
    ]
    return specs


class MachineLayout(MachineStructure):
    """The rest geometry of one machine (`MachineGeometry`, `MachineStructure`) and its motion
    for a given q."""

    def __init__(self, m: Machine):
        super().__init__(m)
        self._precompute_motion()

    def _precompute_motion(self) -> None:
        """The rest geometry every frame starts from (fixed for the layout): frames then only
        apply the displacement."""
        d = self.dims
        self._beam_rest = _frozen(self.deck_point(self.beam_alpha))  # beam top points (n_beams, 2)
        self._panel_xi = _frozen(np.linspace(0.0, 1.0, PANEL_SEGMENTS + 1))
        self._panel_sine = _frozen(np.sin(np.pi * self._panel_xi))
        fl, ml = self.rubber_points_rest()
        self._rubber_rest = (_frozen(fl), _frozen(ml))
        self._rubber_lateral = _frozen(self.rubber_lateral()[:, None])
        # isolation springs, in drawing order (x = -l2, +l2; each at both lateral positions)
        n = d.spring_coils * SPRING_SEGMENTS_PER_COIL
        s = np.linspace(0.0, 1.0, n + 1)
        ang = 2 * np.pi * d.spring_coils * s
        cos, sin = np.cos(ang), np.sin(ang)
        cos[0] = cos[-1] = sin[0] = sin[-1] = 0.0  # the coil's ends sit on its axis
        self._coil_s, self._coil_cos, self._coil_sin = _frozen(s), _frozen(cos), _frozen(sin)
        xs = np.repeat(self.spring_x, self.spring_lateral.shape[0])
        ws = np.tile(self.spring_lateral, self.spring_x.shape[0])
        self._iso_lateral = _frozen(ws)
        self._iso_top_rest = _frozen(np.stack([xs, np.full_like(xs, self.bracket_z)], axis=1))  # (4, 2)
        self._iso_bottom = _frozen(to_world(np.stack([xs, np.full_like(xs, self.ground_z)], axis=1), ws))  # (4, 3)

    def node_specs(self) -> list[NodeSpec]:
        """Every node of the machine (not the material), in creation order."""
        return machine_node_specs(self)

    # motion -----------------------------------------------------------------
    def body_transforms(self, q: np.ndarray, k: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(Rot(kφ), main translation, floating translation) in absolute 2D for one q (5,)."""
        x1, y1, x2, y2, phi = (float(v) for v in q)
        R = rot2(k * phi)
        dm = k * (x1 * self.ex + y1 * self.ey)
        df = k * ((x1 + x2) * self.ex + (y1 + y2) * self.ey)
        return R, dm, df

    def panel_ends(self, q: np.ndarray, k: float) -> tuple[np.ndarray, np.ndarray]:
        """Moved beam top points, (n_beams, 2), and the arc centre moved with the main frame."""
        R, dm, df = self.body_transforms(q, k)
        p = self._beam_rest @ R.T
        p = p + np.where(self.beam_on_floating[:, None], df, dm)
        return p, R @ self.center + dm

    def panel_lengths(self, q_period: np.ndarray, k: float) -> np.ndarray:
        """Panel length l_j: the largest chord over the given states q (5, n)."""
        best = None
        for i in range(q_period.shape[1]):
            p, _ = self.panel_ends(q_period[:, i], k)
            c = np.linalg.norm(p[1:] - p[:-1], axis=1)
            best = c if best is None else np.maximum(best, c)
        return best

    def panel_shape(self, q: np.ndarray, k: float, lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points along every panel (n_panels, PANEL_SEGMENTS + 1, 2) and the sag depth h (n_panels,)."""
        p, c_moved = self.panel_ends(q, k)
        a, b = p[:-1], p[1:]
        chord = b - a
        c = np.linalg.norm(chord, axis=1)
        u = chord / c[:, None]
        nrm = np.stack([-u[:, 1], u[:, 0]], axis=1)
        mid = 0.5 * (a + b)
        away = np.sign(np.einsum("ij,ij->i", nrm, mid - c_moved))  # away from the arc centre
        nrm = nrm * np.where(away == 0, 1.0, away)[:, None]
        s = np.maximum(lengths - c, 0.0)
        h = np.sqrt(4.0 * lengths * s) / np.pi  # eq 23 with the actual shortening s
        xi = self._panel_xi
        pts = a[:, None, :] + xi[None, :, None] * chord[:, None, :] \
            + (h[:, None] * self._panel_sine[None, :])[:, :, None] * nrm[:, None, :]
        return pts, h

    def isolation_points(self, R: np.ndarray, dm: np.ndarray) -> np.ndarray:
        """Coil springs from the ground to the main frame's brackets, (4 · coils · segments, 2, 3):
        a helix about each spring's current axis, its ends on the axis."""
        top = to_world(self._iso_top_rest @ R.T + dm, self._iso_lateral)  # (4, 3)
        bot = self._iso_bottom
        axis = top - bot  # in the x-z plane: top and bottom share their lateral position
        ua = axis / np.maximum(np.linalg.norm(axis, axis=1), 1e-12)[:, None]
        u = np.array([0.0, 1.0, 0.0])
        v = np.cross(ua, u)
        radial = self.dims.spring_radius * (self._coil_cos[None, :, None] * u
                                            + self._coil_sin[None, :, None] * v[:, None, :])
        pts = bot[:, None, :] + self._coil_s[None, :, None] * axis[:, None, :] + radial  # (4, n + 1, 3)
        return polylines_segments(pts)

    # the five edges of a rubber block's side, as corner indices into (F0, F1, M0, M1)
    _RUBBER_EDGES = np.array([[0, 1], [2, 3], [0, 2], [1, 3], [0, 3]])

    def rubber_points(self, R: np.ndarray, dm: np.ndarray, df: np.ndarray) -> np.ndarray:
        fl, ml = self._rubber_rest
        fl = fl @ R.T + df
        ml = ml @ R.T + dm
        lat = self._rubber_lateral
        corners = np.concatenate([to_world(fl, lat), to_world(ml, lat)], axis=1)  # (n, F0 F1 M0 M1, 3)
        return corners[:, self._RUBBER_EDGES].reshape(-1, 2, 3)

    def rotor_angles(self, omega: float, t: float) -> np.ndarray:
        """Counter-clockwise angles (in the main frame) of the two unbalance arms.

        Rotor 0 turns forwards, rotor 1 backwards; at angle ±(ωt - π/2) from the force
        direction e their centrifugal forces sum to m0e·ω²·sin ωt along e (eq 18)."""
        base = math.atan2(self.e_dir[1], self.e_dir[0])
        a = omega * t - 0.5 * math.pi
        return np.array([base + a, base - a])

    def frame(self, q: np.ndarray, k: float, t: float, lengths: np.ndarray,
              omega: float | None = None) -> FrameState:
        """The machine's moving parts for one state q (5,) at time t."""
        R, dm, df = self.body_transforms(q, k)
        wq = wxyz_about_lateral(k * float(q[4]))
        poses = {"/main": (to_world(dm, 0.0), wq), "/floating": (to_world(df, 0.0), wq)}
        omega = self.m.omega if omega is None else omega
        for i, ang in enumerate(self.rotor_angles(omega, t)):
            poses[f"/main/exciter_{i}/rotor"] = (np.zeros(3), wxyz_about_lateral(float(ang)))
        pts, _ = self.panel_shape(q, k, lengths)
        left, right = to_world(pts, -self.half_w), to_world(pts, self.half_w)
        verts = np.stack([left, right], axis=2).reshape(-1, 3)
        edges = polylines_segments(np.stack([left, right]))  # left panels, then right, each along its points
        return FrameState(poses, {
            "/springs/isolation": self.isolation_points(R, dm),
            "/springs/rubber": self.rubber_points(R, dm, df),
            "/deck/panels": verts,
            "/deck/panel_edges": edges,
        })

    def max_excursion(self, q_period: np.ndarray) -> float:
        """Largest real displacement of any frame point over the states q (5, n) [m]."""
        lo, hi = self.bounds()
        r = float(np.max(np.abs(np.array([lo[0], hi[0], lo[2], hi[2]]))))
        x1, y1, x2, y2, phi = q_period
        main = np.hypot(x1, y1) + r * np.abs(phi)
        flt = np.hypot(x1 + x2, y1 + y2) + r * np.abs(phi)
        return float(max(main.max(), flt.max(), np.hypot(x2, y2).max(), 1e-12))

    def auto_exaggeration(self, q_period: np.ndarray) -> float:
        """A factor that makes the largest frame excursion (rotation included) about 6 % of
        the arc length (rounded down to 1, 2, 5 × 10^n, within [1, 1000])."""
        k = AUTO_EXCURSION * self.dims.arc_length / self.max_excursion(q_period)
        return float(min(1000.0, max(1.0, nice_number(k))))
