"""Measurements of a running machine, one measured figure per row (calibration input).

A row is `speed_rpm, quantity, condition, value, unit[, sigma][, note]`:

- quantity: `x1_amplitude` ... `phi_amplitude` (0-peak, (max - min)/2 as MODEL.md s.0 item 9),
  `*_amplitude_rms` (RMS, x√2 to 0-peak), `*_stroke` (peak to peak), `*_offset` (mean), `*_max`,
  `*_min`, `*_change`, `Fx_max_over_P`, `Fy_max_over_P`, `natural_frequency_1..5` (ascending) or
  `natural_frequency_<dof>` (the mode that DOF dominates);
- condition: `with_impact` (loaded, the model with impact), `without_impact` (the loaded model without
  its impact force), `empty` (material mass 0). `_change` rows: `without_impact` is the paper's change
  (with / without impact - 1), `empty` the measured one (loaded with impact / empty - 1);
- unit: lengths `m, mm, um`, angles `rad, mrad`, ratios `-, %`, frequencies `Hz, rpm`; amplitudes and
  strokes of x, y DOFs also as velocity `mm/s` or acceleration `m/s2`, `g`, converted at the row's speed
  by ω or ω² (first-harmonic approximation);
- sigma: standard uncertainty in the row's unit (default 2 % of |value|, at least 1e-6 of the unit).

Point quantities of a recording's sensors (`<sensor>_stroke`, `<sensor>_angle`, `<sensor>_x_amplitude`,
`<sensor>_y_amplitude`: the orbit at the sensor, core.orbit_shape) need the data set's `points`, the
sensors' frame and position; strokes and amplitudes in length units, angles in `deg` or `rad`.

Every value is converted once into SI (m, rad, rad/s, fractions) here; the calibration compares SI.
Time-series files are reduced to rows by `core.time_series.reduce_time_series`.
"""

from __future__ import annotations

import csv
import io
import itertools
import json
import math
import re
import sys
from dataclasses import asdict, dataclass
from importlib import resources
from typing import Any, Iterable

from .matrices import DOFS
from .presentation import DOF_SI_UNIT
from .scenario import field_range
from .si import G_M_S2, rpm_to_rad_s

MAX_UPLOAD_BYTES = 8 * 1024 * 1024  # a measurement or time-series file; larger uploads are refused
DEFAULT_RELATIVE_SIGMA = 0.02
MIN_RELATIVE_SIGMA, MIN_SIGMA = 1e-6, 1e-12  # a smaller sigma (in the row's unit) is refused
MAX_NOTE_CHARS = 500  # a longer note is cut to this (with a warning), not refused
# a number cell as text: plain ASCII decimal or scientific notation (no "4_5", no other scripts' digits)
NUMBER_TEXT = re.compile(r"[+-]?(\d+\.?\d*|\.\d+)([eE][+-]?\d+)?|[+-]?(inf|infinity|nan)", re.IGNORECASE | re.ASCII)
# stripped from notes: control characters and the bidirectional overrides and isolates (U+202A-E, U+2066-9)
HIDDEN_CHARACTERS = re.compile("[\x00-\x08\x0b-\x1f\x7f\u202a-\u202e\u2066-\u2069]")
MIN_SIGMA_OF_UNIT = 1e-6
REQUIRED_COLUMNS = ("speed_rpm", "quantity", "condition", "value", "unit")
OPTIONAL_COLUMNS = ("sigma", "note")
CONDITIONS = ("with_impact", "without_impact", "empty")
MOTION_KINDS = ("amplitude", "stroke", "offset", "max", "min", "change")
FORCE_RATIOS = ("Fx_max_over_P", "Fy_max_over_P")
POINT_FIGURES = ("x_amplitude", "y_amplitude", "stroke", "angle")  # of a sensor's orbit (longest suffix first)
POINT_ANGLE_UNITS = {"deg": math.pi / 180, "rad": 1.0}
BUILTIN_DATASETS = {"paper-section4": "data/paper-section4.json"}
FIRST_HARMONIC_NOTE = ("velocity and acceleration amplitudes are converted to displacement at the row's "
                       "speed by ω or ω² (first-harmonic approximation)")

