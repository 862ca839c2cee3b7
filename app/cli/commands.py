"""The `flipflow` command: solve, sweep, springs, paper, serve (and the commands registered below)."""

from __future__ import annotations

import argparse
import csv
import json
import os
import signal
import sys
from typing import Any, Sequence

import numpy as np

from flipflow.core.checks import CheckLimits, run_design_checks
from flipflow.core.targets import DEFAULT_TARGETS, Targets
from flipflow.core.designspace import percentiles, refusal_reasons, run_dask, run_local
from flipflow.core.metrics import METRICS
from flipflow.core.presentation import DOFS, dof_factor, dof_unit, series_key
from flipflow.core.model import FlipFlowModel
from flipflow.core.scenario import Scenario, ValidationError, default_preset_name
from flipflow.core.sweep import SWEEP_SPAN_OF_SPEED

from . import design as cli_design, design_report_command as design_report_cli
from .calibrate import register as add_calibrate_command
from .measure import register as add_measure_command
from .common import (EXIT_BAD_INPUT, BadInput, add_scenario_args, add_targets_args, parse_overrides, scenario_from_args,
                     targets_from_args, validation_message)
from ..studies.designspace_jobs import samples_of
from ..studies.study_specs import MonteCarlo, StudySpec
from ..api.errors import ApiError, field_errors
from .paper import add_paper_command
from ..api.schemas import CliSweepRequest, SpringsRequest
from ..api.serialize import MM_PER_M, NotFinite, hz, solve_body, springs_json
from ..api.service import compute_operating_point, resolve_request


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
        unit = dof_unit(dof)
        w, wo = body["with_impact"][dof], body["without_impact"][dof]
        ch = body["amplitude_change"][dof]
        fmt = ".4f" if unit == dof_unit("x1") else ".3e"  # lengths in mm, φ in rad
        change = f"{ch * 100:+.2f}%" if ch is not None else "n/a"
        rows.append(f"{dof:<4}{wo[f'amplitude_{unit}']:>11{fmt}}{w[f'amplitude_{unit}']:>11{fmt}}{change:>9}"
                    f"{w[f'offset_{unit}']:>11{fmt}}{w[f'max_{unit}']:>11{fmt}}{w[f'min_{unit}']:>11{fmt}}")
    rows.append("(x, y in mm; φ in rad; amplitude = (max - min)/2, offset = mean)")
    f = body["impact_force"]
    rows += ["", f"impact: max|Fx|/P = {f['Fx_max_over_P']:.4f}   max|Fy|/P = {f['Fy_max_over_P']:.4f}   "
                 f"Fx ∈ [{f['Fx_min_N']:.0f}, {f['Fx_max_N']:.0f}] N   Fy ∈ [{f['Fy_min_N']:.0f}, {f['Fy_max_N']:.0f}] N   "
                 f"M1 ∈ [{f['M1_min_N_m']:.0f}, {f['M1_max_N_m']:.0f}] N·m"]
    rows += ["", "key figures: " + "   ".join(f"{name} {v['value']:.4g} {'' if v['unit'] == '-' else v['unit'] + ' '}"
                                            f"{v['status']}" for name, v in body["design_checks"]["kpis"].items())]
    rows += [f"warning: {w}" for w in body["warnings"]]
    return "\n".join(rows)


def solve_json_of(scenario: Scenario, preset: str, targets: Targets = DEFAULT_TARGETS) -> dict[str, Any]:
    """Exactly POST /api/solve's body for these targets and the default rubber height."""
    point = compute_operating_point(scenario)
    limits = CheckLimits.of(targets)
    result = point.with_margin(limits.resonance_margin)
    return solve_body(result, preset, run_design_checks(point.model, limits, result), targets)


def cmd_solve(args: argparse.Namespace) -> int:
    scenario = scenario_from_args(args)
    body = solve_json_of(scenario, args.preset or default_preset_name(), targets_from_args(args))
    print(json.dumps(body) if args.json else headline_table(body))
    return 0


SWEEP_FLAGS = {"f_min_hz": "--f-min", "f_max_hz": "--f-max", "n_points": "--points", "samples_per_period": "--samples"}


