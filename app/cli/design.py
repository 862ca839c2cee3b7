"""`flipflow sensitivity` and `flipflow optimize`: the design assistant on the command line.

Both build on the base scenario of `--preset`/`--set` (as in `flipflow solve`) and the study engine
(in-process, or on Dask with `--dask ADDRESS`). Bad flags exit 2 naming the flag.
"""

from __future__ import annotations

import argparse
import json
import os

from flipflow.core.optimize import Decision, Objective, optimize, parse_constraint, target_constraints
from flipflow.core.sensitivity import field_distribution, run_sobol, run_tornado

from .common import BadInput, add_scenario_args, add_targets_args, scenario_from_args, targets_from_args
from ..studies.study_specs import Optimize, Sobol


def _split(item: str, flag: str) -> tuple[str, list[str]]:
    if "=" not in item:
        raise BadInput(f"{flag} expects FIELD=..., got {item!r}")
    name, spec = item.split("=", 1)
    return name.strip(), spec.split(":")


def _number(text: str, flag: str, name: str) -> float:
    try:
        return float(text)
    except ValueError:
        raise BadInput(f"{flag} {name}: {text!r} is not a number") from None


def parse_fields(items: list[str]):
    """--field FIELD=uniform:LOW:HIGH | normal:MEAN:STD | loguniform:LOW:HIGH, as Distributions."""
    out = []
    for item in items:
        name, parts = _split(item, "--field")
        if len(parts) != 3:
            raise BadInput(f"--field {name}: expected uniform:LOW:HIGH, normal:MEAN:STD or loguniform:LOW:HIGH")
        try:
            out.append(field_distribution(name, parts[0], _number(parts[1], "--field", name),
                                          _number(parts[2], "--field", name)))
        except ValueError as exc:
            raise BadInput(f"--field {exc}") from None
    return out


def _address(args: argparse.Namespace) -> str | None:
    return args.dask or os.environ.get("FLIPFLOW_DASK_SCHEDULER")


def cmd_sensitivity(args: argparse.Namespace) -> int:
    """Sobol' indices of every study metric to the --field distributions (and a tornado with --tornado)."""
    if not args.field:
        raise BadInput("--field: give one or more FIELD=DIST:A:B")
    dists = parse_fields(args.field)
    scenario = scenario_from_args(args)
    base = scenario.model_dump()
    try:
        result = run_sobol(base, dists, args.n, args.seed, args.second_order, _address(args))
    except ValueError as exc:
        raise BadInput(_flagged(str(exc))) from None
    body = result.to_dict()
    if args.tornado:
        body["tornado"] = run_tornado(base, [d.field for d in dists], {d.field: d for d in dists},
                                      address=_address(args)).to_dict()
    if args.json:
        print(json.dumps(body))
        return 0
    print(f"Sobol' indices: {result.n_base} base points, {result.n_samples} runs, {result.valid} valid, "
          f"{result.blocks_dropped} base points dropped for refused runs ({_address(args) or 'in-process'})")
    for r in result.refused:
        print(f"  run {r['index']} refused: {r['reason']}")
    print(f"{'metric':<28}{'field':<24}{'S1':>9}{'±':>8}{'ST':>9}{'±':>8}")
    for name, ind in result.metrics.items():
        if ind.S1 is None:
            print(f"{name:<28}{'(constant: no indices)':<24}")
            continue
        for j, f in enumerate(result.fields):
            print(f"{name:<28}{f:<24}{ind.S1[j]:>9.3f}{ind.S1_conf[j]:>8.3f}{ind.ST[j]:>9.3f}{ind.ST_conf[j]:>8.3f}")
    return 0


def parse_decisions(items: list[str]) -> list[Decision]:
    out = []
    for item in items:
        name, parts = _split(item, "--vary")
        if len(parts) != 2:
            raise BadInput(f"--vary {name}: expected MIN:MAX")
        out.append(Decision(name, _number(parts[0], "--vary", name), _number(parts[1], "--vary", name)))
    return out


def parse_objectives(items: list[tuple[str, str]]) -> list[Objective]:
    out = []
    for sense, text in items:
        if sense != "target":
            out.append(Objective(text.strip(), sense))
            continue
        if "=" not in text:
            raise BadInput(f"--target expects METRIC=VALUE, got {text!r}")
        name, value = text.split("=", 1)
        out.append(Objective(name.strip(), "target", _number(value, "--target", name.strip())))
    return out


FLAGS = {"vary": "--vary", "objective": "--maximize/--minimize/--target", "constraint": "--constraint",
         "n": "--n", "fields": "--field", "seed": "--seed", "popsize": "--popsize", "maxiter": "--maxiter"}