LENGTH_UNITS = {"m": 1.0, "mm": 1e-3, "um": 1e-6}
ANGLE_UNITS = {"rad": 1.0, "mrad": 1e-3}
RATIO_UNITS = {"-": 1.0, "%": 0.01}
FREQUENCY_UNITS = {"Hz": 2 * math.pi, "rpm": 2 * math.pi / 60}  # to rad/s
VELOCITY_UNITS = {"mm/s": 1e-3}  # m/s, divided by ω
ACCELERATION_UNITS = {"m/s2": 1.0, "g": G_M_S2}  # m/s², divided by ω²
SERIES_ORDERS = {"m": 0, "m_s": 1, "m_s2": 2, "rad": 0, "rad_s": 1, "rad_s2": 2}  # a time series' signal units: the time derivative (core.time_series)


class MeasurementError(ValueError):
    """A measurement file refused: which row (1-based data row), which column, why."""

    def __init__(self, reason: str, row: int | None = None, column: str | None = None):
        self.reason, self.row, self.column = reason, row, column
        where = ", ".join(p for p in (f"row {row}" if row else "", f"column {column}" if column else "") if p)
        super().__init__(f"{where}: {reason}" if where else reason)

    def to_dict(self) -> dict[str, Any]:
        return {"row": self.row, "column": self.column, "reason": self.reason}


class MeasurementProblems(MeasurementError):
    """A file refused for bad rows: every bad row's problem (one per row), the first one as the message."""

    def __init__(self, problems: list[MeasurementError]):
        self.problems = problems
        first, n = str(problems[0]), len(problems)
        super().__init__(f"{n} bad rows (the first: {first})" if n > 1 else first)
        self.reason, self.row, self.column = problems[0].reason, problems[0].row, problems[0].column

    def to_dicts(self) -> list[dict[str, Any]]:
        return [p.to_dict() for p in self.problems]


@dataclass(frozen=True)
class Quantity:
    """A parsed quantity name: kind (amplitude, ..., force_ratio, natural_frequency) and its DOF or mode."""

    name: str
    kind: str
    dof: str | None = None
    mode: int | None = None  # ascending index 0..4 of natural_frequency_<n>
    rms: bool = False
    sensor: str | None = None  # a point quantity's sensor (kind "point", `figure` one of POINT_FIGURES)
    figure: str | None = None

    @property
    def key(self) -> str:
        """The figure measured, whatever its form: rms and stroke rows are amplitudes (for duplicates)."""
        if self.kind in ("force_ratio", "natural_frequency", "point"):
            return self.name
        return f"{self.dof}_{'amplitude' if self.kind == 'stroke' else self.kind}"


def parse_quantity(name: str) -> Quantity | None:
    """The quantity a row's name denotes, or None if it is not one."""
    if name in FORCE_RATIOS:
        return Quantity(name, "force_ratio")
    if name.startswith("natural_frequency_"):
        tail = name.removeprefix("natural_frequency_")
        if tail in DOFS:
            return Quantity(name, "natural_frequency", dof=tail)
        if tail in ("1", "2", "3", "4", "5"):
            return Quantity(name, "natural_frequency", mode=int(tail) - 1)
        return None
    base, rms = (name.removesuffix("_rms"), True) if name.endswith("_rms") else (name, False)
    dof, _, kind = base.partition("_")
    if dof not in DOFS or kind not in MOTION_KINDS or (rms and kind != "amplitude"):
        return None if dof in DOFS or rms else parse_point_quantity(name)
    return Quantity(name, kind, dof=dof, rms=rms)


def parse_point_quantity(name: str) -> Quantity | None:
    """`<sensor>_<figure>` of a recording's sensor, or None."""
    for figure in POINT_FIGURES:
        sensor = name.removesuffix(f"_{figure}")
        if sensor != name and sensor and sensor[0].isalpha() and sensor.replace("_", "").isalnum():
            return Quantity(name, "point", sensor=sensor, figure=figure)
    return None


def units_of(q: Quantity) -> tuple[str, ...]:
    """The units a quantity may be given in."""
    if q.kind in ("change", "force_ratio"):
        return tuple(RATIO_UNITS)
    if q.kind == "natural_frequency":
        return tuple(FREQUENCY_UNITS)
    if q.kind == "point":
        return tuple(POINT_ANGLE_UNITS) if q.figure == "angle" else tuple(LENGTH_UNITS)
    if q.dof == "phi":
        return tuple(ANGLE_UNITS)
    dynamic = tuple(VELOCITY_UNITS) + tuple(ACCELERATION_UNITS) if q.kind in ("amplitude", "stroke") else ()
    return tuple(LENGTH_UNITS) + dynamic