def sweep_request(args: argparse.Namespace) -> CliSweepRequest:
    """The sweep's flags validated by the API's sweep model with the command line's limits."""
    try:
        req = CliSweepRequest(f_min_hz=args.f_min, f_max_hz=args.f_max, n_points=args.points,
                              samples_per_period=args.samples, with_impact=not args.no_impact)
    except ValidationError as exc:
        raise BadInput("; ".join(f"{SWEEP_FLAGS.get(e['field'], e['field'])}: {e['reason']}"
                                 for e in field_errors(exc))) from None
    if req.f_max_hz is not None and req.f_max_hz <= req.f_min_hz:
        raise BadInput(f"--f-max: must exceed --f-min ({req.f_min_hz:g})")
    return req


def cmd_sweep(args: argparse.Namespace) -> int:
    scenario = scenario_from_args(args)
    req = sweep_request(args)
    f_max = req.f_max_for(scenario.speed_rpm)
    if f_max <= req.f_min_hz:
        raise BadInput(f"--f-max: must exceed --f-min ({req.f_min_hz:g}); the default is {f_max:g} Hz at this speed")
    freqs = np.linspace(req.f_min_hz, f_max, req.n_points)
    sweep = FlipFlowModel(scenario, req.samples_per_period).run_sweep(2 * np.pi * freqs, with_impact=req.with_impact)
    header = ["f_hz"] + [f"{series_key(d)}_without" for d in DOFS]
    cols = [hz(sweep.omega)] + [sweep.amplitude_without[i] * dof_factor(d) for i, d in enumerate(DOFS)]
    if sweep.amplitude_with is not None:
        header += [f"{series_key(d)}_with" for d in DOFS]
        cols += [sweep.amplitude_with[i] * dof_factor(d) for i, d in enumerate(DOFS)]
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
    """The rubber-spring calculator: the same validation (SpringsRequest) and JSON as POST /api/springs."""
    if args.shore is None and (args.E_MPa is None) != (args.G_MPa is None):
        raise BadInput("give --shore HS, or both --E-MPa and --G-MPa")
    given = {"a_mm": args.a_mm, "b_mm": args.b_mm, "h_mm": args.h_mm, "E_MPa": args.E_MPa, "G_MPa": args.G_MPa,
             "shore_hs": args.shore, "count": args.count}
    try:
        req = SpringsRequest(**{k: v for k, v in given.items() if v is not None})  # E, G default to the paper's
    except ValidationError as exc:
        raise BadInput(validation_message(exc)) from None
    from ..web.routes.analysis import spring_of  # the routes' modules load with the commands that use them

    body = springs_json(*spring_of(req))
    if args.json:
        print(json.dumps(body))
    else:
        print(f"E = {body['E_MPa']:.4f} MPa, G = {body['G_MPa']:.4f} MPa (q = {body['shape_coefficient_q']:.5f}, "
              f"φ = {body['area_ratio_phi']:.4f}, K = {body['compression_factor_K']:.4f})")
        print(f"one spring: Kx = {body['kx_one_kN_per_m']:.2f} kN/m, Ky = {body['ky_one_kN_per_m']:.1f} kN/m, "
              f"Ky/Kx = {body['ratio_ky_over_kx']:.3f}")
        print(f"{body['count']} springs: k2x = {body['k2x_N_per_m']:.6g} N/m, k2y = {body['k2y_N_per_m']:.6g} N/m")
        print("(the paper prints 296.68 / 2529.2 kN/m and 8.525 for a=240, b=80, h=40 mm, E=1.8, G=0.6 MPa;"
              " eqs 3-9 give 285.36 / 2331.5 kN/m)")
    return 0


