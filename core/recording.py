"""A recording from the machine itself: accelerometer (or velocity, displacement) channels and the map
that says where each sensor sits (issue: measurements → orbits → model overlay → calibration).

A recording is CSV or NDJSON with `time_s` and one column per channel. The sensor map (JSON)
names per sensor its frame (`main` or `floating`), its position on that frame (`x_m` along the
screen axis from the main frame's centroid, `y_m` normal to it), its two channels, their axes
(`screen`: x along, y normal to the deck; `world`: horizontal, vertical) and their unit. Every
value is converted once into SI here; every refusal names the row (1-based data row) and the
column. Processing lives in `core.orbits`.
"""

from __future__ import annotations

import hashlib
import io
import json
import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, ValidationError, model_validator

from .matrices import DOFS
from .measurements import NUMBER_TEXT, MeasurementError
from .si import G_M_S2

TIME_COLUMN = "time_s"
# unit -> (time derivative order of the signal, SI factor): the displacement is the order-th integral
CHANNEL_UNITS = {"m/s2": (2, 1.0), "g": (2, G_M_S2), "mm/s": (1, 1e-3), "m/s": (1, 1.0),
                 "mm": (0, 1e-3), "um": (0, 1e-6)}
MIN_SAMPLES = 16
STEP_JITTER = 0.10  # a time step may differ from the median step by this fraction
CLIP_RUN = 3  # this many equal samples at a channel's extreme in a row look like a flat top
CLIP_FRACTION = 0.002  # ... and this fraction of all samples at it


@dataclass(frozen=True)
class RecordingLimits:
    """The largest recording accepted: bytes of text, channels besides time_s, seconds."""

    max_bytes: int
    max_channels: int
    max_duration_s: float

    def to_dict(self) -> dict[str, float]:
        return {"max_bytes": self.max_bytes, "max_channels": self.max_channels, "max_duration_s": self.max_duration_s}


FILE_LIMITS = RecordingLimits(64 * 1024 * 1024, 16, 600.0)  # a file read by the CLI or the library
API_LIMITS = RecordingLimits(24 * 1024 * 1024, 16, 600.0)  # a recording sent to POST /api/measurements
API_BODY_BYTES = 2 * API_LIMITS.max_bytes + 64 * 1024  # its request body: JSON escaping at most doubles the text


class RecordingError(MeasurementError):
    """A recording or sensor map refused: which row (1-based data row), which column or field, why."""


class ChannelPair(BaseModel):
    model_config = ConfigDict(extra="forbid")
    x: str = Field(min_length=1, max_length=64, description="channel along the sensor's x axis")
    y: str = Field(min_length=1, max_length=64, description="channel along the sensor's y axis")


class SensorSpec(BaseModel):
    """One sensor of the map (lengths in m)."""

    model_config = ConfigDict(extra="forbid")
    name: str = Field(min_length=1, max_length=40, pattern=r"^[A-Za-z][A-Za-z0-9_]*$",
                      description="a name for the sensor (letters, digits, _)")
    frame: Literal["main", "floating"] = Field(description="the frame the sensor is bolted to")
    x_m: float = Field(ge=-50, le=50, description="position along the screen axis from the main frame's centroid [m]")
    y_m: float = Field(ge=-50, le=50, description="position normal to the screen axis [m]")
    channels: ChannelPair
    axes: Literal["screen", "world"] = Field(
        "screen", description="screen: x along, y normal to the deck; world: horizontal, vertical")
    unit: Literal["m/s2", "g", "mm/s", "m/s", "mm", "um"] = Field("g", description="unit of both channels")

    @model_validator(mode="after")
    def _name_is_not_a_dof(self) -> "SensorSpec":
        if self.name in DOFS:
            raise ValueError(f"a sensor may not be called {self.name!r}, a coordinate of the model")
        if self.channels.x == self.channels.y:
            raise ValueError(f"channels.x and channels.y are both {self.channels.x!r}")
        return self