def to_si_factor(q: Quantity, unit: str, omega: float) -> float:
    """SI value = row value × this factor (m, rad, rad/s or a fraction; rms to 0-peak)."""
    rms = math.sqrt(2.0) if q.rms else 1.0
    for table, power in ((LENGTH_UNITS, 0), (ANGLE_UNITS, 0), (POINT_ANGLE_UNITS, 0), (RATIO_UNITS, 0),
                         (FREQUENCY_UNITS, 0), (VELOCITY_UNITS, 1), (ACCELERATION_UNITS, 2)):
        if unit in table:
            return rms * table[unit] / omega**power
    raise KeyError(unit)


def check_condition(q: Quantity, condition: str) -> str | None:
    """Why a quantity cannot be measured in a condition, or None."""
    if q.kind == "change" and condition == "with_impact":
        return ("a _change row takes condition without_impact (with / without impact - 1) "
                "or empty (loaded with impact / empty - 1)")
    if q.kind == "force_ratio" and condition != "with_impact":
        return f"{q.name} exists only with condition with_impact"
    return None


@dataclass(frozen=True)
class Measurement:
    """One validated row; `value_si`, `sigma_si` in SI (see `to_si_factor`)."""

    row: int
    speed_rpm: float
    quantity: str
    condition: str
    value: float
    unit: str
    sigma: float
    note: str = ""

    @property
    def parsed(self) -> Quantity:
        q = parse_quantity(self.quantity)
        assert q is not None  # validated on construction by `measurement_from_cells`
        return q

    @property
    def omega(self) -> float:
        return rpm_to_rad_s(self.speed_rpm)

    @property
    def factor(self) -> float:
        return to_si_factor(self.parsed, self.unit, self.omega)

    @property
    def first_harmonic(self) -> bool:
        """Converted from a velocity or an acceleration (first-harmonic approximation)."""
        return self.unit in VELOCITY_UNITS or self.unit in ACCELERATION_UNITS

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)

    def preview(self) -> dict[str, Any]:
        """The row as parsed: its SI value and uncertainty and how they were converted."""
        q = self.parsed
        si_unit = {"change": "-", "force_ratio": "-", "natural_frequency": "rad/s"}.get(
            q.kind, "rad" if q.figure == "angle" else DOF_SI_UNIT.get(q.dof, "m"))
        return {**self.to_dict(), "value_si": self.value * self.factor, "sigma_si": self.sigma * self.factor,
                "unit_si": si_unit, "first_harmonic": self.first_harmonic}


@dataclass(frozen=True)
class Measurements:
    """A named, validated data set."""

    name: str
    rows: tuple[Measurement, ...]
    points: tuple[dict[str, Any], ...] = ()  # sensors of point quantities: {name, frame, x_m, y_m}
    warnings: tuple[str, ...] = ()  # what was changed on reading (not part of the data set's identity)

    def to_dict(self) -> dict[str, Any]:
        out = {"name": self.name, "rows": [r.to_dict() for r in self.rows]}
        return {**out, "points": [dict(p) for p in self.points]} if self.points else out

    def point(self, sensor: str) -> dict[str, Any]:
        return next(p for p in self.points if p["name"] == sensor)

    def preview(self) -> dict[str, Any]:
        notes = [FIRST_HARMONIC_NOTE] if any(r.first_harmonic for r in self.rows) else []
        notes += list(self.warnings)
        return {"name": self.name, "rows": [r.preview() for r in self.rows], "notes": notes}

    def combined(self, other: "Measurements") -> "Measurements":
        """Both data sets as one (rows renumbered), refused if a figure is measured twice."""
        cells = [{k: v for k, v in r.to_dict().items() if k != "row"} for r in self.rows + other.rows]
        points = {p["name"]: p for p in self.points + other.points}
        return measurements_from_records(f"{self.name} + {other.name}", cells, tuple(points.values()))


