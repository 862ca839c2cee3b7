"""A processed recording (core.orbits) in the display units of the issue's JSON: mm, deg, g, rpm.

`measure_body` is what `flipflow measure --json` prints and GET /api/measurements/<id> answers
(with `figure_sources`: orbit curves, spectra, the trend); `ProcessedRecording.to_dict()` is the SI view.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from flipflow.core.orbit_shape import waveform
from flipflow.core.orbits import ProcessedRecording, Segment, SensorOrbit, process_recording
from flipflow.core.recording import RecordingError, SensorMap, parse_sensor_map, read_recording_file
from flipflow.core.scenario import Scenario
from flipflow.core.si import G_M_S2

SENSOR_MAP_MAX_BYTES = 1024 * 1024

ORBIT_KEYS = {"stroke_m": ("stroke_mm", 1e3), "angle_rad": ("angle_deg", 180 / math.pi),
              "angle_from_horizontal_rad": ("angle_from_horizontal_deg", 180 / math.pi),
              "minor_m": ("minor_mm", 1e3), "peak_accel_m_s2": ("peak_accel_g", 1 / G_M_S2),
              "x_amplitude_m": ("x_amplitude_mm", 1e3), "y_amplitude_m": ("y_amplitude_mm", 1e3)}


def display(values: dict[str, float] | None) -> dict[str, float] | None:
    """SI orbit figures → mm, deg, g (keys renamed by ORBIT_KEYS)."""
    if values is None:
        return None
    return {ORBIT_KEYS[k][0]: v * ORBIT_KEYS[k][1] for k, v in values.items() if k in ORBIT_KEYS}


def sensor_body(o: SensorOrbit) -> dict[str, Any]:
    d = o.to_dict()
    return {**display(d["measured"]), "snr_db": o.snr_db, "sigma": display(d["sigma"]),
            "model": display(d["model"]), "model_without_impact": display(d["model_without_impact"]),
            "difference": display(d["difference"])}


def rocking_body(rocking: dict | None) -> dict | None:
    if rocking is None:
        return None
    def part(p: dict | None) -> dict | None:
        return None if p is None else {"stroke_difference_mm": p["stroke_difference_m"] * 1e3,
                                       "angle_difference_deg": math.degrees(p["angle_difference_rad"])}
    return {"feed": rocking["feed"], "discharge": rocking["discharge"], "measured": part(rocking["measured"]),
            "model": part(rocking["model"])}


def segment_body(s: Segment, result: ProcessedRecording) -> dict[str, Any]:
    body = {"speed_rpm": s.speed_rpm, "start_s": s.start_s, "end_s": s.end_s, "speed_source": s.speed_source,
            "periods": s.periods, "sensors": {n: sensor_body(o) for n, o in s.sensors.items()},
            "rocking": rocking_body(s.rocking(result.sensors))}
    return body


def measure_body(result: ProcessedRecording) -> dict[str, Any]:
    """{"segments": [...], "warnings": [...], "recording", "sensors"}: the issue's JSON shape (the spectra
    travel with the figures' sources, `figure_sources`)."""
    return {"segments": [segment_body(s, result) for s in result.segments],
            "warnings": list(result.warnings), "recording": result.recording,
            "sensors": result.sensors.model_dump()}


def read_sensor_map_file(path: str) -> SensorMap:
    """A sensor map JSON file (at most 1 MiB), refused naming the file and the field."""
    with open(path, "rb") as fh:
        data = fh.read(SENSOR_MAP_MAX_BYTES + 1)
    if len(data) > SENSOR_MAP_MAX_BYTES:
        raise RecordingError(f"{path}: more than {SENSOR_MAP_MAX_BYTES} bytes; a sensor map is small")
    try:
        return parse_sensor_map(data)
    except RecordingError as exc:
        raise RecordingError(f"{path}: {exc}") from None


