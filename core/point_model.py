"""The model at a sensor's position: the periodic response with and without impact of the same
machine moved to the measured speed (MODEL.md s.5), evaluated at a point of the main or the floating
frame.

A point at (x_s, y_s) of the main frame (screen axes, from its centroid) moves with the frame's
translation and its small rotation φ (counter-clockwise, from screen +x toward +y):
    u = x1 − φ·y_s,  v = y1 + φ·x_s;
a point of the floating frame adds the frame's motion relative to the main frame:
    u = x1 + x2 − φ·y_s,  v = y1 + y2 + φ·x_s
(the model has one rotation, of the screen body; static/docs/model.md, "Orbits at a sensor").
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .model import FlipFlowModel
from .orbit_shape import Orbit, orbit_of
from .recording import SensorSpec
from .scenario import Scenario
from .speed import same_machine_at
from .steady import PeriodicResponse

ORBIT_HARMONICS = 3  # measured and model orbits are both drawn from harmonics 1-3


def point_harmonics(harmonics: np.ndarray, x_m: float, y_m: float, floating: bool, count: int) -> np.ndarray:
    """(2, count) displacement harmonics k = 1..count of a point from the DOF harmonics X̂ (H, 5)
    (rows x1, y1, x2, y2, φ; missing harmonics are zero)."""
    X = np.zeros((count, 5), dtype=complex)
    available = min(count, harmonics.shape[0] - 1)
    X[:available] = harmonics[1:available + 1]
    u = X[:, 0] - X[:, 4] * y_m
    v = X[:, 1] + X[:, 4] * x_m
    if floating:
        u, v = u + X[:, 2], v + X[:, 3]
    return np.vstack([u, v])


def sensor_harmonics(response: PeriodicResponse, sensor: SensorSpec, count: int = ORBIT_HARMONICS) -> np.ndarray:
    return point_harmonics(response.harmonics, sensor.x_m, sensor.y_m, sensor.frame == "floating", count)


@dataclass(frozen=True)
class PointModel:
    """The model's orbits at every sensor at one speed, with and without impact."""

    speed_rpm: float
    with_impact: dict[str, Orbit]
    without_impact: dict[str, Orbit]
    harmonics_m: dict[str, dict[str, np.ndarray]]  # case -> sensor -> (2, 3) displacement harmonics


def model_at_speed(scenario: Scenario, speed_rpm: float) -> tuple[Scenario, "FlipFlowModel"]:
    """The same machine moved to `speed_rpm` and its model (MODEL.md s.5)."""
    moved = same_machine_at(scenario, speed_rpm)
    return moved, FlipFlowModel(moved)


def point_model(scenario: Scenario, speed_rpm: float, sensors: list[SensorSpec]) -> PointModel:
    """Both steady states of the moved machine and their orbits (harmonics 1-3) at each sensor."""
    _, model = model_at_speed(scenario, speed_rpm)
    steady = model.run_steady_state()
    gamma = model.machine.gamma
    out, harmonics = {}, {}
    for label, response in (("with_impact", steady.with_impact), ("without_impact", steady.without_impact)):
        harmonics[label] = {s.name: sensor_harmonics(response, s) for s in sensors}
        out[label] = {n: orbit_of(D, steady.omega, gamma) for n, D in harmonics[label].items()}
    return PointModel(speed_rpm, out["with_impact"], out["without_impact"], harmonics)