class Tachometer(BaseModel):
    model_config = ConfigDict(extra="forbid")
    channel: str = Field(min_length=1, max_length=64, description="the pulse channel")
    pulses_per_revolution: int = Field(1, ge=1, le=360)


class SensorMap(BaseModel):
    """Where each sensor sits; optionally a tachometer channel or a stated speed."""

    model_config = ConfigDict(extra="forbid")
    sensors: list[SensorSpec] = Field(min_length=1, max_length=8)
    tachometer: Tachometer | None = None
    speed_rpm: float | None = Field(None, ge=30, le=3000, description="a stated speed: one segment at it")

    @model_validator(mode="after")
    def _each_name_and_channel_once(self) -> "SensorMap":
        names = [s.name for s in self.sensors]
        for name in names:
            if names.count(name) > 1:
                raise ValueError(f"sensor {name!r} is named twice")
        seen: dict[str, str] = {}
        for s in self.sensors:
            for axis, channel in (("x", s.channels.x), ("y", s.channels.y)):
                if channel in seen:
                    raise ValueError(f"channel {channel!r} is named twice ({seen[channel]} and {s.name}.{axis})")
                seen[channel] = f"{s.name}.{axis}"
        if self.tachometer is not None and self.tachometer.channel in seen:
            raise ValueError(f"channel {self.tachometer.channel!r} is named twice (tachometer and {seen[self.tachometer.channel]})")
        return self

    def channel_names(self) -> list[str]:
        names = [c for s in self.sensors for c in (s.channels.x, s.channels.y)]
        return names + ([self.tachometer.channel] if self.tachometer else [])

    def sensor(self, name: str) -> SensorSpec:
        return next(s for s in self.sensors if s.name == name)


def parse_sensor_map(doc: Any) -> SensorMap:
    """A sensor map from its JSON text or document, refused naming the field (`sensors[1].unit`)."""
    if isinstance(doc, (bytes, str)):
        try:
            doc = json.loads(doc)
        except (json.JSONDecodeError, UnicodeDecodeError) as exc:
            raise RecordingError(f"the sensor map is not JSON: {exc}", None, "sensors") from None
    try:
        return SensorMap.model_validate(doc)
    except ValidationError as exc:
        err = exc.errors()[0]
        where = "".join(f"[{p}]" if isinstance(p, int) else f".{p}" for p in err["loc"]).lstrip(".")
        raise RecordingError(err["msg"].removeprefix("Value error, "), None, where or "sensors") from None


@dataclass(frozen=True)
class Recording:
    """A validated recording: time [s] and each channel's samples in its own unit."""

    name: str
    time_s: np.ndarray
    channels: dict[str, np.ndarray]
    sha256: str
    warnings: tuple[str, ...] = field(default=())

    @property
    def sample_rate_hz(self) -> float:
        return 1.0 / float(np.median(np.diff(self.time_s)))

    @property
    def duration_s(self) -> float:
        return float(self.time_s[-1] - self.time_s[0])

    def summary(self) -> dict[str, Any]:
        return {"name": self.name, "sha256": self.sha256, "samples": int(self.time_s.size),
                "channels": list(self.channels), "sample_rate_hz": self.sample_rate_hz,
                "duration_s": self.duration_s}


def _decoded(data: bytes | str, limits: RecordingLimits) -> tuple[str, str]:
    raw = data.encode("utf-8") if isinstance(data, str) else data
    if len(raw) > limits.max_bytes:
        raise RecordingError(f"the recording has {len(raw)} bytes, more than the limit of {limits.max_bytes} bytes "
                             "(max_bytes)")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise RecordingError(f"not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start})") from None
    if not text.strip():
        raise RecordingError("the recording is empty")
    return text, hashlib.sha256(raw).hexdigest()


