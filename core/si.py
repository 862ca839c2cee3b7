"""The one conversion from the user-facing scenario into SI.

Everything in `core` below this module computes in m, kg, N, s, rad, rad/s.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from .scenario import Scenario
from .speed import force_factor, panel_factors

G_M_S2 = 9.81  # MODEL.md section 0, item 1


@dataclass(frozen=True)
class Machine:
    """A scenario in SI units; frequency-dependent quantities at `omega`."""

    omega: float  # operating angular speed [rad/s]
    gamma: float  # installation angle [rad]
    beta: float  # excitation angle [rad]
    m1: float
    m2: float
    J1: float
    m0e: float
    l1: float
    l2: float
    k1x: float
    k1y: float
    k2x: float
    k2y: float
    k3x: float
    c1x: float
    c1y: float
    c2x: float
    c2y: float
    c3x: float
    material_mass: float
    eta: float
    panel_accel: float  # T at the operating speed [m/s²]
    panel_work_time: float  # t1 at the operating speed [s]
    impact_duration: float  # Δt [s]
    delta: float  # arc angle [rad]
    R: float
    R1: float
    sigma1: float  # [rad]
    mass_placement: str
    excitation: str
    impact_feedback: str
    force_split: str
    panel_scaling: str

    @property
    def m_participating(self) -> float:
        """m_p = η·m, the material mass that moves with the frames (MODEL.md s.1)."""
        return self.eta * self.material_mass

    @property
    def m3(self) -> float:
        """m3, the impacting mass: the participating η·m again (MODEL.md s.3; eq 29 lacks its inputs)."""
        return self.m_participating

    def excitation_force(self, omega: float) -> float:
        """P at ω: m0e·ω² (unbalance) or fixed at the operating speed (MODEL.md s.2, s.5)."""
        return self.m0e * self.omega * self.omega * force_factor(omega / self.omega, self.excitation)

    def panel_at(self, omega: float) -> tuple[float, float]:
        """T and t1 at ω > 0 (MODEL.md s.5, option `panel_scaling`)."""
        accel, work_time = panel_factors(omega / self.omega, self.panel_scaling)
        return self.panel_accel * accel, self.panel_work_time * work_time

    def with_changes(self, **changes: float | str) -> "Machine":
        return replace(self, **changes)


def rpm_to_rad_s(speed_rpm: float) -> float:
    return speed_rpm * 2.0 * math.pi / 60.0


def rad_s_to_rpm(omega: float) -> float:
    return omega * 60.0 / (2.0 * math.pi)


def rpm_to_hz(speed_rpm: float) -> float:
    """A rotation speed as its frequency (revolutions per second)."""
    return speed_rpm / 60.0


def hz_to_rpm(f_hz: float) -> float:
    return f_hz * 60.0


def to_si(s: Scenario) -> Machine:
    """Convert a validated scenario into SI (MODEL.md section 7)."""
    rad = math.radians
    return Machine(
        omega=rpm_to_rad_s(s.speed_rpm),
        gamma=rad(s.gamma_deg),
        beta=rad(s.beta_deg),
        m1=s.m1_kg,
        m2=s.m2_kg,
        J1=s.J1_kg_m2,
        m0e=s.m0e_kg_m,
        l1=s.l1_m,
        l2=s.l2_m,
        k1x=s.k1x_N_per_m,
        k1y=s.k1y_N_per_m,
        k2x=s.k2x_N_per_m,
        k2y=s.k2y_N_per_m,
        k3x=s.k3x_N_per_m,
        c1x=s.c1x_N_s_per_m,
        c1y=s.c1y_N_s_per_m,
        c2x=s.c2x_N_s_per_m,
        c2y=s.c2y_N_s_per_m,
        c3x=s.c3x_N_s_per_m,
        material_mass=s.material_mass_kg,
        eta=s.binding_coefficient,
        panel_accel=s.panel_accel_g * G_M_S2,
        panel_work_time=s.panel_work_time_s,
        impact_duration=s.impact_duration_s,
        delta=rad(s.arc_angle_deg),
        R=s.arc_radius_m,
        R1=s.centroid_radius_m,
        sigma1=rad(s.centroid_angle_deg),
        mass_placement=s.mass_placement,
        excitation=s.excitation,
        impact_feedback=s.impact_feedback,
        force_split=s.force_split,
        panel_scaling=s.panel_scaling,
    )
