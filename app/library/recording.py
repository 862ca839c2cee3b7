"""`flipflow.read_recording`: a recording from the machine in a notebook or a script.

    r = flipflow.read_recording("run-up.csv", "sensors.json")   # or a dict / flipflow.SensorMap
    r.orbits()        # one record per segment and sensor, SI, with the model's orbit at that point
    r.plot()          # the orbits measured vs model (the last segment); r.plot("orbit_trend"), "recording_spectra"
    r.records()       # flat rows: segment, sensor, case (measured / model / model_without_impact), figures in SI
    r.rows()          # calibration rows (<sensor>_stroke, _angle, _x_amplitude, _y_amplitude) for flipflow.core.calibration
"""

from __future__ import annotations

from typing import Any

import plotly.graph_objects as go

from flipflow.core.measurements import Measurements
from flipflow.core.orbits import ProcessedRecording
from flipflow.core.recording import RecordingError, SensorMap, parse_sensor_map
from flipflow.core.recording_rows import recording_rows
from flipflow.core.scenario import Scenario

from ..figures.build import build_figure
from ..measurements.view import figure_sources, measure_body, process_file, read_sensor_map_file

RECORDING_FIGURES = ("orbits", "orbit_trend", "recording_spectra")


def sensor_map_of(sensors: str | dict | SensorMap) -> SensorMap:
    """A sensor map from a JSON file's path, a document or a SensorMap."""
    if isinstance(sensors, SensorMap):
        return sensors
    return parse_sensor_map(sensors) if isinstance(sensors, dict) else read_sensor_map_file(str(sensors))


class RecordingResult:
    """A processed recording: per steady segment the orbits measured and the model's at each sensor."""

    def __init__(self, processed: ProcessedRecording):
        self.core = processed

    def __repr__(self) -> str:
        speeds = ", ".join(f"{s.speed_rpm:.1f}" for s in self.core.segments)
        return f"<flipflow.RecordingResult {self.core.recording['name']}: segments at {speeds} rpm>"

    @property
    def segments(self) -> tuple:
        return self.core.segments

    @property
    def warnings(self) -> list[str]:
        return list(self.core.warnings)

    def orbits(self) -> list[dict[str, Any]]:
        """One record per segment and sensor (SI): speed, measured orbit, σ, SNR, model with and without impact."""
        out = []
        for i, seg in enumerate(self.core.segments):
            for name, o in seg.sensors.items():
                d = o.to_dict()
                out.append({"segment": i, "speed_rpm": seg.speed_rpm, "sensor": name, **d["measured"],
                            "snr_db": o.snr_db, "sigma": d["sigma"], "model": d["model"],
                            "model_without_impact": d["model_without_impact"], "difference": d["difference"]})
        return out

    def records(self) -> list[dict[str, Any]]:
        """Flat rows for a table (pandas.DataFrame(r.records())): segment, speed, sensor, case and the
        orbit's figures in SI."""
        out = []
        for o in self.orbits():
            for case in ("measured", "model", "model_without_impact"):
                figures = {k: v for k, v in o.items() if k not in ("sigma", "model", "model_without_impact", "difference")
                           and k not in ("segment", "speed_rpm", "sensor", "snr_db")} if case == "measured" else o[case]
                if figures is not None:
                    out.append({"segment": o["segment"], "speed_rpm": o["speed_rpm"], "sensor": o["sensor"],
                                "case": case, **figures})
        return out

    def to_dict(self) -> dict[str, Any]:
        """JSON-ready, SI, units in the keys."""
        return self.core.to_dict()

    @property
    def api_body(self) -> dict[str, Any]:
        """What `flipflow measure --json` prints (mm, deg, g)."""
        return measure_body(self.core)

    def rows(self, condition: str = "with_impact") -> Measurements:
        """Calibration rows: per segment and sensor the stroke, angle and x/y amplitudes with σ of the fit."""
        return recording_rows(self.core, condition)

    def plot(self, figure: str = "orbits", segment: int = -1, units: dict[str, str] | None = None,
             **options: Any) -> go.Figure:
        """`orbits` (measured vs model per sensor, to scale), `orbit_trend` (stroke and angle against
        speed) or `recording_spectra` of one segment (default: the last)."""
        if figure not in RECORDING_FIGURES:
            raise ValueError(f"figure: {figure!r} is not one of {', '.join(RECORDING_FIGURES)}")
        sources = figure_sources(self.core)
        data = ({"trend": sources["trend"]} if figure == "orbit_trend" else
                {"orbits": sources["segments"][segment]["orbits"], "spectra": sources["segments"][segment]["spectra"]})
        return build_figure(figure, data, units, **options)


def read_recording(path: str, sensors: str | dict | SensorMap, scenario: Scenario | None = None,
                   model: bool = True) -> RecordingResult:
    """A recording file (CSV or NDJSON) processed with its sensor map against `scenario` (default: the
    default preset); refusals raise flipflow.InvalidInput naming the file, the row and the column."""
    from .model import invalid, load_preset
    try:
        return RecordingResult(process_file(str(path), sensor_map_of(sensors), scenario or load_preset(), model))
    except RecordingError as exc:
        raise invalid(exc.column or "recording", str(exc)) from None
