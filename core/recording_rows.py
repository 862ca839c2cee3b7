"""A processed recording as calibration rows: per segment and sensor the point quantities
`<sensor>_stroke`, `<sensor>_angle`, `<sensor>_x_amplitude`, `<sensor>_y_amplitude` (with impact: the
machine runs loaded), σ from the harmonic fit's residual (core.orbits)."""

from __future__ import annotations

import math

from .measurements import MIN_SIGMA_OF_UNIT, Measurements, measurements_from_records
from .orbits import ProcessedRecording

ROW_FIGURES = (("stroke", "stroke_m", "mm", 1e3), ("angle", "angle_rad", "deg", 180 / math.pi),
               ("x_amplitude", "x_amplitude_m", "mm", 1e3), ("y_amplitude", "y_amplitude_m", "mm", 1e3))


def recording_rows(result: ProcessedRecording, condition: str = "with_impact") -> Measurements:
    """One row per segment, sensor and figure, in mm and deg."""
    records = []
    for i, seg in enumerate(result.segments, start=1):
        for name, o in seg.sensors.items():
            m = o.measured.to_dict()
            for figure, key, unit, scale in ROW_FIGURES:
                records.append({"speed_rpm": seg.speed_rpm, "quantity": f"{name}_{figure}", "condition": condition,
                                "value": m[key] * scale, "unit": unit,
                                "sigma": max(o.sigma[key] * scale, MIN_SIGMA_OF_UNIT),
                                "note": f"segment {i} ({seg.start_s:.2f}-{seg.end_s:.2f} s), SNR {o.snr_db:.1f} dB"})
    points = tuple({"name": s.name, "frame": s.frame, "x_m": s.x_m, "y_m": s.y_m} for s in result.sensors.sensors)
    return measurements_from_records(result.recording["name"], records, points)
