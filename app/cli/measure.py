"""`flipflow measure`: a recording from the machine → per-segment orbits with the model at each sensor.

    flipflow measure REC.csv --sensors MAP.json [--preset NAME] [--set F=V] [--json]
    flipflow measure --write-example DIR     # the shipped example recording and its sensor map

Bad input raises ValueError (naming the file, the row and the column), which `app.cli.commands.main` prints
as one line and exits 2 with.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from flipflow.core.recording_example import generate_example

from .common import add_scenario_args, scenario_from_args
from ..measurements.view import measure_body, process_file, read_sensor_map_file

EXAMPLE_FILES = ("example-recording.csv", "example-sensors.json")


def text_report(body: dict[str, Any]) -> str:
    """Per segment: the speed and, per sensor, the measured orbit beside the model's (with impact)."""
    out = [f"{body['recording']['name']}: {body['recording']['samples']} samples at "
           f"{body['recording']['sample_rate_hz']:.6g} Hz, {len(body['segments'])} steady segment(s)"]
    for i, seg in enumerate(body["segments"], start=1):
        out += ["", f"segment {i}: {seg['start_s']:.2f}-{seg['end_s']:.2f} s, {seg['speed_rpm']:.2f} rpm "
                    f"({seg['speed_source']}, {seg['periods']:.0f} periods)",
                f"{'sensor':<18}{'stroke mm':>11}{'model':>9}{'angle °':>9}{'model':>8}{'minor mm':>10}"
                f"{'peak g':>8}{'SNR dB':>8}"]
        for name, s in seg["sensors"].items():
            m = s["model"] or {}
            out.append(f"{name:<18}{s['stroke_mm']:>11.3f}{m.get('stroke_mm', float('nan')):>9.3f}"
                       f"{s['angle_deg']:>9.2f}{m.get('angle_deg', float('nan')):>8.2f}{s['minor_mm']:>10.3f}"
                       f"{s['peak_accel_g']:>8.2f}{s['snr_db']:>8.1f}")
        r = seg["rocking"]
        if r and r["measured"]:
            out.append(f"rocking ({r['discharge']} − {r['feed']}): stroke {r['measured']['stroke_difference_mm']:+.3f} mm, "
                       f"angle {r['measured']['angle_difference_deg']:+.2f}°")
    out += [f"warning: {w}" for w in body["warnings"]]
    return "\n".join(out)


def write_example(folder: str) -> list[str]:
    text, sensors, _ = generate_example()
    Path(folder).mkdir(parents=True, exist_ok=True)
    paths = [str(Path(folder) / name) for name in EXAMPLE_FILES]
    Path(paths[0]).write_text(text, encoding="utf-8")
    Path(paths[1]).write_text(json.dumps(sensors, indent=1), encoding="utf-8")
    return paths


def cmd_measure(args: argparse.Namespace) -> int:
    if args.write_example:
        print("\n".join(write_example(args.write_example)))
        return 0
    if not args.recording or not args.sensors:
        raise ValueError("give a recording and --sensors MAP.json (or --write-example DIR)")
    scenario = scenario_from_args(args)
    result = process_file(args.recording, read_sensor_map_file(args.sensors), scenario)
    body = measure_body(result)
    print(json.dumps(body) if args.json else text_report(body))
    return 0


def register(subparsers: Any) -> argparse.ArgumentParser:
    """Add `flipflow measure` to the subparsers of app.cli.commands.build_parser."""
    p = subparsers.add_parser("measure", help="orbits of a recording from the machine, with the model at each sensor")
    p.add_argument("recording", nargs="?", metavar="REC", help="CSV or NDJSON with time_s and one column per channel")
    p.add_argument("--sensors", metavar="MAP.json", help="the sensor map: frame, position, channels, axes, unit")
    add_scenario_args(p)
    p.add_argument("--json", action="store_true", help="print the result as JSON")
    p.add_argument("--write-example", metavar="DIR", help="write the example recording and its sensor map into DIR")
    p.set_defaults(func=cmd_measure)
    return p
