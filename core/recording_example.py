"""The shipped example recording, generated on demand from a fixed seed: the default machine at four
sensor positions through a stepped run-up 600 → 813 rpm and 20 s steady, accelerometers in g with
white noise and a 50 Hz hum.

The response is the model's periodic response with impact at the instantaneous speed (the same
machine moved, MODEL.md s.5), harmonics 1-8, summed with the rotor angle ∫ω dt: quasi-steady, so
the ramps are only approximate while every steady part is the model's exact steady state at it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np

from .point_model import model_at_speed, point_harmonics
from .recording import SensorMap, parse_sensor_map
from .scenario import Scenario, example_scenario
from .si import G_M_S2, rpm_to_rad_s

SEED = 23
SAMPLE_RATE_HZ = 500.0
SYNTH_HARMONICS = 8
STEPS_RPM = (600.0, 650.0, 700.0, 750.0)  # held STEP_HOLD_S each, then the operating speed
STEP_HOLD_S = 6.0
RAMP_S = 2.0
STEADY_S = 20.0
NOISE_FRACTION = 0.01  # white noise RMS / the channel's RMS (40 dB)
HUM_G = 0.02  # 50 Hz mains hum amplitude
HUM_HZ = 50.0

EXAMPLE_SENSORS = {"sensors": [
    {"name": "feed_left", "frame": "main", "x_m": -2.3, "y_m": 0.4, "channels": {"x": "ch1", "y": "ch2"},
     "axes": "screen", "unit": "g"},
    {"name": "discharge_left", "frame": "main", "x_m": 2.3, "y_m": 0.4, "channels": {"x": "ch3", "y": "ch4"},
     "axes": "screen", "unit": "g"},
    {"name": "discharge_right", "frame": "main", "x_m": 2.3, "y_m": -0.5, "channels": {"x": "ch5", "y": "ch6"},
     "axes": "world", "unit": "g"},
    {"name": "deck_centre", "frame": "floating", "x_m": 0.5, "y_m": 0.2, "channels": {"x": "ch7", "y": "ch8"},
     "axes": "screen", "unit": "g"},
]}


@dataclass(frozen=True)
class SpeedProfile:
    """Piecewise-linear speed [rpm] through the knots (t_s, rpm)."""

    t_s: np.ndarray
    rpm: np.ndarray

    def at(self, t: np.ndarray) -> np.ndarray:
        return np.interp(t, self.t_s, self.rpm)

    def steady_spans(self) -> list[tuple[float, float, float]]:
        """(start_s, end_s, rpm) of every part held at one speed."""
        return [(float(a), float(b), float(r)) for a, b, r, r2 in
                zip(self.t_s[:-1], self.t_s[1:], self.rpm[:-1], self.rpm[1:]) if r == r2]


def run_up_profile(operating_rpm: float) -> SpeedProfile:
    """The example's steps, each held STEP_HOLD_S, ramps of RAMP_S, then STEADY_S at the speed."""
    t, knots_t, knots_n = 0.0, [], []
    for n in STEPS_RPM:
        knots_t += [t, t + STEP_HOLD_S]
        knots_n += [n, n]
        t += STEP_HOLD_S + RAMP_S
    knots_t += [t, t + STEADY_S]
    knots_n += [operating_rpm, operating_rpm]
    return SpeedProfile(np.array(knots_t), np.array(knots_n))


def example_sensor_map() -> SensorMap:
    return parse_sensor_map(EXAMPLE_SENSORS)


def _response_table(scenario: Scenario, speeds_rpm: np.ndarray) -> np.ndarray:
    """DOF harmonics k = 0..SYNTH_HARMONICS (speeds, H, 5) with impact of the machine moved to each speed."""
    out = []
    for n in speeds_rpm:
        _, model = model_at_speed(scenario, float(n))
        h = model.run_steady_state().with_impact.harmonics[:SYNTH_HARMONICS + 1]
        out.append(h)
    return np.array(out)


def _acceleration(table: np.ndarray, speeds: np.ndarray, rpm: np.ndarray, angle: np.ndarray,
                  sensor: dict) -> tuple[np.ndarray, np.ndarray]:
    """Screen-axis acceleration [m/s²] of a sensor point, harmonics interpolated in speed."""
    omega = rpm_to_rad_s(rpm)
    floating = sensor["frame"] == "floating"
    D = np.array([point_harmonics(h, sensor["x_m"], sensor["y_m"], floating, SYNTH_HARMONICS) for h in table])
    acc = np.zeros((2, rpm.size))
    for k in range(1, SYNTH_HARMONICS + 1):
        rot = np.exp(1j * k * angle)
        for axis in range(2):
            c = np.interp(rpm, speeds, D[:, axis, k - 1].real) + 1j * np.interp(rpm, speeds, D[:, axis, k - 1].imag)
            acc[axis] += (-(k * omega) ** 2 * c * rot).real
    return acc[0], acc[1]


def generate_example(scenario: Scenario | None = None, seed: int = SEED,
                     sample_rate_hz: float = SAMPLE_RATE_HZ) -> tuple[str, dict, SpeedProfile]:
    """(CSV text, sensor map document, speed profile) of the example recording (the default one is
    generated once per process)."""
    if scenario is None and seed == SEED and sample_rate_hz == SAMPLE_RATE_HZ:
        return _default_example()
    return _generate(scenario or example_scenario(), seed, sample_rate_hz)


@lru_cache(maxsize=1)
def _default_example() -> tuple[str, dict, SpeedProfile]:
    return _generate(example_scenario(), SEED, SAMPLE_RATE_HZ)


def _generate(scenario: Scenario, seed: int, sample_rate_hz: float) -> tuple[str, dict, SpeedProfile]:
    profile = run_up_profile(scenario.speed_rpm)
    t = np.arange(0.0, profile.t_s[-1], 1.0 / sample_rate_hz)
    rpm = profile.at(t)
    omega = rpm_to_rad_s(rpm)
    angle = np.concatenate([[0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) * np.diff(t))])
    speeds = np.union1d(np.linspace(STEPS_RPM[0], scenario.speed_rpm, 12), [*STEPS_RPM, scenario.speed_rpm])
    table = _response_table(scenario, speeds)
    rng = np.random.default_rng(seed)
    gamma = math.radians(scenario.gamma_deg)
    columns = {"time_s": t}
    for s in EXAMPLE_SENSORS["sensors"]:
        ax, ay = _acceleration(table, speeds, rpm, angle, s)
        if s["axes"] == "world":  # screen → horizontal, vertical
            ax, ay = math.cos(gamma) * ax + math.sin(gamma) * ay, -math.sin(gamma) * ax + math.cos(gamma) * ay
        for axis, a in (("x", ax), ("y", ay)):
            g = a / G_M_S2
            noise = NOISE_FRACTION * float(np.sqrt(np.mean(g ** 2))) * rng.standard_normal(t.size)
            hum = HUM_G * np.sin(2 * math.pi * HUM_HZ * t + rng.uniform(0, 2 * math.pi))
            columns[s["channels"][axis]] = g + noise + hum
    return _csv_text(columns), EXAMPLE_SENSORS, profile


def _csv_text(columns: dict[str, np.ndarray]) -> str:
    names = list(columns)
    table = np.column_stack([columns[n] for n in names])
    body = "\n".join(f"{row[0]:.4f}," + ",".join(f"{v:.5f}" for v in row[1:]) for row in table)
    return ",".join(names) + "\n" + body + "\n"
