"""The running speed of a recording over time and its steady parts (segments).

The speed is tracked by the short-time Fourier transform (`scipy.signal.stft`) of every channel,
weighted to velocity (accelerations ÷ ω, displacements × ω) so that the running frequency, not a
superharmonic of the impact, is the peak; or by the pulses of a tachometer. A steady part is a run
of frames whose speed changes by less than a relative tolerance; each becomes one operating point.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import signal

from .recording import CHANNEL_UNITS, Recording, RecordingError, SensorMap, TIME_COLUMN
from .si import rpm_to_hz


@dataclass(frozen=True)
class SegmentOptions:
    """How a recording is split and searched (speeds in rpm, times in s)."""

    min_speed_rpm: float = 240.0
    max_speed_rpm: float = 3000.0
    window_s: float = 2.0  # STFT window
    steady_tolerance: float = 0.005  # relative speed change across a frame's neighbours
    min_steady_s: float = 3.0  # shortest steady part kept as a segment
    subharmonic_ratio: float = 0.1  # a peak at f/2 or f/3 this strong (power) is the running speed


@dataclass(frozen=True)
class SpeedTrack:
    """The running frequency [Hz] at the frame centres t [s]."""

    t_s: np.ndarray
    f_hz: np.ndarray
    source: str  # "spectrum" or "tachometer"
    pulse_times_s: np.ndarray | None = None  # tachometer: its rising edges


def _band(rec: Recording, opts: SegmentOptions) -> tuple[float, float]:
    return rpm_to_hz(opts.min_speed_rpm), min(rpm_to_hz(opts.max_speed_rpm), 0.45 * rec.sample_rate_hz)


def _weighted_power(rec: Recording, sensors: SensorMap, f: np.ndarray, nperseg: int) -> np.ndarray:
    """Σ over channels of the STFT power weighted to velocity, each channel scaled to its peak."""
    total = None
    w = 2 * math.pi * np.maximum(f, f[1] if f.size > 1 else 1.0)
    for s in sensors.sensors:
        order = CHANNEL_UNITS[s.unit][0]
        for channel in (s.channels.x, s.channels.y):
            _, _, Z = signal.stft(rec.channels[channel], fs=rec.sample_rate_hz, nperseg=nperseg,
                                  noverlap=3 * nperseg // 4, detrend="constant", boundary=None, padded=False)
            p = (np.abs(Z) * w[:, None] ** (1 - order)) ** 2
            p /= max(float(p.max()), 1e-300)
            total = p if total is None else total + p
    return total


def _frame_peaks(power: np.ndarray, f: np.ndarray, band: tuple[float, float], ratio: float) -> np.ndarray:
    """The refined spectral peak [Hz] of every frame (parabolic on the log power), f/2 or f/3 preferred
    when strong."""
    inside = np.flatnonzero((f >= band[0]) & (f <= band[1]))
    if inside.size < 3:
        raise RecordingError("the speed band holds fewer than 3 spectral lines: the recording is too short "
                             "or sampled too slowly", None, TIME_COLUMN)
    df = f[1] - f[0]
    peaks = np.empty(power.shape[1])
    for j in range(power.shape[1]):
        p = power[inside, j]
        i = int(np.argmax(p))
        for div in (3, 2):
            cand = int(round((inside[i]) / div)) - inside[0]
            if 1 <= cand < p.size - 1 and p[cand - 1:cand + 2].max() >= ratio * p[i]:
                i = cand - 1 + int(np.argmax(p[cand - 1:cand + 2]))
                break
        peaks[j] = f[inside[i]] + df * _parabolic(p, i)
    return peaks


def _parabolic(p: np.ndarray, i: int) -> float:
    if i == 0 or i == p.size - 1:
        return 0.0
    a, b, c = np.log(np.maximum(p[i - 1:i + 2], 1e-300))
    den = a - 2 * b + c
    return 0.5 * (a - c) / den if den != 0 else 0.0


def spectral_track(rec: Recording, sensors: SensorMap, opts: SegmentOptions) -> SpeedTrack:
    """The running frequency from the channels' STFT."""
    nperseg = int(min(rec.time_s.size, round(opts.window_s * rec.sample_rate_hz)))
    f = np.fft.rfftfreq(nperseg, 1.0 / rec.sample_rate_hz)
    power = _weighted_power(rec, sensors, f, nperseg)
    hop = nperseg - 3 * nperseg // 4
    t = rec.time_s[0] + (nperseg / 2 + hop * np.arange(power.shape[1])) / rec.sample_rate_hz
    return SpeedTrack(t, _frame_peaks(power, f, _band(rec, opts), opts.subharmonic_ratio), "spectrum")