def parse_study(args: argparse.Namespace):
    """A StudySpec from --grid / --mc flags."""
    def split(item: str, flag: str) -> tuple[str, list[str]]:
        if "=" not in item:
            raise BadInput(f"{flag} expects FIELD=..., got {item!r}")
        name, spec = item.split("=", 1)
        return name.strip(), spec.split(":")

    def number(text: str, flag: str, name: str, kind: type = float) -> float:
        try:
            return kind(text)
        except ValueError:
            raise BadInput(f"{flag} {name}: {text!r} is not {'an integer' if kind is int else 'a number'}") from None

    try:
        if args.grid:
            axes = []
            for item in args.grid:
                name, parts = split(item, "--grid")
                if len(parts) != 3:
                    raise BadInput(f"--grid {name}: expected MIN:MAX:N")
                axes.append({"field": name, "min": number(parts[0], "--grid", name),
                             "max": number(parts[1], "--grid", name), "n": number(parts[2], "--grid", name, int)})
            return StudySpec(preset=args.preset, params=parse_overrides(args.set or []), kind="grid", grid=axes)
        fields = []
        for item in args.mc or []:
            name, parts = split(item, "--mc")
            if parts[0] == "uniform" and len(parts) == 3:
                fields.append({"field": name, "dist": "uniform", "low": number(parts[1], "--mc", name),
                               "high": number(parts[2], "--mc", name)})
            elif parts[0] == "normal" and len(parts) in (3, 5):
                f = {"field": name, "dist": "normal", "mean": number(parts[1], "--mc", name),
                     "std": number(parts[2], "--mc", name)}
                if len(parts) == 5:
                    f.update(low=number(parts[3], "--mc", name), high=number(parts[4], "--mc", name))
                fields.append(f)
            else:
                raise BadInput(f"--mc {name}: expected uniform:LOW:HIGH or normal:MEAN:STD[:LOW:HIGH]")
        if not fields:
            raise BadInput("give --grid FIELD=MIN:MAX:N (1-3 times) or --mc FIELD=DIST:... (1 or more)")
        return StudySpec(preset=args.preset, params=parse_overrides(args.set or []), kind="monte_carlo",
                         monte_carlo={"n": args.n, "seed": args.seed, "fields": fields})
    except ValidationError as exc:
        raise BadInput(validation_message(exc)) from None
    except ValueError as exc:
        raise BadInput(str(exc)) from None


def cmd_study(args: argparse.Namespace) -> int:
    """Grid or Monte Carlo study; in-process, or on Dask with --dask ADDRESS|local."""
    spec = parse_study(args)
    try:
        scenario, _ = resolve_request(spec)
        samples = samples_of(spec)
    except ApiError as exc:
        raise BadInput(exc.message) from None
    address = args.dask or os.environ.get("FLIPFLOW_DASK_SCHEDULER")
    base = scenario.model_dump()
    metrics = run_dask(base, samples, address) if address else run_local(base, samples, threads=1)
    if args.csv:
        with open(args.csv, "w", newline="") as fh:
            writer = csv.writer(fh)
            names = list(samples[0])
            writer.writerow(names + list(METRICS))
            for sample, row in zip(samples, metrics.tolist()):
                writer.writerow([sample[n] for n in names] + row)
        print(f"wrote {len(samples)} samples to {args.csv}")
    table = {m: percentiles(metrics[:, j]) for j, m in enumerate(METRICS)}
    valid = int(np.isfinite(metrics[:, 0]).sum())
    refused = refusal_reasons(base, samples, metrics)
    if args.json:
        print(json.dumps({"samples": len(samples), "valid": valid, "refused": refused,
                          "executor": address or "local", "percentiles": table}))
        return 0
    print(f"{len(samples)} samples, {valid} valid ({'dask ' + address if address else 'in-process'}); SI units: m, rad")
    for r in refused:
        print(f"  sample {r['index']} refused: {r['reason']}")
    print(f"{'metric':<24}" + "".join(f"{k:>13}" for k in next(iter(table.values()))))
    for m, row in table.items():
        print(f"{m:<24}" + "".join(f"{v:>13.5g}" if v is not None else f"{'n/a':>13}" for v in row.values()))
    return 0


