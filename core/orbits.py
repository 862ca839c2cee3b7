"""A recording processed into operating points: per steady segment the speed, a least-squares fit of
harmonics 1-3 per channel, the displacement harmonics and per sensor the orbit, its uncertainty, the
model's orbit at the same point and the difference measured − model (SI throughout).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy import signal
from scipy.optimize import minimize_scalar

from .orbit_shape import (Orbit, angle_difference_rad, orbit_of, peak_to_peak, vertex_direction, waveform,
                          world_to_screen)
from .point_model import ORBIT_HARMONICS, point_model
from .recording import CHANNEL_UNITS, Recording, RecordingError, SensorMap, SensorSpec, TIME_COLUMN
from .scenario import Scenario
from .segments import SegmentOptions, SpeedTrack, pulse_rate, speed_track, steady_segments, track_speed_at
from .si import hz_to_rpm, rpm_to_hz

MAX_FIT_HARMONICS = 10  # fitted (below 0.4 × the sampling rate) so that the residual is noise, not signal
MIN_PERIODS = 10  # a segment must hold this many periods of the speed
MIN_SAMPLES_PER_THIRD_HARMONIC = 8  # the sampling rate must be ≥ 8 × the 3rd harmonic
SPECTRUM_POINTS = 400
SIGMA_FIGURES = ("stroke_m", "angle_rad", "x_amplitude_m", "y_amplitude_m")


@dataclass(frozen=True)
class HarmonicFit:
    """y(t) ≈ offset + Σ_k Re(c_k e^{ikωt}) per channel: c (channels, K), each real and imaginary part's
    standard error, the residual RMS and SNR = power of harmonics 1-3 / residual power [dB]."""

    coeffs: np.ndarray
    coeff_sigma: np.ndarray  # (channels, K)
    residual_rms: np.ndarray
    snr_db: np.ndarray


def _design(t: np.ndarray, omega: float, count: int) -> np.ndarray:
    k = np.arange(1, count + 1)
    arg = omega * np.outer(t, k)
    return np.hstack([np.ones((t.size, 1)), np.cos(arg), np.sin(arg)])


def fit_harmonics(t: np.ndarray, Y: np.ndarray, omega: float, count: int = ORBIT_HARMONICS) -> HarmonicFit:
    """Least squares of harmonics 1..count and an offset for every column of Y (n, channels); the
    SNR counts the power of the first three harmonics."""
    A = _design(t - t[0], omega, count)
    normal = A.T @ A
    sol = np.linalg.solve(normal, A.T @ Y)
    residual = Y - A @ sol
    dof = max(t.size - A.shape[1], 1)
    var = (residual**2).sum(axis=0) / dof
    cov_diag = np.diag(np.linalg.inv(normal))
    coeffs = (sol[1:count + 1] - 1j * sol[count + 1:]).T * np.exp(-1j * np.arange(1, count + 1) * omega * t[0])
    sigma = np.sqrt(np.outer(var, 0.5 * (cov_diag[1:count + 1] + cov_diag[count + 1:])))
    power = 0.5 * (np.abs(coeffs[:, :ORBIT_HARMONICS]) ** 2).sum(axis=1)
    snr = 10 * np.log10(np.maximum(power, 1e-300) / np.maximum(var, 1e-300))
    return HarmonicFit(coeffs, sigma, np.sqrt(var), snr)


def refine_speed(t: np.ndarray, Y: np.ndarray, f0_hz: float) -> float:
    """The frequency near f0 whose fundamental explains most of the (standardised) channels: the
    spectral peak refined by least squares within ±1.5 spectral lines of the segment."""
    Z = (Y - Y.mean(axis=0)) / np.maximum(Y.std(axis=0), 1e-300)
    tc = t - t.mean()
    width = 1.5 / (t[-1] - t[0])

    def unexplained(f: float) -> float:
        A = _design(tc, 2 * math.pi * f, 1)[:, 1:]
        b = A.T @ Z
        return -float((b * np.linalg.solve(A.T @ A, b)).sum())

    res = minimize_scalar(unexplained, bounds=(f0_hz - width, f0_hz + width), method="bounded",
                          options={"xatol": 1e-7 * f0_hz})
    return float(res.x)


def displacement_harmonics(c: np.ndarray, unit: str, omega: float) -> np.ndarray:
    """Channel harmonics in `unit` → displacement harmonics [m]: ÷ (ikω)^order (order 2 for
    accelerations, 1 for velocities)."""
    order, scale = CHANNEL_UNITS[unit]
    k = np.arange(1, c.shape[-1] + 1)
    return c * scale / (1j * k * omega) ** order


@dataclass(frozen=True)
class SensorOrbit:
    """One sensor in one segment: measured orbit, its standard errors, SNR and the model's orbits."""

    name: str
    measured: Orbit
    sigma: dict[str, float]
    snr_db: float
    harmonics_m: np.ndarray  # (2, 3) screen-axis displacement harmonics
    model: Orbit | None = None
    model_without_impact: Orbit | None = None
    model_harmonics_m: dict[str, np.ndarray] | None = None  # with_impact, without_impact: (2, 3) each

    def difference(self) -> dict[str, float] | None:
        """measured − model (with impact), angles folded into [−π/2, π/2)."""
        if self.model is None:
            return None
        m, o = self.measured.to_dict(), self.model.to_dict()
        out = {k: m[k] - o[k] for k in m}
        for k in ("angle_rad", "angle_from_horizontal_rad"):
            out[k] = angle_difference_rad(m[k], o[k])
        return out

    def to_dict(self) -> dict:
        return {"measured": self.measured.to_dict(), "sigma": dict(self.sigma), "snr_db": self.snr_db,
                "harmonics_m": {"x": _complex_list(self.harmonics_m[0]), "y": _complex_list(self.harmonics_m[1])},
                "model": self.model.to_dict() if self.model else None,
                "model_without_impact": self.model_without_impact.to_dict() if self.model_without_impact else None,
                "model_harmonics_m": None if self.model_harmonics_m is None else
                {case: {"x": _complex_list(D[0]), "y": _complex_list(D[1])} for case, D in self.model_harmonics_m.items()},
                "difference": self.difference()}