def _flagged(message: str) -> str:
    """A core ValueError's message with its leading part name ('vary', 'n:', ...) as the flag."""
    word, _, rest = message.partition(" ")
    flag = FLAGS.get(word.rstrip(":"))
    return message if flag is None else f"{flag}{':' if word.endswith(':') else ''} {rest}"


def cmd_optimize(args: argparse.Namespace) -> int:
    """The best design within the --vary bounds for the objective(s) under the --constraint limits."""
    if not args.vary:
        raise BadInput("--vary: give one or more FIELD=MIN:MAX")
    if not args.objectives:
        raise BadInput("--maximize/--minimize/--target: give one objective (or two for a Pareto front)")
    decisions = parse_decisions(args.vary)
    objectives = parse_objectives(args.objectives)
    try:
        constraints = [parse_constraint(c) for c in args.constraint or []]
    except ValueError as exc:
        raise BadInput(f"--constraint: {exc}") from None
    if args.meet_targets:
        constraints += target_constraints(targets_from_args(args))
    elif args.design_target:
        raise BadInput("--design-target: only with --meet-targets (without it the constraints are exactly the "
                       "--constraint ones)")
    scenario = scenario_from_args(args)
    try:
        result = optimize(scenario, decisions, objectives, constraints, seed=args.seed, popsize=args.popsize,
                          maxiter=args.maxiter, address=_address(args))
    except ValueError as exc:
        raise BadInput(_flagged(str(exc))) from None
    body = result.to_dict()
    if args.json:
        print(json.dumps(body))
        return 0
    print(("feasible: " if result.feasible else "not feasible: ") + result.message)
    print(f"({result.evaluations} designs evaluated in {result.generations} generations, seed {result.seed})")
    for w in result.warnings:
        print(f"warning: {w}")
    for c in body["constraints"]:
        value = "undefined" if c["value"] is None else f"{c['value']:.6g}"
        print(f"  {c['metric']} {c['sense']} {c['limit']:.6g}: {value}  {'ok' if c['ok'] else 'MISSED'}")
    for k, point in enumerate(body["front"]):
        where = ", ".join(f"{f} = {v:.6g}" for f, v in point["decisions"].items())
        print(f"  front {k + 1}: {where} -> " + ", ".join(f"{v:.6g}" for v in point["objective_values"]))
    return 0


def register(sub: argparse._SubParsersAction) -> None:
    """Add `sensitivity` and `optimize` to the `flipflow` subcommands."""
    p = sub.add_parser("sensitivity", help="Sobol' indices of every study metric to uncertain fields")
    add_scenario_args(p)
    p.add_argument("--field", action="append", metavar="FIELD=uniform:LOW:HIGH|normal:MEAN:STD|loguniform:LOW:HIGH",
                   help="an uncertain field and its distribution (normal: truncated to the field's bounds)")
    sobol, opt = Sobol.model_fields, Optimize.model_fields  # the API's defaults
    p.add_argument("--n", type=int, default=sobol["n"].default, help="base points N, a power of 2: N·(D + 2) runs")
    p.add_argument("--seed", type=int, default=sobol["seed"].default)
    p.add_argument("--second-order", action="store_true", help="also S2 (N·(2D + 2) runs)")
    p.add_argument("--tornado", action="store_true", help="also a one-at-a-time tornado over the fields' bands")
    p.add_argument("--dask", metavar="ADDRESS", default=None, help="Dask scheduler ('local': a LocalCluster)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_sensitivity)
    p = sub.add_parser("optimize", help="constrained design optimisation (differential evolution)")
    add_scenario_args(p)
    p.add_argument("--vary", action="append", metavar="FIELD=MIN:MAX", help="a decision field and its bounds")
    for flag, sense in (("--maximize", "maximize"), ("--minimize", "minimize"), ("--target", "target")):
        p.add_argument(flag, dest="objectives", action="append", metavar="METRIC=VALUE" if sense == "target" else "METRIC",
                       type=lambda text, sense=sense: (sense, text), help=f"objective: {sense} a study metric")
    p.add_argument("--constraint", action="append", metavar="METRIC>=V|METRIC<=V", help="a limit on a study metric")
    p.add_argument("--meet-targets", action="store_true",
                   help="add every design target's pass band as constraints (the re-solved answer passes them all)")
    add_targets_args(p)
    p.add_argument("--seed", type=int, default=opt["seed"].default)
    p.add_argument("--popsize", type=int, default=opt["popsize"].default, help="population per decision field")
    p.add_argument("--maxiter", type=int, default=opt["maxiter"].default, help="generations")
    p.add_argument("--dask", metavar="ADDRESS", default=None, help="Dask scheduler ('local': a LocalCluster)")
    p.add_argument("--json", action="store_true")
    p.set_defaults(func=cmd_optimize)