def cell_number(cell: Any, column: str, row: int | None) -> float:
    if isinstance(cell, bool) or cell is None or (isinstance(cell, str) and not cell.strip()):
        raise MeasurementError("empty" if cell in (None, "") else f"{cell!r} is not a number", row, column)
    if isinstance(cell, str) and not NUMBER_TEXT.fullmatch(cell.strip()):
        raise MeasurementError(f"{cell!r} is not a number (plain decimal or scientific notation)", row, column)
    try:
        x = float(cell)
    except (TypeError, ValueError):
        raise MeasurementError(f"{cell!r} is not a number", row, column) from None
    if not math.isfinite(x):
        raise MeasurementError(f"{cell!r} is not a finite number", row, column)
    return x


def _text(cell: Any, column: str, row: int) -> str:
    if not isinstance(cell, str) or not cell.strip():
        raise MeasurementError("empty" if cell in (None, "") else f"{cell!r} is not text", row, column)
    return cell.strip()


def measurement_from_cells(cells: dict[str, Any], row: int) -> Measurement:
    """One row validated: every cell, the unit against the quantity, the quantity against the condition."""
    lo, hi = field_range("speed_rpm")
    speed = cell_number(cells.get("speed_rpm"), "speed_rpm", row)
    if not lo <= speed <= hi:
        raise MeasurementError(f"{speed:g} is outside the valid range [{lo:g}, {hi:g}]", row, "speed_rpm")
    name = _text(cells.get("quantity"), "quantity", row)
    q = parse_quantity(name)
    if q is None:
        raise MeasurementError(f"unknown quantity {name!r}", row, "quantity")
    condition = _text(cells.get("condition"), "condition", row)
    if condition not in CONDITIONS:
        raise MeasurementError(f"unknown condition {condition!r}; one of {', '.join(CONDITIONS)}", row, "condition")
    if (why := check_condition(q, condition)) is not None:
        raise MeasurementError(why, row, "condition")
    value = cell_number(cells.get("value"), "value", row)
    unit = _text(cells.get("unit"), "unit", row)
    if unit not in units_of(q):
        raise MeasurementError(f"{unit!r} does not fit {name}; use one of {', '.join(units_of(q))}", row, "unit")
    sigma_cell = cells.get("sigma")
    if sigma_cell is None or (isinstance(sigma_cell, str) and not sigma_cell.strip()):
        sigma = max(DEFAULT_RELATIVE_SIGMA * abs(value), MIN_SIGMA_OF_UNIT)
    else:
        sigma = cell_number(sigma_cell, "sigma", row)
        if sigma <= 0:
            raise MeasurementError(f"{sigma:g} is not positive", row, "sigma")
        if sigma < max(MIN_RELATIVE_SIGMA * abs(value), MIN_SIGMA):
            raise MeasurementError(f"{sigma:g} is below {MIN_RELATIVE_SIGMA:g} of the value and at least "
                                   f"{MIN_SIGMA:g} (χ² would overflow)", row, "sigma")
    return Measurement(row, speed, name, condition, value, unit, sigma, clean_note(cells.get("note")))


def clean_note(cell: Any) -> str:
    """A row's note: control and bidirectional-override characters removed, at most MAX_NOTE_CHARS."""
    return HIDDEN_CHARACTERS.sub("", str(cell or "")).strip()[:MAX_NOTE_CHARS]


def _figure_key(m: Measurement) -> tuple:
    """Rows measuring the same figure (natural frequencies: loaded is loaded, with or without impact)."""
    q = m.parsed
    condition = m.condition
    if q.kind == "natural_frequency":
        condition = "empty" if condition == "empty" else "loaded"
        return (q.key, condition)
    return (round(m.speed_rpm, 9), q.key, condition)


