"""Recordings with known truth → orbits: an analytic ellipse, the model-generated example run-up, a
tachometer, a stated speed, the model at a sensor's point. Tolerances of the issue: strokes 1 %,
angles 0.5° at SNR ≥ 30 dB, speed 0.1 %."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flipflow.core.orbit_shape import orbit_of
from flipflow.core.orbits import process_recording
from flipflow.core.point_model import point_harmonics, point_model
from flipflow.core.recording import parse_recording, parse_sensor_map
from flipflow.core.recording_example import generate_example, example_sensor_map
from flipflow.core.scenario import example_scenario
from flipflow.core.si import G_M_S2

STROKE_REL = 0.01
ANGLE_DEG = 0.5
SPEED_REL = 1e-3


def ellipse_recording(speed_rpm=813.0, stroke_m=0.009, minor_m=0.003, angle_deg=50.0, fs=1000.0, seconds=8.0,
                      snr_db=30.0, unit="g", tach=False, seed=1):
    """A steady recording of one sensor whose displacement is an exact ellipse (stroke, minor, angle in
    screen axes) plus a second harmonic along the minor axis of 10 % of it; white noise at `snr_db`."""
    w = speed_rpm * 2 * math.pi / 60
    t = np.arange(0, seconds, 1 / fs)
    a, b, th = stroke_m / 2, minor_m / 2, math.radians(angle_deg)
    def along(major, minor):
        return np.array([math.cos(th) * major - math.sin(th) * minor, math.sin(th) * major + math.cos(th) * minor])
    signal = {"g": -w * w / G_M_S2 * along(a * np.cos(w * t), b * np.sin(w * t)),
              "m/s2": -w * w * along(a * np.cos(w * t), b * np.sin(w * t)),
              "mm/s": 1e3 * w * along(-a * np.sin(w * t), b * np.cos(w * t)),
              "mm": 1e3 * along(a * np.cos(w * t), b * np.sin(w * t))}[unit]
    rng = np.random.default_rng(seed)
    cols = {"time_s": t}
    for i, ch in enumerate(("ax", "ay")):
        y = signal[i]
        noise = math.sqrt(np.mean(y**2) / 10 ** (snr_db / 10))
        cols[ch] = y + noise * rng.standard_normal(t.size)
    if tach:
        cols["tach"] = (np.sin(w * t) > 0.95).astype(float) * 5.0
    text = ",".join(cols) + "\n" + "\n".join(",".join(f"{v:.9g}" for v in row) for row in zip(*cols.values()))
    sensors = {"sensors": [{"name": "s1", "frame": "main", "x_m": 0.0, "y_m": 0.0, "channels": {"x": "ax", "y": "ay"},
                            "axes": "screen", "unit": unit}]}
    if tach:
        sensors["tachometer"] = {"channel": "tach", "pulses_per_revolution": 1}
    return text, sensors


def processed(text, sensors, model=False, fmt="csv"):
    smap = parse_sensor_map(sensors)
    return process_recording(parse_recording(text, "rec", smap, fmt), smap, example_scenario(), model=model)


def test_an_analytic_ellipse_at_30_db_gives_its_stroke_minor_angle_and_speed():
    result = processed(*ellipse_recording())
    (seg,) = result.segments
    o = seg.sensors["s1"]
    assert o.snr_db >= 29.5
    assert seg.speed_rpm == pytest.approx(813.0, rel=SPEED_REL)
    assert o.measured.stroke_m == pytest.approx(0.009, rel=STROKE_REL)
    assert o.measured.minor_m == pytest.approx(0.003, rel=0.03)
    assert math.degrees(o.measured.angle_rad) == pytest.approx(50.0, abs=ANGLE_DEG)
    gamma = example_scenario().gamma_deg
    assert math.degrees(o.measured.angle_from_horizontal_rad) == pytest.approx(50.0 - gamma, abs=ANGLE_DEG)
    assert o.measured.peak_accel_m_s2 == pytest.approx(0.0045 * (813 * math.pi / 30) ** 2, rel=STROKE_REL)
    # the fit's standard errors are honest: the errors lie within 4 of them
    assert abs(o.measured.stroke_m - 0.009) < 4 * o.sigma["stroke_m"]
    assert abs(math.degrees(o.measured.angle_rad) - 50.0) < 4 * math.degrees(o.sigma["angle_rad"])


@pytest.mark.parametrize("unit", ["m/s2", "mm/s", "mm"])
def test_velocity_and_displacement_channels_give_the_same_orbit(unit):
    o = processed(*ellipse_recording(unit=unit, snr_db=50))
    m = o.segments[0].sensors["s1"].measured
    assert m.stroke_m == pytest.approx(0.009, rel=2e-3) and m.minor_m == pytest.approx(0.003, rel=5e-3)
    assert math.degrees(m.angle_rad) == pytest.approx(50.0, abs=0.1)


def test_angle_is_folded_into_0_180_and_x_y_amplitudes_are_half_the_spans():
    result = processed(*ellipse_recording(angle_deg=170.0, minor_m=0.0, snr_db=60))
    o = result.segments[0].sensors["s1"].measured
    assert math.degrees(o.angle_rad) == pytest.approx(170.0, abs=0.05)
    assert o.x_amplitude_m == pytest.approx(0.0045 * abs(math.cos(math.radians(170))), rel=1e-3)
    assert o.y_amplitude_m == pytest.approx(0.0045 * math.sin(math.radians(170)), rel=1e-3)


def test_a_tachometer_gives_the_speed():
    result = processed(*ellipse_recording(speed_rpm=700.0, tach=True, snr_db=40))
    (seg,) = result.segments
    assert seg.speed_source == "tachometer"
    assert seg.speed_rpm == pytest.approx(700.0, rel=SPEED_REL)
    assert seg.sensors["s1"].measured.stroke_m == pytest.approx(0.009, rel=STROKE_REL)


def test_a_stated_speed_is_one_segment_at_that_speed():
    text, sensors = ellipse_recording(snr_db=40)
    result = processed(text, {**sensors, "speed_rpm": 813.0})
    assert [s.speed_source for s in result.segments] == ["stated"]
    assert result.segments[0].speed_rpm == 813.0


@pytest.fixture(scope="module")
def example():
    text, sensors, profile = generate_example()
    smap = example_sensor_map()
    rec = parse_recording(text, "example.csv", smap)
    return profile, process_recording(rec, smap, example_scenario())


def test_the_example_run_up_splits_into_its_steady_parts(example):
    profile, result = example
    spans = profile.steady_spans()
    assert len(result.segments) == len(spans) == 5
    for seg, (start, end, rpm) in zip(result.segments, spans):
        assert start <= seg.start_s < seg.end_s <= end
        assert seg.end_s - seg.start_s >= 0.7 * (end - start)
        assert seg.speed_rpm == pytest.approx(rpm, rel=SPEED_REL)
        assert seg.speed_source == "spectrum"


def test_the_example_orbits_match_the_model_that_generated_them(example):
    _, result = example
    checked = 0
    for seg in result.segments:
        for name, o in seg.sensors.items():
            if o.snr_db < 30:
                continue
            checked += 1
            assert o.measured.stroke_m == pytest.approx(o.model.stroke_m, rel=STROKE_REL), (seg.speed_rpm, name)
            assert abs(math.degrees(o.difference()["angle_rad"])) < ANGLE_DEG, (seg.speed_rpm, name)
            assert o.measured.x_amplitude_m == pytest.approx(o.model.x_amplitude_m, rel=STROKE_REL)
            assert o.measured.y_amplitude_m == pytest.approx(o.model.y_amplitude_m, rel=STROKE_REL)
    assert checked >= 8  # the 750 and 813 rpm segments: every sensor above 30 dB


def test_rocking_is_the_discharge_minus_the_feed_end(example):
    _, result = example
    seg = result.segments[-1]
    r = seg.rocking(result.sensors)
    assert (r["feed"], r["discharge"]) == ("feed_left", "discharge_left")
    expected = seg.sensors["discharge_left"].measured.stroke_m - seg.sensors["feed_left"].measured.stroke_m
    assert r["measured"]["stroke_difference_m"] == pytest.approx(expected, rel=1e-12)


def test_the_model_at_a_point_moves_with_the_rotation_and_the_floating_frame():
    """u = x1 − φ·y_s (+ x2), v = y1 + φ·x_s (+ y2), harmonic by harmonic."""
    X = np.zeros((4, 5), dtype=complex)
    X[1] = [1e-3, 2e-3j, 3e-4, 4e-4, 1e-3 + 5e-4j]
    D = point_harmonics(X, 2.0, 0.5, floating=False, count=3)
    assert D[0, 0] == pytest.approx(1e-3 - 0.5 * (1e-3 + 5e-4j))
    assert D[1, 0] == pytest.approx(2e-3j + 2.0 * (1e-3 + 5e-4j))
    F = point_harmonics(X, 2.0, 0.5, floating=True, count=3)
    assert F[:, 0] == pytest.approx(D[:, 0] + [3e-4, 4e-4])
    assert (D[:, 1:] == 0).all()


def test_the_model_at_the_centroid_is_the_main_frame_motion():
    """At the main frame's centroid the orbit's x amplitude is x1's amplitude (harmonics 1-3)."""
    scenario = example_scenario()
    sensors = example_sensor_map().sensors
    centre = sensors[0].model_copy(update={"x_m": 0.0, "y_m": 0.0, "name": "centre"})
    pm = point_model(scenario, scenario.speed_rpm, [centre])
    from flipflow.core.model import FlipFlowModel
    st = FlipFlowModel(scenario).run_steady_state()
    X1 = st.without_impact.harmonics[1]
    assert pm.without_impact["centre"].x_amplitude_m == pytest.approx(abs(X1[0]), rel=1e-4)  # MODEL.md s.6; 720 samples per period
    assert pm.without_impact["centre"].y_amplitude_m == pytest.approx(abs(X1[1]), rel=1e-4)
    o = orbit_of(point_harmonics(st.with_impact.harmonics, 0, 0, False, 3), st.omega, math.radians(scenario.gamma_deg))
    assert pm.with_impact["centre"] == o
