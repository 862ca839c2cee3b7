"""The `flipflow` command: solve, sweep, springs, paper, serve."""

from __future__ import annotations

import argparse
import csv
import json
import signal
import sys
from typing import Any, Sequence

import numpy as np

from core.matrices import DOFS
from core.model import FlipFlowModel
from core.scenario import NUMERIC_FIELDS, Scenario, UnknownPreset, ValidationError, default_preset_name, presets, resolve

from .errors import field_errors
from .report import add_paper_command
from .serialize import MM_PER_M, NotFinite, hz, solve_json

EXIT_BAD_INPUT = 2


class BadInput(Exception):
    """A user error: printed as one line, exit code 2."""


def validation_message(exc: ValidationError) -> str:
    """'field: reason' for every error of a pydantic validation."""
    return "; ".join(f"{e['field']}: {e['reason']}" for e in field_errors(exc))


def parse_overrides(items: Sequence[str]) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise BadInput(f"--set expects FIELD=VALUE, got {item!r}")
        key, value = item.split("=", 1)
        key = key.strip()
        if key in NUMERIC_FIELDS:
            try:
                out[key] = float(value)
            except ValueError:
                raise BadInput(f"{key}: {value!r} is not a number") from None
        else:
            out[key] = value.strip()
    return out


def scenario_from_args(args: argparse.Namespace) -> Scenario:
    try:
        return resolve(args.preset, parse_overrides(args.set or []))
    except UnknownPreset:
        raise BadInput(f"preset: unknown {args.preset!r}; one of {', '.join(presets())}") from None
    except ValidationError as exc:
        raise BadInput(validation_message(exc)) from None


def headline_table(body: dict[str, Any]) -> str:
    """The solve figures as a terminal table."""
    rows = [f"flipflow — preset {body['preset']}, {body['params']['speed_rpm']:g} rpm "
            f"({body['operating_frequency_hz']:.3f} Hz)",
            "natural frequencies [Hz]: " + ", ".join(f"{f:.3f}" for f in body["natural_frequencies_hz"]),
            f"P = {body['excitation_force_N']:.6g} N   B = {body['B_m'] * MM_PER_M:.4f} mm   "
            f"ψ = {body['psi_rad']:.5f} rad   impact feedback: {body['impact_feedback']['method']}",
            "",
            f"{'DOF':<4}{'amp w/o':>11}{'amp with':>11}{'change':>9}{'offset':>11}{'max':>11}{'min':>11}"]
    for dof in DOFS:
        unit = "rad" if dof == "phi" else "mm"
        w, wo = body["with_impact"][dof], body["without_impact"][dof]
        ch = body["amplitude_change"][dof]
        fmt = ".3e" if dof == "phi" else ".4f"
        change = f"{ch * 100:+.2f}%" if ch is not None else "n/a"
        rows.append(f"{dof:<4}{wo[f'amplitude_{unit}']:>11{fmt}}{w[f'amplitude_{unit}']:>11{fmt}}{change:>9}"
                    f"{w[f'offset_{unit}']:>11{fmt}}{w[f'max_{unit}']:>11{fmt}}{w[f'min_{unit}']:>11{fmt}}")
    rows.append("(x, y in mm; φ in rad; amplitude = (max - min)/2, offset = mean)")
    f = body["impact_force"]
    rows += ["", f"impact: max|Fx|/P = {f['Fx_max_over_P']:.4f}   max|Fy|/P = {f['Fy_max_over_P']:.4f}   "
                 f"Fx ∈ [{f['Fx_min_N']:.0f}, {f['Fx_max_N']:.0f}] N   Fy ∈ [{f['Fy_min_N']:.0f}, {f['Fy_max_N']:.0f}] N   "
                 f"M1 ∈ [{f['M1_min_N_m']:.0f}, {f['M1_max_N_m']:.0f}] N·m"]
    rows += [f"warning: {w}" for w in body["warnings"]]
    return "\n".join(rows)


def cmd_solve(args: argparse.Namespace) -> int:
    scenario = scenario_from_args(args)
    body = solve_json(FlipFlowModel(scenario).run_solve(), args.preset or default_preset_name())
    print(json.dumps(body) if args.json else headline_table(body))
    return 0


def cmd_sweep(args: argparse.Namespace) -> int:
    scenario = scenario_from_args(args)
    if not (0 < args.f_min < args.f_max <= 200) or not (2 <= args.points <= 2000):
        raise BadInput("need 0 < --f-min < --f-max <= 200 Hz and 2 <= --points <= 2000")
    freqs = np.linspace(args.f_min, args.f_max, args.points)
    sweep = FlipFlowModel(scenario).run_sweep(2 * np.pi * freqs, with_impact=not args.no_impact)
    header = ["f_hz"] + [f"{d}_{'rad' if d == 'phi' else 'mm'}_without" for d in DOFS]
    cols = [hz(sweep.omega)] + [sweep.amplitude_without[i] * (1 if d == "phi" else MM_PER_M) for i, d in enumerate(DOFS)]
    if sweep.amplitude_with is not None:
        header += [f"{d}_{'rad' if d == 'phi' else 'mm'}_with" for d in DOFS]
        cols += [sweep.amplitude_with[i] * (1 if d == "phi" else MM_PER_M) for i, d in enumerate(DOFS)]
    out = open(args.csv, "w", newline="") if args.csv else sys.stdout
    try:
        writer = csv.writer(out)
        writer.writerow(header)
        writer.writerows(np.column_stack(cols).tolist())
    finally:
        if args.csv:
            out.close()
    if args.csv:
        print(f"wrote {len(freqs)} frequencies to {args.csv}")
    return 0