def _header_of(names: list[str], limits: RecordingLimits) -> list[str]:
    header = [h.strip().strip('"').strip() for h in names]
    if len(header) == 1 and ";" in header[0]:
        raise RecordingError("the columns are separated by ';'; separate them by ',' (and use '.' for decimals)",
                             None, TIME_COLUMN)
    for h in header:
        if not h:
            raise RecordingError("a column has no name", None, f"column {header.index(h) + 1}")
        if header.count(h) > 1:
            raise RecordingError("the channel is named twice in the header", None, h)
    if TIME_COLUMN not in header:
        raise RecordingError("missing from the header", None, TIME_COLUMN)
    if len(header) - 1 > limits.max_channels:
        raise RecordingError(f"{len(header) - 1} channels, more than the limit of {limits.max_channels} (max_channels)")
    return header


def _bad_cell(lines: list[str], header: list[str]) -> RecordingError:
    """The first cell that is not a finite number (slow path, only after the fast parser failed)."""
    for row, line in enumerate(lines, start=1):
        cells = line.split(",")
        if len(cells) != len(header):
            return RecordingError(f"{len(cells)} cells for {len(header)} columns", row)
        for column, cell in zip(header, cells):
            if not NUMBER_TEXT.fullmatch(cell.strip()):  # plain ASCII decimal or scientific, as numpy reads
                return RecordingError(f"{cell.strip()!r} is not a number" if cell.strip() else "empty", row, column)
            value = float(cell)
            if not math.isfinite(value):
                return RecordingError(f"{cell.strip()!r} is not a finite number", row, column)
    return RecordingError("cannot be read as numbers")


def _csv_table(text: str, limits: RecordingLimits) -> tuple[list[str], np.ndarray]:
    lines = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    header = _header_of(lines[0].split(","), limits)
    body = lines[1:]
    try:
        table = np.loadtxt(io.StringIO("\n".join(body)), delimiter=",", ndmin=2, dtype=float)
    except ValueError:
        raise _bad_cell(body, header) from None
    if table.shape[0] and table.shape[1] != len(header):
        raise _bad_cell(body, header)
    return header, table


def _ndjson_table(text: str, limits: RecordingLimits) -> tuple[list[str], np.ndarray]:
    header: list[str] | None = None
    rows = []
    for row, line in enumerate((ln for ln in text.splitlines() if ln.strip()), start=1):
        try:
            doc = json.loads(line)
        except json.JSONDecodeError as exc:
            raise RecordingError(f"not JSON: {exc.msg}", row) from None
        except RecursionError:
            raise RecordingError("nested too deeply (a row is one flat object of channel values)", row) from None
        if not isinstance(doc, dict):
            raise RecordingError("not an object of channel values", row)
        header = header or _header_of(list(doc), limits)
        missing = [h for h in header if h not in doc] or [h for h in doc if h not in header]
        if missing:
            raise RecordingError("missing" if missing[0] in header else "not in the first row", row, missing[0])
        values = []
        for h in header:
            v = doc[h]
            if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
                raise RecordingError(f"{v!r} is not a finite number", row, h)
            values.append(float(v))
        rows.append(values)
    return header or [], np.array(rows, dtype=float).reshape(len(rows), len(header or []))


def _check_finite(header: list[str], table: np.ndarray) -> None:
    bad = np.argwhere(~np.isfinite(table))
    if bad.size:
        row, col = bad[0]
        raise RecordingError(f"{table[row, col]} is not a finite number", int(row) + 1, header[col])