def _complex_list(z: np.ndarray) -> list[dict[str, float]]:
    return [{"re": float(v.real), "im": float(v.imag)} for v in z]


@dataclass(frozen=True)
class Segment:
    """One steady operating point of the recording."""

    start_s: float
    end_s: float
    speed_rpm: float
    speed_source: str
    periods: float
    sensors: dict[str, SensorOrbit]
    spectra: dict[str, dict[str, list[float]]] = field(default_factory=dict)

    def rocking(self, sensors: SensorMap) -> dict | None:
        """Stroke and angle of the main frame's discharge-most sensor minus its feed-most one."""
        main = [s for s in sensors.sensors if s.frame == "main" and s.name in self.sensors]
        if len(main) < 2 or max(s.x_m for s in main) == min(s.x_m for s in main):
            return None
        feed, discharge = min(main, key=lambda s: s.x_m), max(main, key=lambda s: s.x_m)
        out = {"feed": feed.name, "discharge": discharge.name}
        for label, pick in (("measured", lambda o: o.measured), ("model", lambda o: o.model)):
            a, b = pick(self.sensors[discharge.name]), pick(self.sensors[feed.name])
            out[label] = None if a is None else {"stroke_difference_m": a.stroke_m - b.stroke_m,
                                                 "angle_difference_rad": angle_difference_rad(a.angle_rad, b.angle_rad)}
        return out


def _sigma_of(D: np.ndarray, sd: np.ndarray, omega: float, base: Orbit) -> dict[str, float]:
    """Standard errors of stroke, angle, x and y amplitude from those of the harmonics' real and
    imaginary parts (independent; linear propagation by central differences of one σ)."""
    d = waveform(D, omega)
    total = dict.fromkeys(SIGMA_FIGURES, 0.0)
    for axis in range(2):
        for k in range(D.shape[1]):
            for unit in (1.0, 1j):
                E = np.zeros_like(D)
                E[axis, k] = sd[axis, k] * unit
                step = waveform(E, omega)
                figures = [_figures(d + sign * step, base.angle_rad) for sign in (1.0, -1.0)]
                for name in SIGMA_FIGURES:
                    a, b = figures[0][name], figures[1][name]
                    diff = angle_difference_rad(a, b) if name == "angle_rad" else a - b
                    total[name] += (diff / 2) ** 2
    return {name: math.sqrt(v) for name, v in total.items()}