def cmd_springs(args: argparse.Namespace) -> int:
    from core.springs import rubber_spring

    mm = 1e-3
    if args.shore is None and (args.E_MPa is None) != (args.G_MPa is None):
        raise BadInput("give --shore HS, or both --E-MPa and --G-MPa")
    if args.shore is None and args.E_MPa is None:
        args.E_MPa, args.G_MPa = 1.8, 0.6  # the paper's section 2
    for name in ("a_mm", "b_mm", "h_mm"):
        if not 1 <= getattr(args, name) <= 2000:
            raise BadInput(f"{name}: must lie in [1, 2000] mm")
    if args.shore is not None and not 20 <= args.shore <= 90:
        raise BadInput("shore: must lie in [20, 90] HS")
    r = rubber_spring(args.a_mm * mm, args.b_mm * mm, args.h_mm * mm,
                      E=None if args.E_MPa is None else args.E_MPa * 1e6,
                      G=None if args.G_MPa is None else args.G_MPa * 1e6,
                      hardness_hs=args.shore, count=args.count)
    body = {"E_MPa": r.E / 1e6, "G_MPa": r.G / 1e6, "q": r.shape_coefficient_q, "phi": r.area_ratio_phi,
            "K": r.compression_factor_K, "kx_one_kN_per_m": r.kx_one / 1e3, "ky_one_kN_per_m": r.ky_one / 1e3,
            "count": r.count, "kx_total_N_per_m": r.kx_total, "ky_total_N_per_m": r.ky_total, "ratio": r.ratio}
    if args.json:
        print(json.dumps(body))
    else:
        print(f"E = {body['E_MPa']:.4f} MPa, G = {body['G_MPa']:.4f} MPa (q = {r.shape_coefficient_q:.5f}, "
              f"φ = {r.area_ratio_phi:.4f}, K = {r.compression_factor_K:.4f})")
        print(f"one spring: Kx = {body['kx_one_kN_per_m']:.2f} kN/m, Ky = {body['ky_one_kN_per_m']:.1f} kN/m, "
              f"Ky/Kx = {r.ratio:.3f}")
        print(f"{r.count} springs: k2x = {r.kx_total:.6g} N/m, k2y = {r.ky_total:.6g} N/m")
        print("(the paper prints 296.68 / 2529.2 kN/m and 8.525 for a=240, b=80, h=40 mm, E=1.8, G=0.6 MPa;"
              " eqs 3-9 give 285.36 / 2331.5 kN/m)")
    return 0


def cmd_serve(args: argparse.Namespace) -> int:
    from .main import serve

    serve(host=args.host, port=args.port, data_dir=args.data_dir, viewer_port=args.viewer_port)
    return 0


def add_scenario_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--preset", default=None, help=f"preset name (default {default_preset_name()})")
    p.add_argument("--set", action="append", metavar="FIELD=VALUE", help="override a scenario field")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="flipflow", description="Vibrating flip-flow screen design tool")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("solve", help="solve one scenario at its operating speed")
    add_scenario_args(p)
    p.add_argument("--json", action="store_true", help="print the JSON of POST /api/solve")
    p.set_defaults(func=cmd_solve)
    p = sub.add_parser("sweep", help="amplitude-frequency curves")
    add_scenario_args(p)
    p.add_argument("--f-min", type=float, default=1.0, help="lowest frequency [Hz]")
    p.add_argument("--f-max", type=float, default=30.0, help="highest frequency [Hz]")
    p.add_argument("--points", type=int, default=200)
    p.add_argument("--no-impact", action="store_true", help="only the curves without impact")
    p.add_argument("--csv", metavar="FILE", help="write CSV here (default: stdout)")
    p.set_defaults(func=cmd_sweep)
    p = sub.add_parser("springs", help="rubber shear-spring stiffness (eqs 1-9)")
    p.add_argument("--a-mm", type=float, default=240.0, help="length a [mm]")
    p.add_argument("--b-mm", type=float, default=80.0, help="width b [mm]")
    p.add_argument("--h-mm", type=float, default=40.0, help="height h [mm]")
    p.add_argument("--E-MPa", type=float, default=None, help="tensile modulus [MPa]")
    p.add_argument("--G-MPa", type=float, default=None, help="shear modulus [MPa]")
    p.add_argument("--shore", type=float, default=None, help="Shore hardness HS (eqs 1-2)")
    p.add_argument("--count", type=int, default=1, help="number of springs in parallel")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_springs)
    p = sub.add_parser("serve", help="start the web dashboard and API")
    p.add_argument("--host", default=None, help="bind address (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=None, help="port (default 8000)")
    p.add_argument("--data-dir", default=None, help="where the scenario store lives")
    p.add_argument("--viewer-port", type=int, default=None, help="port of the 3D viewer (default 8080)")
    p.set_defaults(func=cmd_serve)
    add_paper_command(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        signal.signal(signal.SIGPIPE, signal.SIG_DFL)
        return args.func(args)
    except BadInput as exc:
        print(f"flipflow: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (NotFinite, ValueError) as exc:
        print(f"flipflow: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT


if __name__ == "__main__":
    sys.exit(main())