def pulse_times(t: np.ndarray, pulses: np.ndarray) -> np.ndarray:
    """Times of the rising edges through the middle level, linearly interpolated between samples."""
    level = 0.5 * (float(pulses.min()) + float(pulses.max()))
    above = pulses >= level
    i = np.flatnonzero(~above[:-1] & above[1:])
    frac = (level - pulses[i]) / (pulses[i + 1] - pulses[i])
    return t[i] + frac * (t[i + 1] - t[i])


def tachometer_track(rec: Recording, sensors: SensorMap, opts: SegmentOptions) -> SpeedTrack:
    """The running frequency from the tachometer: pulses counted over windows of `window_s` (every
    quarter window), so the sampling's quantisation of single intervals averages out."""
    tach = sensors.tachometer
    edges = pulse_times(rec.time_s, rec.channels[tach.channel])
    if edges.size < 3:
        raise RecordingError(f"{edges.size} pulses found; a tachometer needs at least 3", None, tach.channel)
    half = 0.5 * min(opts.window_s, rec.duration_s)
    centres = np.arange(rec.time_s[0] + half, rec.time_s[-1] - half + 1e-12, half / 2)
    f = np.array([pulse_rate(edges, c - half, c + half) for c in centres]) / tach.pulses_per_revolution
    return SpeedTrack(centres, f, "tachometer", edges)


def pulse_rate(edges: np.ndarray, start: float, end: float) -> float:
    """Pulses per second between the first and the last edge inside [start, end] (nan if < 2)."""
    inside = edges[(edges >= start) & (edges <= end)]
    return (inside.size - 1) / (inside[-1] - inside[0]) if inside.size >= 2 else float("nan")


def speed_track(rec: Recording, sensors: SensorMap, opts: SegmentOptions) -> SpeedTrack:
    return tachometer_track(rec, sensors, opts) if sensors.tachometer else spectral_track(rec, sensors, opts)


def _steady_runs(track: SpeedTrack, tol: float) -> list[tuple[int, int]]:
    """Index ranges [i, j] of consecutive steady frames: neighbours within tol, and within tol of the
    run's first frame (a slow drift is split)."""
    f = track.f_hz
    steady = np.zeros(f.size, dtype=bool)
    steady[1:-1] = np.abs(f[2:] - f[:-2]) < tol * f[1:-1]
    if f.size >= 2:
        steady[0] = abs(f[1] - f[0]) < tol * f[0]
        steady[-1] = abs(f[-1] - f[-2]) < tol * f[-1]
    runs, start = [], None
    for i in range(f.size + 1):
        ok = i < f.size and steady[i] and (start is None or abs(f[i] - f[start]) < tol * f[start])
        if ok and start is None:
            start = i
        elif not ok and start is not None:
            runs.append((start, i - 1))
            start = i if i < f.size and steady[i] else None
    return runs


def steady_segments(rec: Recording, track: SpeedTrack, opts: SegmentOptions) -> list[tuple[float, float]]:
    """(start_s, end_s) of every steady part at least `min_steady_s` long; a recording shorter than
    three windows is one segment."""
    t0, t1 = float(rec.time_s[0]), float(rec.time_s[-1])
    if t1 - t0 < 3 * opts.window_s or track.t_s.size < 3:
        return [(t0, t1)]
    out = []
    for i, j in _steady_runs(track, opts.steady_tolerance):
        start = t0 if i == 0 else float(track.t_s[i])
        end = t1 if j == track.t_s.size - 1 else float(track.t_s[j])
        if end - start >= opts.min_steady_s:
            out.append((start, end))
    if not out:
        raise RecordingError(f"no steady part of at least {opts.min_steady_s:g} s: the speed changes by more than "
                             f"{opts.steady_tolerance:.1%} across every {opts.window_s:g} s window", None, TIME_COLUMN)
    return out


def track_speed_at(track: SpeedTrack, start: float, end: float) -> float:
    """The median running frequency [Hz] of the track's frames inside [start, end] (nearest if none)."""
    inside = (track.t_s >= start) & (track.t_s <= end)
    if not inside.any():
        inside = np.abs(track.t_s - 0.5 * (start + end)) == np.abs(track.t_s - 0.5 * (start + end)).min()
    return float(np.median(track.f_hz[inside]))