def cmd_serve(args: argparse.Namespace) -> int:
    try:
        from ..web.main import serve  # the web stack loads with the server

        serve(host=args.host, port=args.port, data_dir=args.data_dir, viewer_port=args.viewer_port,
              root_path=args.root_path, forwarded_allow_ips=args.forwarded_allow_ips)
    except ValidationError as exc:
        raise BadInput(validation_message(exc)) from None
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="flipflow", description="Vibrating flip-flow screen design tool")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("solve", help="solve one scenario at its operating speed")
    add_scenario_args(p)
    add_targets_args(p)
    p.add_argument("--json", action="store_true", help="print the JSON of POST /api/solve")
    p.set_defaults(func=cmd_solve)
    p = sub.add_parser("sweep", help="amplitude-frequency curves")
    add_scenario_args(p)
    sweep = CliSweepRequest.model_fields
    p.add_argument("--f-min", type=float, default=sweep["f_min_hz"].default, help="lowest frequency [Hz]")
    p.add_argument("--f-max", type=float, default=sweep["f_max_hz"].default, help=f"highest frequency [Hz] (default: {SWEEP_SPAN_OF_SPEED:g} × the speed n/60)")
    p.add_argument("--points", type=int, default=sweep["n_points"].default)
    p.add_argument("--no-impact", action="store_true", help="only the curves without impact")
    p.add_argument("--samples", type=int, default=sweep["samples_per_period"].default,
                   help="launch times per period (2048: reference)")
    p.add_argument("--csv", metavar="FILE", help="write CSV here (default: stdout)")
    p.set_defaults(func=cmd_sweep)
    p = sub.add_parser("springs", help="rubber shear-spring stiffness (eqs 1-9)")
    spring = SpringsRequest.model_fields
    p.add_argument("--a-mm", type=float, default=spring["a_mm"].default, help="length a [mm]")
    p.add_argument("--b-mm", type=float, default=spring["b_mm"].default, help="width b [mm]")
    p.add_argument("--h-mm", type=float, default=spring["h_mm"].default, help="height h [mm]")
    p.add_argument("--E-MPa", type=float, default=None, help="tensile modulus [MPa]")
    p.add_argument("--G-MPa", type=float, default=None, help="shear modulus [MPa]")
    p.add_argument("--shore", type=float, default=None, help="Shore hardness HS (eqs 1-2)")
    p.add_argument("--count", type=int, default=spring["count"].default, help="number of springs in parallel")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_springs)
    p = sub.add_parser("study", help="design-space study: a 1-3 field grid or Monte Carlo samples")
    add_scenario_args(p)
    p.add_argument("--grid", action="append", metavar="FIELD=MIN:MAX:N", help="a grid axis (1-3 times)")
    p.add_argument("--mc", action="append", metavar="FIELD=uniform:LOW:HIGH|normal:MEAN:STD[:LOW:HIGH]",
                   help="a sampled field (Monte Carlo)")
    mc = MonteCarlo.model_fields
    p.add_argument("--n", type=int, default=mc["n"].default, help="Monte Carlo samples")
    p.add_argument("--seed", type=int, default=mc["seed"].default)
    p.add_argument("--dask", metavar="ADDRESS", default=None,
                   help="run on this Dask scheduler ('local' starts a LocalCluster); default: in-process")
    p.add_argument("--csv", metavar="FILE", help="write every sample and its metrics here")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_study)
    p = sub.add_parser("serve", help="start the web dashboard and API")
    p.add_argument("--host", default=None, help="bind address (default 127.0.0.1)")
    p.add_argument("--port", type=int, default=None, help="port (default 8000)")
    p.add_argument("--data-dir", default=None, help="where the scenario store lives")
    p.add_argument("--viewer-port", type=int, default=None,
                   help="loopback port of the 3D viewer's own server (default 0: any free one; browsers use --port)")
    p.add_argument("--root-path", default=None, metavar="PREFIX",
                   help="path prefix a reverse proxy serves flipflow under and strips, e.g. /flipflow "
                        "(FLIPFLOW_ROOT_PATH; default none)")
    p.add_argument("--forwarded-allow-ips", default=None, metavar="ADDRESSES",
                   help="reverse proxies whose X-Forwarded-For/-Proto are believed, e.g. 127.0.0.1 "
                        "(FLIPFLOW_FORWARDED_ALLOW_IPS; default none)")
    p.set_defaults(func=cmd_serve)
    add_paper_command(sub)
    cli_design.register(sub)
    design_report_cli.register(sub)
    add_calibrate_command(sub)
    add_measure_command(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except BadInput as exc:
        print(f"flipflow: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (NotFinite, ValueError) as exc:
        print(f"flipflow: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except OSError as exc:  # e.g. --csv into a folder that does not exist
        print(f"flipflow: {exc.strerror or exc}: {exc.filename or ''}".rstrip(": "), file=sys.stderr)
        return EXIT_BAD_INPUT


def entry() -> None:
    """The `flipflow` command. A report piped into `head` ends quietly (the default SIGPIPE); `serve`
    keeps Python's SIG_IGN, or a write to a socket its peer has just closed would kill the server. Only
    the command changes the signal: `main()` called in-process (tests, notebooks) leaves it alone."""
    argv = sys.argv[1:]
    if argv[:1] != ["serve"] and hasattr(signal, "SIGPIPE"):
        signal.signal(signal.SIGPIPE, signal.SIG_DFL)
    sys.exit(main(argv))


if __name__ == "__main__":
    entry()