def _figures(d: np.ndarray, angle: float) -> dict[str, float]:
    best = vertex_direction(d, angle)
    return {"stroke_m": peak_to_peak(d, best), "angle_rad": best,
            "x_amplitude_m": float(d[0].max() - d[0].min()) / 2, "y_amplitude_m": float(d[1].max() - d[1].min()) / 2}


def sensor_orbit(s: SensorSpec, fit: HarmonicFit, columns: dict[str, int], omega: float, gamma: float) -> SensorOrbit:
    ix, iy = columns[s.channels.x], columns[s.channels.y]
    k = slice(0, ORBIT_HARMONICS)
    dx = displacement_harmonics(fit.coeffs[ix, k], s.unit, omega)
    dy = displacement_harmonics(fit.coeffs[iy, k], s.unit, omega)
    sx = np.abs(displacement_harmonics(fit.coeff_sigma[ix, k], s.unit, omega))
    sy = np.abs(displacement_harmonics(fit.coeff_sigma[iy, k], s.unit, omega))
    if s.axes == "world":
        dx, dy = world_to_screen(dx, dy, gamma)
        c, sn = math.cos(gamma), math.sin(gamma)
        sx, sy = np.hypot(c * sx, sn * sy), np.hypot(sn * sx, c * sy)
    D = np.vstack([dx, dy])
    measured = orbit_of(D, omega, gamma)
    snr = float(min(fit.snr_db[ix], fit.snr_db[iy]))
    return SensorOrbit(s.name, measured, _sigma_of(D, np.vstack([sx, sy]), omega, measured), snr, D)


def segment_spectra(Y: np.ndarray, names: list[str], fs: float, f1_hz: float) -> dict[str, dict[str, list[float]]]:
    """RMS amplitude spectrum (scipy.signal.welch, 'spectrum' scaling) of each channel up to 4.5 × the
    speed, in the channel's unit; at most SPECTRUM_POINTS lines."""
    nperseg = int(min(Y.shape[0], 2 ** math.ceil(math.log2(fs * 4))))
    f, p = signal.welch(Y, fs=fs, nperseg=nperseg, scaling="spectrum", axis=0)
    keep = np.flatnonzero(f <= min(4.5 * f1_hz, fs / 2))
    step = max(1, math.ceil(keep.size / SPECTRUM_POINTS))
    keep = keep[::step]
    out = {"frequency_hz": [float(v) for v in f[keep]]}
    return {**out, **{n: [float(v) for v in np.sqrt(p[keep, i])] for i, n in enumerate(names)}}


def fitted_harmonics(f_hz: float, fs: float) -> int:
    """Harmonics fitted: up to MAX_FIT_HARMONICS, all below 0.4 × the sampling rate, at least 3."""
    return max(ORBIT_HARMONICS, min(MAX_FIT_HARMONICS, int(0.4 * fs / f_hz)))


def _check_segment(index: int, start: float, end: float, f_hz: float, fs: float) -> None:
    periods = (end - start) * f_hz
    where = f"segment {index + 1} ({start:.3f}-{end:.3f} s, {hz_to_rpm(f_hz):.1f} rpm)"
    if not (math.isfinite(f_hz) and f_hz > 0):
        raise RecordingError(f"{where}: no running speed found (fewer than two tachometer pulses?)", None, TIME_COLUMN)
    if periods < MIN_PERIODS:
        raise RecordingError(f"{where} holds {periods:.1f} periods; at least {MIN_PERIODS} are needed", None, TIME_COLUMN)
    need = MIN_SAMPLES_PER_THIRD_HARMONIC * 3 * f_hz
    if fs < need:
        raise RecordingError(f"{where}: the sampling rate {fs:.6g} Hz is below 8 × the third harmonic of the speed "
                             f"({need:.6g} Hz)", None, TIME_COLUMN)


