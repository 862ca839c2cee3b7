"""A recorded time series of the running machine reduced to measurement rows (calibration input).

A file of `t_s` and one signal per degree of freedom (`x1_m`, `y2_m_s2`, `phi_rad_s`, ...) at one speed
and condition: whole periods at the running frequency are averaged and the averaged period gives the
rows of `core.measurements` (amplitude, offset, max, min; velocities and accelerations integrated
harmonic by harmonic).
"""

from __future__ import annotations

import math

import numpy as np

from .matrices import DOFS
from .measurements import (CONDITIONS, SERIES_ORDERS, MeasurementError, Measurements, cell_number, csv_records,
                           decode_upload, measurements_from_records)
from .presentation import dof_factor, dof_unit
from .scenario import field_range
from .si import rpm_to_rad_s


MIN_SAMPLES_PER_PERIOD = 16
MAX_SAMPLES_PER_PERIOD = 4096


def series_column(name: str) -> tuple[str, int] | None:
    """(DOF, derivative order) of a time-series column such as `x1_m`, `y2_m_s2`, `phi_rad_s`."""
    dof, _, unit = name.partition("_")
    if dof not in DOFS or unit not in SERIES_ORDERS or (dof == "phi") != unit.startswith("rad"):
        return None
    return dof, SERIES_ORDERS[unit]


def averaged_period(t: np.ndarray, y: np.ndarray, period: float, per: int, periods: int) -> np.ndarray:
    """The mean of `periods` whole periods of y(t), on `per` equally spaced phases."""
    grid = t[0] + np.arange(periods * per) * (period / per)
    return np.interp(grid, t, y).reshape(periods, per).mean(axis=0)


def displacement_period(y: np.ndarray, order: int, omega: float) -> np.ndarray:
    """A velocity (order 1) or acceleration (2) period integrated harmonic by harmonic (mean dropped)."""
    if order == 0:
        return y
    Y = np.fft.rfft(y)
    k = np.arange(Y.size)
    Y[0] = 0.0
    Y[1:] /= (1j * k[1:] * omega) ** order
    return np.fft.irfft(Y, n=y.size)


def _series_table(header: list[str], records: list[dict[str, str]]) -> np.ndarray:
    table = np.array([[cell_number(r.get(h), h, i) for h in header] for i, r in enumerate(records, start=1)])
    if table.shape[0] < 2:
        raise MeasurementError("a time series needs at least two samples")
    steps = np.diff(table[:, 0])
    if (steps <= 0).any():
        raise MeasurementError("time does not increase", int(np.argmax(steps <= 0)) + 2, "t_s")
    return table


def _series_columns(header: list[str]) -> dict[str, tuple[str, int]]:
    if "t_s" not in header:
        raise MeasurementError("missing from the header", None, "t_s")
    signals: dict[str, tuple[str, int]] = {}
    for h in (h for h in header if h != "t_s"):
        parsed = series_column(h)
        if parsed is None:
            raise MeasurementError("unknown column; signals are <dof>_m, <dof>_m_s, <dof>_m_s2 "
                                   "(phi_rad, phi_rad_s, phi_rad_s2)", None, h)
        if any(d == parsed[0] for d, _ in signals.values()):
            raise MeasurementError(f"a second signal of {parsed[0]}; give one per DOF", None, h)
        signals[h] = parsed
    if not signals:
        raise MeasurementError("no signal column besides t_s")
    return signals


def reduce_time_series(data: bytes | str, speed_rpm: float, condition: str, name: str) -> Measurements:
    """Rows from one time series (`t_s` and signals, one speed and condition).

    Whole periods at the running frequency are averaged; MODEL.md s.0 item 9's statistics of the
    averaged period give amplitude, offset, max and min of a displacement; a velocity or acceleration
    is integrated harmonic by harmonic, which gives its displacement amplitude (the offset is lost).
    """
    speed, (lo, hi) = cell_number(speed_rpm, "speed_rpm", None), field_range("speed_rpm")
    if not lo <= speed <= hi:
        raise MeasurementError(f"{speed:g} is outside the valid range [{lo:g}, {hi:g}]", None, "speed_rpm")
    if condition not in CONDITIONS:
        raise MeasurementError(f"unknown condition {condition!r}; one of {', '.join(CONDITIONS)}", None, "condition")
    omega, text = rpm_to_rad_s(speed), decode_upload(data)
    header, records = csv_records(text)
    signals = _series_columns(header)
    table = _series_table(header, records)
    t, period = table[:, 0], 2 * math.pi / omega
    periods = int(math.floor((t[-1] - t[0]) / period + 1e-9))
    native = period / float(np.median(np.diff(t)))
    if periods < 1:
        raise MeasurementError(f"the record spans {t[-1] - t[0]:.4g} s, less than one period "
                               f"({period:.4g} s at {speed:g} rpm)", None, "t_s")
    if native < MIN_SAMPLES_PER_PERIOD:
        raise MeasurementError(f"{native:.1f} samples per period; at least {MIN_SAMPLES_PER_PERIOD} are needed",
                               None, "t_s")
    per = int(min(round(native), MAX_SAMPLES_PER_PERIOD))
    out = []
    for column, (dof, order) in signals.items():
        y = averaged_period(t, table[:, header.index(column)], period, per, periods)
        q = displacement_period(y, order, omega)
        unit, scale = dof_unit(dof), dof_factor(dof)
        how = f"{name}: {periods} periods of {column} averaged"
        figures = {"amplitude": (q.max() - q.min()) / 2}
        if order == 0:
            figures.update(offset=q.mean(), max=q.max(), min=q.min())
        else:
            how += ", integrated harmonic by harmonic"
        out += [{"speed_rpm": speed, "quantity": f"{dof}_{kind}", "condition": condition, "value": float(v * scale),
                 "unit": unit, "note": how} for kind, v in figures.items()]
    return measurements_from_records(name, out)