def _record(cells: Any, i: int, points: tuple[dict[str, Any], ...], seen: dict) -> Measurement:
    """Data row i validated (MeasurementError naming its column otherwise)."""
    if not isinstance(cells, dict):
        raise MeasurementError("not an object with the row's columns", i)
    unknown = sorted(set(cells) - set(REQUIRED_COLUMNS) - set(OPTIONAL_COLUMNS))
    if unknown:
        raise MeasurementError(f"unknown column; the columns are {', '.join(REQUIRED_COLUMNS + OPTIONAL_COLUMNS)}",
                               i, unknown[0])
    for column in REQUIRED_COLUMNS:
        if column not in cells:
            raise MeasurementError("missing", i, column)
    m = measurement_from_cells(cells, i)
    if m.parsed.kind == "point" and m.parsed.sensor not in {p["name"] for p in points}:
        raise MeasurementError(f"sensor {m.parsed.sensor!r} is not in the sensor map"
                               if points else "a point quantity needs the recording's sensor map", i, "quantity")
    key = _figure_key(m)
    if key in seen:
        raise MeasurementError(f"duplicate of row {seen[key]} (the same figure, speed and condition)", i, "quantity")
    return m


def measurements_from_records(name: str, records: Iterable[dict[str, Any]],
                              points: tuple[dict[str, Any], ...] = ()) -> Measurements:
    """Validated rows from dicts keyed by column name (a JSON upload, or parsed CSV cells); a point
    quantity's sensor must be one of `points`."""
    rows, seen, cut, problems = [], {}, [], []
    for i, cells in enumerate(records, start=1):
        try:
            m = _record(cells, i, points, seen)
        except MeasurementError as exc:  # every bad row is reported, not only the first
            problems.append(exc)
            continue
        seen[_figure_key(m)] = i
        rows.append(m)
        if len(HIDDEN_CHARACTERS.sub("", str(cells.get("note") or "")).strip()) > MAX_NOTE_CHARS:
            cut.append(i)
    if problems:
        raise MeasurementProblems(problems)
    if not rows:
        raise MeasurementError("no data rows")
    warnings = (f"notes longer than {MAX_NOTE_CHARS} characters were truncated (rows "
                f"{', '.join(map(str, cut[:20]))}{', ...' if len(cut) > 20 else ''})",) if cut else ()
    return Measurements(name, tuple(rows), tuple(points), warnings)


def decode_upload(data: bytes | str) -> str:
    """The text of an upload: at most MAX_UPLOAD_BYTES, UTF-8 (a byte-order mark is allowed), not empty."""
    raw = data.encode("utf-8") if isinstance(data, str) else data
    if len(raw) > MAX_UPLOAD_BYTES:
        raise MeasurementError(f"the file has {len(raw)} bytes, more than the limit of {MAX_UPLOAD_BYTES} bytes")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise MeasurementError(f"not UTF-8 text (byte 0x{raw[exc.start]:02x} at offset {exc.start}); "
                               "save the file as UTF-8") from None
    if not text.strip():
        raise MeasurementError("the file is empty")
    return text


def csv_records(text: str) -> tuple[list[str], list[dict[str, str]]]:
    """(header, rows as dicts) of CSV text; blank lines and lines starting with '#' are skipped."""
    lines = [line for line in text.splitlines() if line.strip() and not line.lstrip().startswith("#")]
    if not lines:
        raise MeasurementError("the file is empty")
    reader = csv.reader(io.StringIO("\n".join(lines)))
    header = [h.strip() for h in _csv_row(reader, None)]
    if len(set(header)) != len(header):
        dup = next(h for h in header if header.count(h) > 1)
        raise MeasurementError("appears twice in the header", None, dup)
    records = []
    for i in itertools.count(1):
        cells = _csv_row(reader, i)
        if cells is None:
            break
        if len(cells) > len(header):
            raise MeasurementError(f"{len(cells)} cells for {len(header)} columns", i)
        records.append(dict(zip(header, (c.strip() for c in cells))))
    return header, records


MAX_POINTS = 16


def points_of(doc: Any) -> tuple[dict[str, Any], ...]:
    """The sensors of point quantities ({"points": [{name, frame, x_m, y_m}]} of a JSON upload), checked."""
    if doc is None:
        return ()
    if not isinstance(doc, list) or len(doc) > MAX_POINTS:
        raise MeasurementError(f"a list of at most {MAX_POINTS} sensors {{name, frame, x_m, y_m}}", None, "points")
    out = []
    for i, p in enumerate(doc):
        where = f"points[{i}]"
        if not isinstance(p, dict) or set(p) != {"name", "frame", "x_m", "y_m"}:
            raise MeasurementError("a sensor is {name, frame, x_m, y_m}", None, where)
        if parse_point_quantity(f"{p['name']}_stroke") is None if isinstance(p["name"], str) else True:
            raise MeasurementError(f"{p['name']!r} is not a sensor name (letters, digits, _)", None, f"{where}.name")
        if p["frame"] not in ("main", "floating"):
            raise MeasurementError(f"{p['frame']!r}: main or floating", None, f"{where}.frame")
        out.append({"name": p["name"], "frame": p["frame"],
                    "x_m": cell_number(p["x_m"], f"{where}.x_m", None), "y_m": cell_number(p["y_m"], f"{where}.y_m", None)})
    return tuple(out)