def _check_time(t: np.ndarray, limits: RecordingLimits) -> None:
    if t.size < MIN_SAMPLES:
        raise RecordingError(f"{t.size} samples; at least {MIN_SAMPLES} are needed", None, TIME_COLUMN)
    steps = np.diff(t)
    if (steps == 0).any():
        row = int(np.argmax(steps == 0)) + 2
        raise RecordingError(f"time {t[row - 1]:.9g} s is duplicated (the same as row {row - 1})", row, TIME_COLUMN)
    if (steps < 0).any():
        row = int(np.argmax(steps < 0)) + 2
        raise RecordingError(f"time goes back from {t[row - 2]:.9g} s to {t[row - 1]:.9g} s", row, TIME_COLUMN)
    median = float(np.median(steps))
    uneven = np.abs(steps - median) > STEP_JITTER * median
    if uneven.any():
        row = int(np.argmax(uneven)) + 2
        raise RecordingError(f"the time step {steps[row - 2]:.6g} s differs from the usual {median:.6g} s "
                             f"by more than {STEP_JITTER:.0%} (a gap or uneven sampling)", row, TIME_COLUMN)
    if t[-1] - t[0] > limits.max_duration_s:
        raise RecordingError(f"the recording spans {t[-1] - t[0]:.6g} s, more than the limit of "
                             f"{limits.max_duration_s:g} s (max_duration_s)", None, TIME_COLUMN)


def clipping_warnings(channels: dict[str, np.ndarray]) -> list[str]:
    """A warning for every channel that sits at its own extreme on a run of samples (a flat top)."""
    out = []
    for name, y in channels.items():
        for label, extreme in (("maximum", y.max()), ("minimum", y.min())):
            at = y == extreme
            runs = np.convolve(at.astype(int), np.ones(CLIP_RUN, dtype=int), "valid") == CLIP_RUN
            if runs.any() and at.mean() >= CLIP_FRACTION:
                out.append(f"channel {name} is flat at its {label} {extreme:.6g} on {int(at.sum())} samples from row "
                           f"{int(np.argmax(runs)) + 1}: the sensor or its amplifier may clip")
    return out


def parse_recording(data: bytes | str, name: str, sensors: SensorMap, fmt: str = "csv",
                    limits: RecordingLimits = FILE_LIMITS) -> Recording:
    """A recording validated against its sensor map: every channel the map names is present once,
    time increases evenly, every cell is a finite number; clipping is a warning."""
    text, digest = _decoded(data, limits)
    if fmt not in ("csv", "ndjson"):
        raise RecordingError(f"unknown format {fmt!r}; csv or ndjson", None, "format")
    header, table = (_ndjson_table if fmt == "ndjson" else _csv_table)(text, limits)
    _check_finite(header, table)
    for channel in sensors.channel_names():
        if channel not in header:
            raise RecordingError(f"named by the sensor map but not in the recording ({', '.join(header)})", None, channel)
    t = table[:, header.index(TIME_COLUMN)]
    _check_time(t, limits)
    channels = {h: np.ascontiguousarray(table[:, i]) for i, h in enumerate(header) if h in sensors.channel_names()}
    signals = {k: v for k, v in channels.items() if not (sensors.tachometer and k == sensors.tachometer.channel)}
    return Recording(name, np.ascontiguousarray(t), channels, digest, tuple(clipping_warnings(signals)))


def recording_format(path_or_name: str) -> str:
    """ndjson for .ndjson / .jsonl names, csv otherwise."""
    return "ndjson" if path_or_name.lower().endswith((".ndjson", ".jsonl")) else "csv"


def read_recording_file(path: str, sensors: SensorMap, limits: RecordingLimits = FILE_LIMITS) -> Recording:
    """A recording file read (at most the byte limit + 1, so the limit is named) and validated."""
    from pathlib import Path
    with open(path, "rb") as fh:
        data = fh.read(limits.max_bytes + 1)
    return parse_recording(data, Path(path).name, sensors, recording_format(path), limits)


def schema() -> dict[str, Any]:
    """What a recording and its sensor map may hold (GET /api/schema's `recordings`)."""
    return {"time_column": TIME_COLUMN, "formats": ["csv", "ndjson"], "units": list(CHANNEL_UNITS),
            "frames": ["main", "floating"], "axes": ["screen", "world"],
            "limits": {"file": FILE_LIMITS.to_dict(), "api": API_LIMITS.to_dict()},
            "sensor_map": SensorMap.model_json_schema()}
