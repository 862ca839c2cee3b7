"""What every `flipflow` command shares: its user errors, --preset/--set and their validation."""

from __future__ import annotations

import argparse
from typing import Any, Sequence

from flipflow.core.scenario import NUMERIC_FIELDS, Scenario, UnknownPreset, ValidationError, default_preset_name, presets, resolve

from flipflow.core.targets import DEFAULT_TARGETS, TARGET_NAMES, TargetBand, Targets

from ..api.errors import field_errors

EXIT_BAD_INPUT = 2


class BadInput(ValueError):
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


def add_scenario_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--preset", default=None, help=f"preset name (default {default_preset_name()})")
    p.add_argument("--set", action="append", metavar="FIELD=VALUE", help="override a scenario field")


def _band_ends(text: str, item: str) -> tuple[float | None, float | None]:
    ends = text.split(":")
    if len(ends) != 2:
        raise BadInput(f"--design-target {item!r}: a band is LOW:HIGH (an empty end is open)")
    try:
        return tuple(None if e.strip() == "" else float(e) for e in ends)
    except ValueError:
        raise BadInput(f"--design-target {item!r}: the ends must be numbers") from None


def targets_from_args(args: argparse.Namespace) -> Targets:
    """The design targets with each --design-target NAME=LOW:HIGH[,WLOW:WHIGH] (SI; pass band, then warn
    band; without a warn band it is the pass band) replacing its default."""
    bands = {}
    for item in getattr(args, "design_target", None) or []:
        name, _, spec = item.partition("=")
        name = name.strip()
        if name not in TARGET_NAMES:
            raise BadInput(f"--design-target {name!r}: not a target; one of {', '.join(TARGET_NAMES)}")
        pass_text, _, warn_text = spec.partition(",")
        pass_band = _band_ends(pass_text, item)
        try:
            bands[name] = TargetBand(pass_=pass_band, warn=_band_ends(warn_text, item) if warn_text else pass_band)
        except ValidationError as exc:
            raise BadInput(f"--design-target {name}: " + "; ".join(e["msg"] for e in exc.errors())) from None
    return DEFAULT_TARGETS.with_bands(bands)


def add_targets_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--design-target", action="append", metavar="NAME=LOW:HIGH[,WLOW:WHIGH]",
                   help="a design target's pass band (and warn band), SI, an empty end open "
                        f"(targets: {', '.join(TARGET_NAMES)})")