def process_segment(rec: Recording, sensors: SensorMap, index: int, span: tuple[float, float], track: SpeedTrack,
                    gamma: float, stated_rpm: float | None) -> Segment:
    """The operating point of one steady span."""
    start, end = span
    inside = (rec.time_s >= start) & (rec.time_s <= end)
    t = rec.time_s[inside]
    names = [c for s in sensors.sensors for c in (s.channels.x, s.channels.y)]
    Y = np.column_stack([rec.channels[n][inside] for n in names])
    if stated_rpm is not None:
        f_hz, source = rpm_to_hz(stated_rpm), "stated"
    elif track.source == "tachometer":
        f_hz, source = pulse_rate(track.pulse_times_s, start, end) / sensors.tachometer.pulses_per_revolution, "tachometer"
    else:
        f_hz, source = refine_speed(t, Y, track_speed_at(track, start, end)), "spectrum"
    _check_segment(index, start, end, f_hz, rec.sample_rate_hz)
    omega = 2 * math.pi * f_hz
    fit = fit_harmonics(t, Y, omega, fitted_harmonics(f_hz, rec.sample_rate_hz))
    columns = {n: i for i, n in enumerate(names)}
    orbits = {s.name: sensor_orbit(s, fit, columns, omega, gamma) for s in sensors.sensors}
    spectra = segment_spectra(Y, names, rec.sample_rate_hz, f_hz)
    return Segment(start, end, hz_to_rpm(f_hz), source, (end - start) * f_hz, orbits, spectra)


def with_model(segment: Segment, scenario: Scenario, sensors: SensorMap) -> Segment:
    """The segment with the model's orbits at each sensor: the same machine moved to its speed."""
    pm = point_model(scenario, segment.speed_rpm, sensors.sensors)
    orbits = {n: SensorOrbit(o.name, o.measured, o.sigma, o.snr_db, o.harmonics_m, pm.with_impact[n],
                             pm.without_impact[n], {c: h[n] for c, h in pm.harmonics_m.items()})
              for n, o in segment.sensors.items()}
    return Segment(segment.start_s, segment.end_s, segment.speed_rpm, segment.speed_source, segment.periods,
                   orbits, segment.spectra)


@dataclass(frozen=True)
class ProcessedRecording:
    """A recording's operating points (SI), the sensor map and the scenario the model ran."""

    recording: dict
    sensors: SensorMap
    scenario: Scenario
    segments: tuple[Segment, ...]
    warnings: tuple[str, ...]

    def to_dict(self) -> dict:
        """JSON-ready, SI, units in the keys (angles in rad)."""
        return {"recording": self.recording, "sensors": self.sensors.model_dump(),
                "scenario": self.scenario.model_dump(), "warnings": list(self.warnings),
                "segments": [{"start_s": s.start_s, "end_s": s.end_s, "speed_rpm": s.speed_rpm,
                              "speed_source": s.speed_source, "periods": s.periods,
                              "sensors": {n: o.to_dict() for n, o in s.sensors.items()},
                              "rocking": s.rocking(self.sensors), "spectra": s.spectra} for s in self.segments]}


def process_recording(rec: Recording, sensors: SensorMap, scenario: Scenario,
                      opts: SegmentOptions = SegmentOptions(), model: bool = True) -> ProcessedRecording:
    """Segments, orbits and (unless model=False) the model's orbits at each sensor."""
    gamma = math.radians(scenario.gamma_deg)
    if sensors.speed_rpm is not None:
        track, spans = SpeedTrack(np.array([]), np.array([]), "stated"), [(float(rec.time_s[0]), float(rec.time_s[-1]))]
    else:
        track = speed_track(rec, sensors, opts)
        spans = steady_segments(rec, track, opts)
    segments = [process_segment(rec, sensors, i, span, track, gamma, sensors.speed_rpm) for i, span in enumerate(spans)]
    warnings = list(rec.warnings)
    for i, s in enumerate(segments):
        low = [n for n, o in s.sensors.items() if o.snr_db < 20]
        if low:
            warnings.append(f"segment {i + 1}: SNR below 20 dB at {', '.join(low)}: the orbits are uncertain")
    if model:
        segments = [with_model(s, scenario, sensors) for s in segments]
    return ProcessedRecording(rec.summary(), sensors, scenario, tuple(segments), tuple(warnings))


__all__ = ["HarmonicFit", "ProcessedRecording", "Segment", "SensorOrbit", "fit_harmonics", "process_recording",
           "refine_speed"]
