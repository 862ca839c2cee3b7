"""Rest geometry and static parts of the 3D machine, as pure numpy (see `app.viewer.scene`).

`MachineGeometry` derives the drawing dimensions and rest points from the scenario;
`MachineStructure` adds the static segments of the frames, pedestals, exciter housings and
the panel mesh faces. `app.viewer.scene.MachineLayout` builds on both with the motion."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from flipflow.core.si import Machine

ARC_SAMPLES = 48  # polyline resolution of the side plates and rails
PANEL_SEGMENTS = 12  # points along one panel: PANEL_SEGMENTS + 1


# --- geometry helpers ---------------------------------------------------------

def to_world(p2: np.ndarray, lateral: float | np.ndarray) -> np.ndarray:
    """Absolute (x, y) points (..., 2) at lateral position(s) w -> world (x, w, y)."""
    p2 = np.asarray(p2, dtype=float)
    w = np.broadcast_to(np.asarray(lateral, dtype=float), p2.shape[:-1])
    return np.stack([p2[..., 0], w, p2[..., 1]], axis=-1)


def polyline_segments(points: np.ndarray) -> np.ndarray:
    """(n, 3) polyline -> (n - 1, 2, 3) segments."""
    return np.stack([points[:-1], points[1:]], axis=1)


# --- dimensions -----------------------------------------------------------------

@dataclass(frozen=True)
class Dimensions:
    """Drawing dimensions the model does not give, derived from R, δ and l2.

    L = R·δ (the deck's arc length) is the characteristic length. Assumptions:

    - panels: an even count n = 2·round(L / (2·0.35 m)), clipped to [4, 40]
      (flip-flow panels are typically 0.3-0.4 m between cross beams), so both
      end beams belong to the main frame; panel length (arc) = L / n;
    - deck width W = 0.45·L;
    - side plates of the main frame: 0.08·L above the deck, down to 0.10·L below;
    - cross beams 0.03·L deep; floating-frame rails 0.015·L inside the main side
      plates (gap), main plates at ±(W/2 + 2·gap);
    - rubber shear springs: one block per floating beam end, 0.04·L long
      (shear, along x_s) and 0.025·L high (compression, along y_s);
    - isolation springs: four coil springs at x = ±l2 from the centroid
      (MODEL.md: "at ±l2 horizontally"), under both side plates, 0.12·L high,
      radius 0.02·L, 6 coils, standing on the ground;
    - exciters: two rotors of radius 0.05·L on a cross beam above the deck at
      lateral ±W/4, on the force line through the centroid offset by l1.
    """

    arc_length: float
    width: float
    n_panels: int
    panel_arc: float
    wall_height: float
    under_depth: float
    beam_depth: float
    gap: float
    rubber_length: float
    rubber_height: float
    spring_height: float
    spring_radius: float
    spring_coils: int
    rotor_radius: float
    exciter_clearance: float
    line_thickness: float

    @classmethod
    def of(cls, m: Machine) -> "Dimensions":
        L = m.R * m.delta
        n = int(min(40, max(4, 2 * round(L / 0.7))))
        return cls(
            arc_length=L, width=0.45 * L, n_panels=n, panel_arc=L / n,
            wall_height=0.08 * L, under_depth=0.10 * L, beam_depth=0.03 * L, gap=0.015 * L,
            rubber_length=0.04 * L, rubber_height=0.025 * L,
            spring_height=0.12 * L, spring_radius=0.02 * L, spring_coils=6,
            rotor_radius=0.05 * L, exciter_clearance=0.12 * L, line_thickness=0.004 * L,
        )


# --- rest geometry ------------------------------------------------------------

class MachineGeometry:
    """The rest geometry of one machine, derived from the scenario (absolute 2D, relative to
    the centroid; world points through to_world)."""

    def __init__(self, m: Machine):
        self.m = m
        self.dims = d = Dimensions.of(m)
        self.gamma, self.delta, self.R = m.gamma, m.delta, m.R
        self.ex = np.array([math.cos(m.gamma), -math.sin(m.gamma)])  # screen x (absolute)
        self.ey = np.array([math.sin(m.gamma), math.cos(m.gamma)])  # screen y (absolute)
        self.center = m.R1 * np.array([math.sin(m.sigma1), math.cos(m.sigma1)])  # arc centre C
        self.beam_alpha = np.linspace(0.0, m.delta, d.n_panels + 1)
        self.beam_on_floating = (np.arange(d.n_panels + 1) % 2) == 1
        self.half_w = d.width / 2
        self.main_w = self.half_w + 2 * d.gap  # lateral position of the main side plates
        self.float_w = self.half_w + d.gap  # lateral position of the floating rails / rubber
        # exciters: force direction e (absolute), the line of action at l1 from the centroid
        eang = -m.gamma + m.beta  # screen-axis angle β measured from x_s
        self.e_dir = np.array([math.cos(eang), math.sin(eang)])
        self.n_dir = np.array([-self.e_dir[1], self.e_dir[0]])  # e rotated +90°
        self.exciter_center = self._exciter_position()
        self.rotor_lateral = np.array([-d.width / 4, d.width / 4])
        # isolation springs: brackets at x = ±l2 under the lowest point of the side plates
        bottom = self.side_bottom()
        self.bracket_z = float(bottom[:, 1].min()) - 0.02 * d.arc_length
        self.spring_x = np.array([-m.l2, m.l2])
        self.ground_z = self.bracket_z - d.spring_height
        self.spring_lateral = np.array([-self.main_w, self.main_w])

    def _exciter_position(self) -> np.ndarray:
        """Centre of the exciter pair: on the force line (direction e, at l1 from the centroid,
        the side that gives -P·l1), at the first point going upwards along it that clears the
        top of the side plates by `exciter_clearance`."""
        d = self.dims
        base = self.m.l1 * self.n_dir
        up = self.e_dir if self.e_dir[1] >= 0 else -self.e_dir
        if up[1] < 0.05:  # force line (nearly) horizontal: keep it through the body
            return base
        top = self.side_top()
        order = np.argsort(top[:, 0])
        xs, zs = top[order, 0], top[order, 1]
        reach = 4.0 * (d.arc_length + abs(float(base[1])) + d.exciter_clearance) / up[1]
        s = np.linspace(0.0, reach, 4001)
        pts = base[None, :] + s[:, None] * up[None, :]
        clear = pts[:, 1] - np.interp(pts[:, 0], xs, zs)
        hit = np.nonzero(clear >= d.exciter_clearance)[0]
        return pts[hit[0]] if hit.size else pts[-1]

    # rest geometry (absolute 2D, relative to the centroid) ---------------------
    def deck_point(self, alpha: np.ndarray | float) -> np.ndarray:
        a = np.asarray(alpha, dtype=float)
        return self.center + self.R * np.stack([-np.sin(a), -np.cos(a)], axis=-1)

    @staticmethod
    def deck_tangent(alpha: np.ndarray | float) -> np.ndarray:
        """Unit tangent towards the discharge end, (cos α, -sin α)."""
        a = np.asarray(alpha, dtype=float)
        return np.stack([np.cos(a), -np.sin(a)], axis=-1)

    @staticmethod
    def deck_normal(alpha: np.ndarray | float) -> np.ndarray:
        """Unit normal of the deck, pointing up towards the arc centre, (sin α, cos α)."""
        a = np.asarray(alpha, dtype=float)
        return np.stack([np.sin(a), np.cos(a)], axis=-1)

    def side_bottom(self) -> np.ndarray:
        a = np.linspace(0, self.delta, ARC_SAMPLES)
        return self.deck_point(a) - self.dims.under_depth * self.deck_normal(a)

    def side_top(self) -> np.ndarray:
        a = np.linspace(0, self.delta, ARC_SAMPLES)
        return self.deck_point(a) + self.dims.wall_height * self.deck_normal(a)

    def rubber_points_rest(self) -> tuple[np.ndarray, np.ndarray]:
        """Rubber blocks at both ends of every floating beam: (floating edge, main edge),
        each (n_blocks, 2 ends, 2) in absolute 2D; lateral positions from rubber_lateral()."""
        d = self.dims
        a = self.beam_alpha[self.beam_on_floating]
        f = self.deck_point(a) - d.beam_depth * self.deck_normal(a)  # under the floating beam
        half = 0.5 * d.rubber_length * self.ex
        fl = np.stack([f - half, f + half], axis=1)
        ml = fl - d.rubber_height * self.ey
        return np.concatenate([fl, fl]), np.concatenate([ml, ml])

    def rubber_lateral(self) -> np.ndarray:
        k = int(self.beam_on_floating.sum())
        return np.concatenate([np.full(k, -self.float_w), np.full(k, self.float_w)])

    @property
    def n_rubber(self) -> int:
        return 2 * int(self.beam_on_floating.sum())

    @property
    def n_isolation(self) -> int:
        return 4

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """World bounding box (min, max) of the machine at rest."""
        pts = np.concatenate([self.side_top(), self.side_bottom(),
                              np.array([[self.spring_x[0], self.ground_z], [self.spring_x[1], self.ground_z]]),
                              self.exciter_center[None] + self.dims.rotor_radius])
        lo = np.array([pts[:, 0].min(), -self.main_w, pts[:, 1].min()])
        hi = np.array([pts[:, 0].max(), self.main_w, pts[:, 1].max()])
        return lo, hi


class MachineStructure(MachineGeometry):
    """The static segments of the machine at rest and the panel mesh faces."""

    def _beam_segments(self, alpha: float, half_w: float) -> list[np.ndarray]:
        top = self.deck_point(alpha)
        bot = top - self.dims.beam_depth * self.deck_normal(alpha)
        out = []
        for p, q in ((top, top), (bot, bot)):
            out.append(np.stack([to_world(p, -half_w), to_world(q, half_w)]))
        for w in (-half_w, half_w):
            out.append(np.stack([to_world(top, w), to_world(bot, w)]))
        return out

    def main_structure(self) -> np.ndarray:
        """Segments of the main frame in its rest pose: side plates, main cross beams,
        rubber-spring brackets, isolation-spring brackets, exciter beam and struts."""
        segs: list[np.ndarray] = []
        top, bot = self.side_top(), self.side_bottom()
        for w in (-self.main_w, self.main_w):
            segs += list(polyline_segments(to_world(top, w)))
            segs += list(polyline_segments(to_world(bot, w)))
            for i in (0, -1):
                segs.append(np.stack([to_world(top[i], w), to_world(bot[i], w)]))
        for a in self.beam_alpha[~self.beam_on_floating]:
            segs += self._beam_segments(float(a), self.main_w)
        # ledges carrying the rubber blocks, from the side plate inwards
        _, main_edge = self.rubber_points_rest()
        lat = self.rubber_lateral()
        for edge, w in zip(main_edge, lat):
            c = edge.mean(axis=0)
            segs.append(np.stack([to_world(c, w), to_world(c, math.copysign(self.main_w, w))]))
        # isolation-spring brackets: from the plate bottom at x = clamp(±l2) down to the bracket
        xs = bot[:, 0]
        order = np.argsort(xs)
        for x in self.spring_x:
            xc = float(np.clip(x, xs.min(), xs.max()))
            zc = float(np.interp(xc, xs[order], bot[order, 1]))
            for w in self.spring_lateral:
                p0, p1, p2 = np.array([xc, zc]), np.array([xc, self.bracket_z]), np.array([x, self.bracket_z])
                segs.append(np.stack([to_world(p0, w), to_world(p1, w)]))
                if abs(x - xc) > 1e-9:
                    segs.append(np.stack([to_world(p1, w), to_world(p2, w)]))
        # exciter beam across the machine and struts down to the side plates
        e = self.exciter_center
        segs.append(np.stack([to_world(e, -self.main_w), to_world(e, self.main_w)]))
        j = int(np.argmin(np.linalg.norm(top - e, axis=1)))
        for w in (-self.main_w, self.main_w):
            segs.append(np.stack([to_world(e, w), to_world(top[j], w)]))
        return np.asarray(segs, dtype=float)

    def floating_structure(self) -> np.ndarray:
        """Segments of the floating frame at rest: its cross beams and two side rails."""
        segs: list[np.ndarray] = []
        a = self.beam_alpha[self.beam_on_floating]
        for ai in a:
            segs += self._beam_segments(float(ai), self.float_w)
        rail = self.deck_point(a) - self.dims.beam_depth * self.deck_normal(a)
        if len(a) > 1:
            for w in (-self.float_w, self.float_w):
                segs += list(polyline_segments(to_world(rail, w)))
        return np.asarray(segs, dtype=float)

    def ground_pedestals(self) -> np.ndarray:
        s = 0.5 * self.dims.spring_radius * 3
        segs = []
        for x in self.spring_x:
            for w in self.spring_lateral:
                segs.append([[x - s, w, self.ground_z], [x + s, w, self.ground_z]])
                segs.append([[x, w - s, self.ground_z], [x, w + s, self.ground_z]])
        return np.asarray(segs, dtype=float)

    def housing_segments(self) -> np.ndarray:
        """Exciter housing ring (local to the rotor frame, in its x-z plane)."""
        r = 1.15 * self.dims.rotor_radius
        a = np.linspace(0, 2 * np.pi, 33)
        ring = np.stack([r * np.cos(a), np.zeros_like(a), r * np.sin(a)], axis=1)
        return polyline_segments(ring)

    def panel_faces(self) -> np.ndarray:
        n, m = self.dims.n_panels, PANEL_SEGMENTS + 1
        faces = []
        for j in range(n):
            base = j * m * 2
            for i in range(m - 1):
                v0, v1 = base + 2 * i, base + 2 * i + 1
                v2, v3 = base + 2 * (i + 1), base + 2 * (i + 1) + 1
                faces += [[v0, v2, v1], [v1, v2, v3]]
        return np.asarray(faces, dtype=np.uint32)
