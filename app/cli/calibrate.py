"""`flipflow calibrate`: fit scenario fields to measurements of a running machine (core.calibration).

    flipflow calibrate DATA --preset NAME --fit FIELD[=MIN:MAX] ... [--starts N] [--json]
    flipflow calibrate paper-section4 --preset paper-printed --suggested-fit
    flipflow calibrate --recording REC.csv --sensors MAP.json --fit FIELD ...

DATA is a measurement CSV or JSON file, or a built-in data set (paper-section4); `--series
FILE=SPEED_RPM:CONDITION` adds the rows of a time series. Bad input raises ValueError, which
`app.cli.commands.main` prints as one line and exits 2 with.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any, Sequence

from flipflow.core.calibration import (DEFAULT_SEED, DEFAULT_STARTS, DEFAULT_TIME_BUDGET_S, CalibrationResult, calibrate,
                              fit_field)
from flipflow.core.measurements import (BUILTIN_DATASETS, CONDITIONS, MAX_UPLOAD_BYTES, Measurement, Measurements,
                                        MeasurementError, builtin_dataset, builtin_dataset_info, parse_measurements)
from flipflow.core.time_series import reduce_time_series
from flipflow.core.recording_rows import recording_rows
from flipflow.core.scenario import Scenario, default_preset_name, presets, resolve

from ..measurements.view import process_file, read_sensor_map_file


def read_upload(path: str) -> bytes:
    """At most MAX_UPLOAD_BYTES + 1 bytes of a file (the limit is checked when it is decoded)."""
    with open(path, "rb") as fh:
        return fh.read(MAX_UPLOAD_BYTES + 1)


def load_data(data: str | None, series: list[str], recording: Measurements | None = None) -> Measurements:
    """The measurement file or built-in data set, plus the rows of every time series and of a recording."""
    found: Measurements | None = recording
    if data is not None:
        if data in BUILTIN_DATASETS and not Path(data).exists():
            rows = builtin_dataset(data)
        else:
            fmt = "json" if data.lower().endswith(".json") else "csv"
            rows = _refused_names_file(data, lambda: parse_measurements(read_upload(data), Path(data).name, fmt))
        found = rows if found is None else _refused_names_file(data, lambda: found.combined(rows))
    for item in series:
        path, _, spec = item.rpartition("=")
        speed, _, condition = spec.partition(":")
        if not path or condition not in CONDITIONS:
            raise ValueError(f"--series expects FILE=SPEED_RPM:CONDITION with CONDITION one of "
                             f"{', '.join(CONDITIONS)}, got {item!r}")
        rows = _refused_names_file(path, lambda: reduce_time_series(read_upload(path), speed, condition,
                                                                    Path(path).name))
        found = rows if found is None else _refused_names_file(path, lambda: found.combined(rows))
    if found is None:
        raise ValueError("give DATA (a file or one of " + ", ".join(BUILTIN_DATASETS) + "), --series or --recording")
    return found


def _refused_names_file(path: str, load: Any) -> Any:
    try:
        return load()
    except MeasurementError as exc:
        raise ValueError(f"{path}: {exc}") from None


def recording_data(args: argparse.Namespace, scenario: Scenario) -> Measurements | None:
    """The calibration rows of --recording REC --sensors MAP (orbits per segment and sensor), or None."""
    if not args.recording:
        return None
    if not args.sensors:
        raise ValueError("--recording needs --sensors MAP.json")
    return recording_rows(process_file(args.recording, read_sensor_map_file(args.sensors), scenario, model=False))


def parse_fit(scenario: Scenario, items: list[str], rows: Sequence[Measurement] = ()) -> list:
    """--fit FIELD or FIELD=MIN:MAX, one FitField each (bounds valid at every row's speed)."""
    fields = []
    for item in items:
        name, _, bounds = item.partition("=")
        if not bounds:
            fields.append(fit_field(scenario, name.strip(), rows=rows))
            continue
        lo, _, hi = bounds.partition(":")
        try:
            pair = (float(lo), float(hi))
        except ValueError:
            raise ValueError(f"--fit {name.strip()}: expected FIELD=MIN:MAX with numbers, got {item!r}") from None
        fields.append(fit_field(scenario, name.strip(), pair, rows=rows))
    return fields


def text_report(result: CalibrationResult, preset: str) -> str:
    """The fit as a terminal table."""
    d = result.to_dict()
    out = [f"calibrated {preset} to {d['dataset']}: {len(d['rows'])} rows, {len(d['fitted'])} fields, "
           f"{len(d['starts'])} starts, {d['elapsed_s']:.1f} s",
           f"χ² = {d['chi_square']:.6g} (at the start {d['start_chi_square']:.6g}), reduced χ² = "
           f"{d['reduced_chi_square']:.4g} with {d['degrees_of_freedom']} degrees of freedom", "",
           f"{'field':<22}{'value':>13}{'± stderr':>13}{'start':>13}  bounds"]
    for name, f in d["fitted"].items():
        se = f"{f['stderr']:.4g}" if f["stderr"] is not None else "n/a"
        flag = "  at bound" if f["at_bound"] else ""
        out.append(f"{name:<22}{f['value']:>13.6g}{se:>13}{f['start']:>13.6g}  [{f['min']:g}, {f['max']:g}]{flag}")
    out += ["", f"{'row':>4} {'speed':>7} {'quantity':<20}{'condition':<16}{'measured':>11}{'model':>11}"
                f"{'unit':>6}{'residual':>10}"]
    for r in d["rows"]:
        out.append(f"{r['row']:>4} {r['speed_rpm']:>7g} {r['quantity']:<20}{r['condition']:<16}{r['value']:>11.5g}"
                   f"{r['model']:>11.5g}{r['unit']:>6}{r['residual']:>10.3f}")
    out += [f"note: {n}" for n in d["notes"]] + [f"warning: {w}" for w in d["warnings"]]
    return "\n".join(out)


def cmd_calibrate(args: argparse.Namespace) -> int:
    name = args.preset or default_preset_name()
    if name not in presets():
        raise ValueError(f"preset: unknown {name!r}; one of {', '.join(presets())}")
    scenario = resolve(name)
    data = load_data(args.data, args.series or [], recording_data(args, scenario))
    fields = parse_fit(scenario, args.fit or [], data.rows)
    if args.suggested_fit:
        if args.data not in BUILTIN_DATASETS:
            raise ValueError(f"--suggested-fit: only a built-in data set ({', '.join(BUILTIN_DATASETS)}) suggests one")
        fields += [fit_field(scenario, k, v, rows=data.rows) for k, v in builtin_dataset_info(args.data)["fit"].items()]
    result = calibrate(scenario, data, fields, starts=args.starts, seed=args.seed, time_budget_s=args.time_budget)
    print(json.dumps(result.to_dict()) if args.json else text_report(result, name))
    return 0


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add `flipflow calibrate` to the subparsers of app.cli.commands.build_parser."""
    p = subparsers.add_parser("calibrate", help="fit scenario fields to measurements of a running machine")
    p.add_argument("data", nargs="?", metavar="DATA",
                   help=f"measurement CSV or JSON file, or a built-in data set ({', '.join(BUILTIN_DATASETS)})")
    p.add_argument("--preset", default=None, help=f"the scenario to start from (default {default_preset_name()})")
    p.add_argument("--fit", action="append", metavar="FIELD[=MIN:MAX]",
                   help="a field to fit (default bounds: its value ÷3 ... ×3 within the valid range)")
    p.add_argument("--suggested-fit", action="store_true",
                   help="also fit the fields and bounds the built-in data set suggests (paper-section4: the fields "
                        "and bounds paper-calibrated was fitted with)")
    p.add_argument("--series", action="append", metavar="FILE=SPEED_RPM:CONDITION",
                   help="a time series (t_s and signals such as x1_m, y1_m_s2) measured at one speed and condition")
    p.add_argument("--recording", metavar="REC", help="a recording from the machine (CSV or NDJSON, see flipflow "
                   "measure): its orbits per segment and sensor become rows")
    p.add_argument("--sensors", metavar="MAP.json", help="the recording's sensor map")
    p.add_argument("--starts", type=int, default=DEFAULT_STARTS, help="number of starts (the first: the preset)")
    p.add_argument("--seed", type=int, default=DEFAULT_SEED, help="seed of the random starts")
    p.add_argument("--time-budget", type=float, default=DEFAULT_TIME_BUDGET_S, metavar="SECONDS")
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.set_defaults(func=cmd_calibrate)
    return p