def process_file(path: str, sensors: SensorMap, scenario: Scenario, model: bool = True) -> ProcessedRecording:
    """A recording file read with the file limits and processed (the model at each sensor unless
    model=False); a refusal names the file, the row and the column."""
    try:
        rec = read_recording_file(path, sensors)
        return process_recording(rec, sensors, scenario, model=model)
    except RecordingError as exc:
        raise RecordingError(f"{path}: {exc}") from None


ORBIT_SAMPLES = 121
FIGURE_DIGITS = 5  # significant digits of the figures' data (stored and sent; far below their uncertainty)


def rounded(values) -> list[float]:
    return [float(f"{v:.{FIGURE_DIGITS}g}") for v in values]
ORBIT_GAP = 1.3  # orbits side by side: centres this many widest orbit widths apart


def _curve(harmonics: dict | np.ndarray | None, omega: float, offset_mm: float) -> dict[str, list[float]] | None:
    if harmonics is None:
        return None
    D = np.asarray(harmonics)
    d = waveform(D, omega, ORBIT_SAMPLES - 1) * 1e3
    d = np.hstack([d, d[:, :1]])  # closed
    return {"x_mm": rounded(d[0] + offset_mm), "y_mm": rounded(d[1])}


def feed_to_discharge(result: ProcessedRecording) -> list:
    """The sensors in the order the orbits stand side by side (and every figure colours them)."""
    return sorted(result.sensors.sensors, key=lambda s: (s.x_m, s.y_m))


def orbit_source(result: ProcessedRecording, index: int) -> dict[str, Any]:
    """The `orbits` figure's source for one segment: per sensor (feed → discharge) its measured and
    model orbits, shifted side by side."""
    seg = result.segments[index]
    omega = seg.speed_rpm * math.pi / 30
    order = feed_to_discharge(result)
    cases = {s.name: {"measured": seg.sensors[s.name].harmonics_m, **(seg.sensors[s.name].model_harmonics_m or {})}
             for s in order}
    width = max(float(np.ptp(waveform(np.asarray(D), omega)[0])) for c in cases.values() for D in c.values()) * 1e3
    members = []
    for i, s in enumerate(order):
        frame = {case: _curve(D, omega, i * ORBIT_GAP * width) for case, D in cases[s.name].items()}
        members.append({"value": s.name, "sweep": frame})
    return {"members": members}


def trend_source(result: ProcessedRecording) -> dict[str, Any]:
    """The `orbit_trend` figure's source: stroke and angle of every segment per sensor."""
    members = []
    for s in feed_to_discharge(result):
        orbits = [seg.sensors[s.name] for seg in result.segments]
        frame = {"f_hz": [seg.speed_rpm / 60 for seg in result.segments]}
        for case, pick in (("measured", lambda o: o.measured), ("with_impact", lambda o: o.model)):
            picked = [pick(o) for o in orbits]
            if all(p is not None for p in picked):
                frame[case] = {"stroke_mm": [p.stroke_m * 1e3 for p in picked],
                               "angle_deg": [math.degrees(p.angle_rad) for p in picked]}
        members.append({"value": s.name, "sweep": frame})
    return {"members": members}


def spectra_source(result: ProcessedRecording, index: int) -> dict[str, Any]:
    """The `recording_spectra` figure's source for one segment: one member per channel."""
    seg = result.segments[index]
    spectra = seg.spectra
    channels = [k for k in spectra if k != "frequency_hz"]
    f_hz = rounded(spectra["frequency_hz"])
    return {"members": [{"value": c, "sweep": {"f_hz": f_hz, "rms": rounded(spectra[c])}} for c in channels],
            "operating_frequency_hz": seg.speed_rpm / 60}


def figure_sources(result: ProcessedRecording) -> dict[str, Any]:
    """Every measurement figure's source: per segment orbits and spectra, and the trend."""
    return {"segments": [{"orbits": orbit_source(result, i), "spectra": spectra_source(result, i)}
                         for i in range(len(result.segments))], "trend": trend_source(result)}