def _csv_row(reader: Any, row: int | None) -> list[str] | None:
    """The next row of a CSV reader (None at the end); a malformed one, such as a cell longer than the
    csv module's field limit, is refused naming the row (None: the header)."""
    try:
        return next(reader, None)
    except csv.Error as exc:
        raise MeasurementError(f"not valid CSV ({exc}; a cell may hold at most {csv.field_size_limit()} "
                               "characters)", row) from None


def parse_measurements(data: bytes | str, name: str, fmt: str = "csv") -> Measurements:
    """A measurement upload (`fmt` csv, or json: a list of rows or {"rows": [...]}) validated."""
    text = decode_upload(data)
    if fmt == "json":
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as exc:
            raise MeasurementError(f"not JSON: {exc.msg} at line {exc.lineno}") from None
        except RecursionError:
            raise MeasurementError(f"JSON nested deeper than {sys.getrecursionlimit()} levels "
                                   "(measurement rows need 3: a list of row objects)") from None
        records = doc.get("rows") if isinstance(doc, dict) else doc
        if not isinstance(records, list):
            raise MeasurementError('JSON measurements are a list of rows or {"rows": [...]}')
        points = points_of(doc.get("points") if isinstance(doc, dict) else None)
        return measurements_from_records(name, records, points)
    header, records = csv_records(text)
    missing = [c for c in REQUIRED_COLUMNS if c not in header]
    if missing:
        raise MeasurementError(f"missing from the header ({', '.join(header)})", None, missing[0])
    return measurements_from_records(name, records)


def schema() -> dict[str, Any]:
    """What a measurement file may hold, for the API's schema (one source for the dashboard)."""
    return {
        "columns": {"required": list(REQUIRED_COLUMNS), "optional": list(OPTIONAL_COLUMNS)},
        "conditions": list(CONDITIONS),
        "quantities": [f"<dof>_{k}" for k in MOTION_KINDS] + ["<dof>_amplitude_rms", *FORCE_RATIOS,
                                                             "natural_frequency_<1-5>", "natural_frequency_<dof>"]
        + [f"<sensor>_{f}" for f in POINT_FIGURES],
        "dofs": list(DOFS),
        "units": {"length": list(LENGTH_UNITS), "angle": list(ANGLE_UNITS), "ratio": list(RATIO_UNITS),
                  "frequency": list(FREQUENCY_UNITS), "velocity": list(VELOCITY_UNITS),
                  "acceleration": list(ACCELERATION_UNITS)},
        "time_series_signals": ["t_s"] + [f"<dof>_{u}" for u in SERIES_ORDERS],
        "default_relative_sigma": DEFAULT_RELATIVE_SIGMA,
        "max_upload_bytes": MAX_UPLOAD_BYTES,
        "builtin_datasets": list(BUILTIN_DATASETS),
        "notes": [FIRST_HARMONIC_NOTE],
    }


def builtin_dataset(name: str) -> Measurements:
    """A shipped data set by name (see BUILTIN_DATASETS)."""
    text = resources.files("flipflow.core").joinpath(BUILTIN_DATASETS[name]).read_text(encoding="utf-8")
    return parse_measurements(text, name, "json")


def builtin_dataset_info(name: str) -> dict[str, Any]:
    """Title, description and the suggested fit ({field: [min, max]}, with its note) of a shipped data set."""
    doc = json.loads(resources.files("flipflow.core").joinpath(BUILTIN_DATASETS[name]).read_text(encoding="utf-8"))
    return {"name": name, "title": doc["title"], "description": doc["description"],
            "fit": {k: tuple(v) for k, v in doc.get("fit", {}).items()}, "fit_note": doc.get("fit_note", "")}
